//! Shared fixtures of the oracle's tests: the paper's spec, a generic rotated spec, a tiny
//! deterministic PRNG (no extra dependencies) and random states and rotations.

// Matrix entries read best with explicit indices.
#![allow(clippy::needless_range_loop)]
#![allow(dead_code)] // each test binary uses a different subset

use model_spec::{Body, Control, Damping, Edge, Formulation, Plate, Spec};

/// The paper's numerical case (README, "The model"): two plates `[1, 2]`, offset `(0, 1, 0)`,
/// `R_1 = Id`, `R_2 = -Id`, rho 1, a 0.5, one mode, I = diag(1, 1, 1), k 5, alpha (1, 1, 1).
pub fn paper_spec() -> Spec {
    let plate = |name: &str, s: f64| Plate {
        name: name.into(),
        size: [1.0, 2.0],
        offset: [0.0, 1.0, 0.0],
        axes: [[s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]],
        density: 1.0,
        stiffness: 0.5,
        modes: [1, 1],
        edges: [Edge::SimplySupported; 4],
        poisson_ratio: None,
        damping: Damping::none(),
    };
    Spec {
        name: "paper".into(),
        formulation: Formulation::Paper,
        body: Body {
            inertia: [1.0, 1.0, 1.0],
        },
        control: Control {
            k: 5.0,
            alpha: [1.0, 1.0, 1.0],
        },
        plates: vec![plate("plate-1", 1.0), plate("plate-2", -1.0)],
        beams: Vec::new(),
        modals: Vec::new(),
    }
}

/// The paper's initial state `X(0)`: a rotation by pi/2 about x1, everything else at rest.
pub fn paper_initial_state(dim: usize) -> Vec<f64> {
    let mut x = vec![0.0; dim];
    x[..9].copy_from_slice(&[0.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, -1.0, -1.0]);
    x
}

pub use seeded::Rng;

/// The draws of the evaluator's tests, on the shared generator (seeded with
/// [`Rng::spread`]).
pub trait Draws {
    /// `n` numbers uniform in `[-scale, scale)`.
    fn vector(&mut self, n: usize, scale: f64) -> Vec<f64>;
    /// A random proper rotation (row-major), from a normalised uniform quaternion.
    fn rotation(&mut self) -> [[f64; 3]; 3];
    /// A random state of `dim`; the attitude part is `G - Id` for a random rotation `G`
    /// when `orthogonal`, otherwise arbitrary.
    fn state(&mut self, dim: usize, orthogonal: bool) -> Vec<f64>;
}

impl Draws for Rng {
    fn vector(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| scale * self.signed()).collect()
    }

    fn rotation(&mut self) -> [[f64; 3]; 3] {
        let q = [self.signed(), self.signed(), self.signed(), self.signed()];
        seeded::rotation_of_quaternion(q)
    }

    fn state(&mut self, dim: usize, orthogonal: bool) -> Vec<f64> {
        let mut x = self.vector(dim, 1.0);
        if orthogonal {
            let g = self.rotation();
            x[..9].copy_from_slice(&seeded::attitude_of(g));
        }
        x
    }
}

/// Plate axes (`axes[j]` = column `j`) from a row-major rotation matrix.
pub fn axes_of(r: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|j| std::array::from_fn(|i| r[i][j]))
}

/// A spec off every symmetry: three plates, random proper and improper orientations,
/// offsets with `d3 != 0`, unequal sizes, densities, stiffnesses and mode grids.
pub fn generic_spec(formulation: Formulation) -> Spec {
    let mut rng = Rng::spread(42);
    let mut plates = Vec::new();
    let grids = [[2, 3], [1, 1], [3, 2]];
    for (p, modes) in grids.into_iter().enumerate() {
        let mut r = rng.rotation();
        if p == 1 {
            // det = -1: a reflection, as the paper's plate 2.
            r.iter_mut().flatten().for_each(|v| *v = -*v);
        }
        plates.push(Plate {
            name: format!("p{}", p + 1),
            size: [0.6 + 0.3 * p as f64, 1.1 - 0.2 * p as f64],
            offset: [
                0.3 * rng.signed(),
                0.5 + 0.3 * rng.signed(),
                0.4 * rng.signed(),
            ],
            axes: axes_of(r),
            density: 0.3 + 0.1 * p as f64,
            stiffness: 0.4 + 0.3 * p as f64,
            modes,
            edges: [Edge::SimplySupported; 4],
            poisson_ratio: None,
            damping: Damping::none(),
        });
    }
    Spec {
        name: "generic".into(),
        formulation,
        body: Body {
            inertia: [3.0, 4.0, 5.0],
        },
        control: Control {
            k: 2.5,
            alpha: [0.7, 1.3, 2.0],
        },
        plates,
        beams: Vec::new(),
        modals: Vec::new(),
    }
}

/// `|a - b| <= tol * (1 + |b|)`, with a message.
#[track_caller]
pub fn assert_close(a: f64, b: f64, tol: f64, what: &str) {
    assert!(
        (a - b).abs() <= tol * (1.0 + b.abs()),
        "{what}: {a:.17e} vs {b:.17e} (diff {:.3e})",
        (a - b).abs()
    );
}
