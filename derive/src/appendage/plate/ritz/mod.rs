//! The modes of a rectangular Kirchhoff plate with any edge conditions, by the Rayleigh-Ritz
//! method on products of beam functions, computed numerically (in `f64`) at generation time.
//!
//! The basis is `psi_(i, j)(x1, x2) = X_i(x1 / l1) Y_j(x2 / l2)`, with `X` the beam functions
//! ([`beam`]) for the ends at `x1 = 0` and `x1 = l1` (edges `x0`, `x1`) and `Y` those for
//! `x2 = 0` and `x2 = l2` (edges `y0`, `y1`). The Kirchhoff bending energy and the kinetic energy
//! (per unit `rho a^2` and `rho`) give the stiffness and mass matrices as sums of products of the
//! one-dimensional closed-form integrals, and the modes solve `K v = lambda M v`
//! ([`eigen`]). The basis is complete in the admissible functions, so the Ritz values decrease
//! to the plate's eigenvalues as the basis grows; for simply supported plates the sine products
//! are the exact modes and the values are exact.
//!
//! Two numerical choices keep the small eigenvalues accurate to (nearly) full precision although
//! the spectrum spans many decades:
//! - entries of the one-dimensional tables that are zero by orthogonality or by the symmetry of
//!   the ends come out as rounding noise; they are set to exactly zero when below `1e-12` of the
//!   Cauchy-Schwarz bound `||f|| ||g||` (a genuine coupling is never that small here, and
//!   dropping one that small would move the eigenvalues by less than the rounding does). The
//!   matrices then split exactly into the uncoupled symmetry classes, which are solved apart
//!   (smaller problems, and degenerate modes of different classes are not mixed);
//! - within a class the basis is ordered by ascending diagonal, the grading the reduction to
//!   tridiagonal form and QL handle best.
//!
//! The mass matrix is used as a diagonal only when the cleaned tables show it is one (always,
//! for these families: the beam functions are orthogonal); otherwise the problem goes through a
//! Cholesky factor of `M`.

// Index loops transcribe the matrix formulas.
#![allow(clippy::needless_range_loop)]

pub mod beam;
pub mod eigen;

use beam::{Family, Tables};
use model_spec::Edge;

/// One mode of a plate on a fixed body.
#[derive(Clone, Debug, PartialEq)]
pub struct RitzMode {
    /// `omega_k^2 / a^2` (`a^2 = D / rho`), units 1/length^4: `kappa_k / mu_k = a^2 *
    /// stiffness_ratio`.
    pub stiffness_ratio: f64,
    /// `∫ phi_k dA` over the plate.
    pub integral: f64,
    /// `(∫ x1 phi_k dA, ∫ x2 phi_k dA)`.
    pub first_moment: [f64; 2],
    /// `phi_k = sum_j coefficients[j] X_i(x1 / l1) Y_j2(x2 / l2)`, with `j = i * M2 + j2`
    /// (0-based), `X` and `Y` from [`PlateBasis::families`].
    pub coefficients: Vec<f64>,
}

/// The modes of one plate and the basis they are written in.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateBasis {
    /// Ascending in `stiffness_ratio`, normalised to `∫ phi_k^2 dA = l1 l2 / 4`, each positive
    /// at the [`sign_points`] point where its magnitude is largest.
    pub modes: Vec<RitzMode>,
    /// The beam functions along `x1` (ends `x0`, `x1`) and along `x2` (ends `y0`, `y1`).
    pub families: [Family; 2],
    /// `(l1, l2)`.
    pub size: [f64; 2],
}

impl PlateBasis {
    /// `phi_k(x1, x2)`.
    pub fn deflection(&self, mode: usize, point: [f64; 2]) -> f64 {
        let xi = [point[0] / self.size[0], point[1] / self.size[1]];
        value_at(&self.families, &self.modes[mode].coefficients, xi)
    }
}

/// `sum_j v_j X_i(xi1) Y_j2(xi2)`: a function with coefficients `v` in the basis of
/// `families`, at the point `xi` of the unit square.
fn value_at(families: &[Family; 2], v: &[f64], xi: [f64; 2]) -> f64 {
    let [fx, fy] = families;
    let y: Vec<f64> = fy.functions.iter().map(|f| f.value(xi[1])).collect();
    fx.functions
        .iter()
        .zip(v.chunks(y.len().max(1)))
        .map(|(f, row)| f.value(xi[0]) * dot(row, &y))
        .sum()
}

/// The modes of the plate `[0, l1] x [0, l2]` (`size`) with `edges` in the order `x0, y0, x1,
/// y1`, from `modes[0]` beam functions along `x1` times `modes[1]` along `x2`: all
/// `modes[0] * modes[1]` Ritz modes.
///
/// # Panics
/// If a side is not positive and finite, or the Poisson ratio is not finite.
pub fn plate_modes(
    edges: [Edge; 4],
    poisson_ratio: f64,
    size: [f64; 2],
    modes: [u32; 2],
) -> PlateBasis {
    solve(edges, poisson_ratio, size, modes, false)
}

/// Off-diagonal table entries below this fraction of `||f|| ||g||` are rounding noise.
const NOISE: f64 = 1e-12;

/// [`plate_modes`], optionally through the general (Cholesky) path even for a diagonal mass
/// matrix, to test one path against the other.
fn solve(
    edges: [Edge; 4],
    nu: f64,
    size: [f64; 2],
    modes: [u32; 2],
    force_general: bool,
) -> PlateBasis {
    assert!(
        size.iter().all(|l| l.is_finite() && *l > 0.0),
        "plate sides must be positive: {size:?}"
    );
    assert!(nu.is_finite(), "Poisson ratio {nu}");
    let families = [
        beam::family(edges[0], edges[2], modes[0] as usize),
        beam::family(edges[1], edges[3], modes[1] as usize),
    ];
    let [tx, ty] = [families[0].tables(), families[1].tables()].map(cleaned);
    let (m1, m2) = (tx.count, ty.count);
    let n = m1 * m2;
    let [l1, l2] = size;
    let area = l1 * l2;
    let (kx, ky, kxy) = (
        area / l1.powi(4),
        area / l2.powi(4),
        area / (l1 * l1 * l2 * l2),
    );

    // K and M, by the pairs (i, j), (p, q) of 1-D indices; each pair once, so both are exactly
    // symmetric.
    let mut k = vec![0.0; n * n];
    let mut m = vec![0.0; n * n];
    for a in 0..n {
        let (i, j) = (a / m2, a % m2);
        for b in a..n {
            let (p, q) = (b / m2, b % m2);
            let x = |t: &[f64]| t[i * m1 + p];
            let xt = |t: &[f64]| t[p * m1 + i];
            let y = |t: &[f64]| t[j * m2 + q];
            let yt = |t: &[f64]| t[q * m2 + j];
            let bending = kx * x(&tx.curvature) * y(&ty.mass) + ky * x(&tx.mass) * y(&ty.curvature);
            let coupled = nu
                * (x(&tx.curvature_value) * yt(&ty.curvature_value)
                    + xt(&tx.curvature_value) * y(&ty.curvature_value))
                + 2.0 * (1.0 - nu) * x(&tx.slope) * y(&ty.slope);
            let kab = bending + kxy * coupled;
            let mab = area * x(&tx.mass) * y(&ty.mass);
            k[a * n + b] = kab;
            k[b * n + a] = kab;
            m[a * n + b] = mab;
            m[b * n + a] = mab;
        }
    }

    let off_diagonal_zero = |t: &Tables| {
        let c = t.count;
        (0..c * c).all(|e| e / c == e % c || t.mass[e] == 0.0)
    };
    let diagonal = !force_general && off_diagonal_zero(&tx) && off_diagonal_zero(&ty);
    let pairs = if diagonal {
        solve_diagonal(&k, &m, n)
    } else {
        solve_general(&k, &m, n)
    };

    let mass_norm = |v: &[f64]| -> f64 {
        if diagonal {
            (0..n).map(|a| m[a * n + a] * v[a] * v[a]).sum()
        } else {
            (0..n).map(|a| v[a] * dot(&m[a * n..(a + 1) * n], v)).sum()
        }
    };
    let modes = pairs
        .into_iter()
        .map(|(lambda, mut v)| {
            let scale = (0.25 * area / mass_norm(&v)).sqrt();
            let scale = scale * sign_of(&families, &v);
            v.iter_mut().for_each(|c| *c *= scale);
            let sum = |f: &dyn Fn(usize, usize) -> f64| -> f64 {
                (0..n).map(|a| v[a] * f(a / m2, a % m2)).sum()
            };
            RitzMode {
                stiffness_ratio: lambda,
                integral: area * sum(&|i, j| tx.integral[i] * ty.integral[j]),
                first_moment: [
                    area * l1 * sum(&|i, j| tx.moment[i] * ty.integral[j]),
                    area * l2 * sum(&|i, j| tx.integral[i] * ty.moment[j]),
                ],
                coefficients: v,
            }
        })
        .collect();
    PlateBasis {
        modes,
        families,
        size,
    }
}

/// The points at which the sign of a mode is decided, as fractions of the sides:
/// `(frac(j g1), frac(j g2))`, `j = 1..=16`, with `g1, g2` the fractional parts of the golden
/// and the plastic ratio, a set without symmetry so that no mode vanishes on all of it.
pub fn sign_points() -> [[f64; 2]; 16] {
    const G: [f64; 2] = [0.618_033_988_749_894_9, 0.754_877_666_246_692_7];
    std::array::from_fn(|j| G.map(|g| ((j + 1) as f64 * g).fract()))
}

/// `+1` or `-1`: the sign that makes the mode with coefficients `v` positive at the sign point
/// where its magnitude is largest (the first one on an exact tie). A rule on the function, not
/// on its coefficients, so that an evaluator with other beam functions fixes the same sign.
fn sign_of(families: &[Family; 2], v: &[f64]) -> f64 {
    let mut best = 0.0f64;
    for p in sign_points() {
        let w = value_at(families, v, p);
        if w.abs() > best.abs() {
            best = w;
        }
    }
    if best < 0.0 { -1.0 } else { 1.0 }
}

/// The tables with their rounding noise set to zero (see the module doc).
fn cleaned(mut t: Tables) -> Tables {
    let c = t.count;
    let norms =
        |table: &[f64]| -> Vec<f64> { (0..c).map(|i| table[i * c + i].abs().sqrt()).collect() };
    let (n0, n1, n2) = (norms(&t.mass), norms(&t.slope), norms(&t.curvature));
    let clear = |table: &mut [f64], rows: &[f64], cols: &[f64]| {
        for i in 0..c {
            for j in 0..c {
                if i != j && table[i * c + j].abs() <= NOISE * rows[i] * cols[j] {
                    table[i * c + j] = 0.0;
                }
            }
        }
    };
    clear(&mut t.mass, &n0, &n0);
    clear(&mut t.slope, &n1, &n1);
    clear(&mut t.curvature_value, &n2, &n0);
    clear(&mut t.curvature, &n2, &n2);
    // |∫ X| <= ||X|| and |∫ xi X| <= ||X|| / sqrt(3): exact zeros here mark uncoupled modes.
    for i in 0..c {
        for v in [&mut t.integral[i], &mut t.moment[i]] {
            if v.abs() <= NOISE * n0[i] {
                *v = 0.0;
            }
        }
    }
    t
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `K v = lambda M v` for a diagonal `M`, through `M^(-1/2) K M^(-1/2)`, one uncoupled block at
/// a time; the eigenpairs in ascending `lambda`, ties by block and then by position in it.
fn solve_diagonal(k: &[f64], m: &[f64], n: usize) -> Vec<(f64, Vec<f64>)> {
    let root: Vec<f64> = (0..n).map(|a| m[a * n + a].sqrt()).collect();
    // Blocks: the connected components of the pattern of K (union-find, smaller index as root).
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    for a in 0..n {
        for b in a + 1..n {
            if k[a * n + b] != 0.0 {
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    let mut blocks: Vec<Vec<usize>> = Vec::new();
    let mut block_of = vec![usize::MAX; n];
    for a in 0..n {
        let r = find(&mut parent, a);
        if block_of[r] == usize::MAX {
            block_of[r] = blocks.len();
            blocks.push(Vec::new());
        }
        blocks[block_of[r]].push(a);
    }
    let scaled = |a: usize, b: usize| k[a * n + b] / (root[a] * root[b]);
    let mut pairs = Vec::with_capacity(n);
    for mut members in blocks {
        // Graded: ascending diagonal (a stable sort, so ties keep the index order).
        members.sort_by(|&a, &b| scaled(a, a).total_cmp(&scaled(b, b)));
        let s = members.len();
        let mut c = vec![0.0; s * s];
        for (r, &a) in members.iter().enumerate() {
            for (col, &b) in members.iter().enumerate() {
                c[r * s + col] = scaled(a, b);
            }
        }
        let eig = eigen::symmetric_eigen(&c, s);
        for e in 0..eig.values.len() {
            let y = eig.vector(e);
            // The Rayleigh quotient of the computed vector: the solver's eigenvalue carries an
            // absolute error of about eps * lambda_max, the quotient one relative to lambda
            // itself (the error of the vector enters squared), which is what the small, slow
            // modes need on a large or slender basis.
            let cy: Vec<f64> = (0..s).map(|r| dot(&c[r * s..(r + 1) * s], y)).collect();
            let lambda = dot(y, &cy) / dot(y, y);
            let mut v = vec![0.0; n];
            for (y, &a) in y.iter().zip(&members) {
                v[a] = y / root[a];
            }
            pairs.push((lambda, v));
        }
    }
    // A stable sort keeps ties in block order.
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    pairs
}

/// `K v = lambda M v` for a general symmetric positive definite `M = L L^T`, through
/// `L^-1 K L^-T`.
fn solve_general(k: &[f64], m: &[f64], n: usize) -> Vec<(f64, Vec<f64>)> {
    let mut l = vec![0.0; n * n];
    for r in 0..n {
        for c in 0..=r {
            let s = m[r * n + c] - dot(&l[r * n..r * n + c], &l[c * n..c * n + c]);
            l[r * n + c] = if r == c {
                assert!(s > 0.0, "the mass matrix is not positive definite");
                s.sqrt()
            } else {
                s / l[c * n + c]
            };
        }
    }
    // Rows of L^-1 B by forward substitution, row operations only.
    let forward = |b: &[f64]| -> Vec<f64> {
        let mut y = b.to_vec();
        for r in 0..n {
            for c in 0..r {
                let f = l[r * n + c];
                let (done, rest) = y.split_at_mut(r * n);
                rest[..n]
                    .iter_mut()
                    .zip(&done[c * n..(c + 1) * n])
                    .for_each(|(x, yc)| *x -= f * yc);
            }
            let d = l[r * n + r];
            y[r * n..(r + 1) * n].iter_mut().for_each(|x| *x /= d);
        }
        y
    };
    let y = forward(k);
    // C = L^-1 K L^-T = L^-1 (L^-1 K)^T, as K is symmetric.
    let mut yt = vec![0.0; n * n];
    for r in 0..n {
        for c in 0..n {
            yt[c * n + r] = y[r * n + c];
        }
    }
    let c = forward(&yt);
    let eig = eigen::symmetric_eigen(&c, n);
    (0..n)
        .map(|e| {
            // v = L^-T y by back substitution.
            let mut v = eig.vector(e).to_vec();
            for r in (0..n).rev() {
                let s: f64 = (r + 1..n).map(|q| l[q * n + r] * v[q]).sum();
                v[r] = (v[r] - s) / l[r * n + r];
            }
            (eig.values[e], v)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use Edge::{Clamped as C, Free as F, SimplySupported as S};
    use std::f64::consts::PI;

    fn parameters(basis: &PlateBasis, count: usize, l: f64) -> Vec<f64> {
        basis.modes[..count]
            .iter()
            .map(|m| m.stiffness_ratio.sqrt() * l * l)
            .collect()
    }

    #[test]
    fn simply_supported_plates_are_exact() {
        for (size, modes, nu) in [
            ([1.0, 1.0], [6, 6], 0.3),
            ([1.0, 1.0], [6, 6], 0.0),
            ([2.5, 2.5], [5, 7], -0.4),
            ([2.0, 0.8], [5, 4], 0.45),
        ] {
            let basis = plate_modes([S; 4], nu, size, modes);
            let [l1, l2] = size;
            let mut exact = Vec::new();
            for p in 1..=modes[0] {
                for q in 1..=modes[1] {
                    let (p, q) = (f64::from(p), f64::from(q));
                    exact.push(PI * PI * ((p / l1).powi(2) + (q / l2).powi(2)));
                }
            }
            exact.sort_by(f64::total_cmp);
            assert_eq!(basis.modes.len(), exact.len());
            for (mode, e) in basis.modes.iter().zip(&exact) {
                let w = mode.stiffness_ratio.sqrt();
                assert!((w - e).abs() <= 1e-12 * e, "{size:?} nu = {nu}: {w} vs {e}");
                // Each mode is a single sine product, normalised to coefficient +-1 (the sign
                // from the sign points).
                let nonzero: Vec<usize> = (0..mode.coefficients.len())
                    .filter(|&a| mode.coefficients[a] != 0.0)
                    .collect();
                assert_eq!(nonzero.len(), 1);
                let a = nonzero[0];
                let sign = mode.coefficients[a];
                assert!((sign.abs() - 1.0).abs() < 1e-14);
                let (p, q) = (
                    (a / modes[1] as usize + 1) as f64,
                    (a % modes[1] as usize + 1) as f64,
                );
                assert!((PI * PI * ((p / l1).powi(2) + (q / l2).powi(2)) - e).abs() <= 1e-12 * e);
                // ∫_0^1 sin(m pi xi) = (1 - (-1)^m) / (m pi), ∫_0^1 xi sin(m pi xi) = -(-1)^m / (m pi)
                let ints = |m: f64| (1.0 - (-1f64).powi(m as i32)) / (m * PI);
                let moms = |m: f64| -(-1f64).powi(m as i32) / (m * PI);
                let integral = sign * l1 * l2 * ints(p) * ints(q);
                assert!((mode.integral - integral).abs() < 1e-14 * l1 * l2);
                let first = [
                    sign * l1 * l1 * l2 * moms(p) * ints(q),
                    sign * l1 * l2 * l2 * ints(p) * moms(q),
                ];
                for c in 0..2 {
                    assert!((mode.first_moment[c] - first[c]).abs() < 1e-14 * l1 * l2 * size[c]);
                }
            }
        }
    }

    const CFFF_LEISSA: [f64; 5] = [3.4917, 8.5246, 21.429, 27.331, 31.111];
    const CCCC_LEISSA: [f64; 5] = [35.992, 73.413, 73.413, 108.27, 131.64];

    #[test]
    fn leissa_square_plates_and_convergence() {
        for (name, edges, reference) in [
            ("C-F-F-F", [C, F, F, F], CFFF_LEISSA),
            ("C-C-C-C", [C, C, C, C], CCCC_LEISSA),
        ] {
            eprintln!("{name}, nu = 0.3, sqrt(stiffness_ratio) l^2:");
            let mut previous: Option<Vec<f64>> = None;
            for m in [4u32, 6, 8, 10, 12] {
                let basis = plate_modes(edges, 0.3, [1.0, 1.0], [m, m]);
                let values = parameters(&basis, 5, 1.0);
                let row: Vec<String> = values.iter().map(|v| format!("{v:.6}")).collect();
                eprintln!("  {m:>2} x {m:<2}  {}", row.join("  "));
                if m == 8 {
                    for (v, r) in values.iter().zip(&reference) {
                        assert!(
                            (v - r).abs() <= 0.005 * r,
                            "{name} 8 x 8: {v} vs Leissa {r}"
                        );
                    }
                }
                if let Some(p) = &previous {
                    for (v, p) in values.iter().zip(p) {
                        assert!(*v <= p * (1.0 + 1e-10), "{name} {m} x {m}: {v} > {p}");
                    }
                }
                previous = Some(values);
            }
            eprintln!(
                "  Leissa   {}",
                reference.map(|v| format!("{v:.6}")).join("  ")
            );
        }
    }

    #[test]
    fn rotated_and_mirrored_edges_give_the_same_frequencies() {
        let base = plate_modes([C, F, F, F], 0.3, [1.0, 1.0], [8, 8]);
        for edges in [[F, C, F, F], [F, F, C, F], [F, F, F, C]] {
            let other = plate_modes(edges, 0.3, [1.0, 1.0], [8, 8]);
            for (a, b) in base.modes.iter().zip(&other.modes) {
                let (a, b) = (a.stiffness_ratio, b.stiffness_ratio);
                assert!((a - b).abs() <= 1e-10 * a, "{edges:?}: {a} vs {b}");
            }
        }
        // A rectangle and its transpose: sides and basis sizes swapped with the edges.
        let a = plate_modes([C, S, F, C], 0.25, [1.4, 0.6], [7, 5]);
        let b = plate_modes([S, C, C, F], 0.25, [0.6, 1.4], [5, 7]);
        for (x, y) in a.modes.iter().zip(&b.modes) {
            let (x, y) = (x.stiffness_ratio, y.stiffness_ratio);
            assert!((x - y).abs() <= 1e-10 * x, "{x} vs {y}");
        }
    }

    /// `(w, w_11, w_22, w_12)` of mode `k` at `(xi, eta)` (derivatives in x1, x2).
    fn derivatives(basis: &PlateBasis, k: usize, xi: f64, eta: f64) -> [f64; 4] {
        let [fx, fy] = &basis.families;
        let [l1, l2] = basis.size;
        let m2 = fy.functions.len();
        let mut out = [0.0; 4];
        for (a, c) in basis.modes[k].coefficients.iter().enumerate() {
            let (f, g) = (&fx.functions[a / m2], &fy.functions[a % m2]);
            let x = |o: usize| f.derivative_value(o, xi) / l1.powi(o as i32);
            let y = |o: usize| g.derivative_value(o, eta) / l2.powi(o as i32);
            out[0] += c * x(0) * y(0);
            out[1] += c * x(2) * y(0);
            out[2] += c * x(0) * y(2);
            out[3] += c * x(1) * y(1);
        }
        out
    }

    #[test]
    fn modes_against_plate_quadrature() {
        // Normalisation, orthogonality, integrals, first moments and the Rayleigh quotient of
        // the energy, all by 2-D Gauss quadrature of the assembled modes.
        let rule = beam::gauss_legendre(30, 10);
        for (edges, size, nu) in [
            ([C, F, F, F], [1.0, 1.0], 0.3),
            ([S, C, F, C], [1.3, 0.7], 0.25),
            ([F, S, F, F], [0.9, 1.6], 0.35),
        ] {
            let basis = plate_modes(edges, nu, size, [5, 4]);
            let [l1, l2] = size;
            let area = l1 * l2;
            let count = 6;
            let mut gram = vec![0.0; count * count];
            let mut energy = vec![0.0; count];
            let mut integral = vec![[0.0; 3]; count];
            for &(xi, wx) in &rule {
                for &(eta, wy) in &rule {
                    let w = wx * wy * area;
                    let d: Vec<[f64; 4]> = (0..count)
                        .map(|k| derivatives(&basis, k, xi, eta))
                        .collect();
                    for k in 0..count {
                        let [v, w11, w22, w12] = d[k];
                        for j in 0..count {
                            gram[k * count + j] += w * v * d[j][0];
                        }
                        energy[k] += w
                            * (w11 * w11
                                + w22 * w22
                                + 2.0 * nu * w11 * w22
                                + 2.0 * (1.0 - nu) * w12 * w12);
                        integral[k][0] += w * v;
                        integral[k][1] += w * xi * l1 * v;
                        integral[k][2] += w * eta * l2 * v;
                    }
                }
            }
            for k in 0..count {
                let mode = &basis.modes[k];
                for j in 0..count {
                    let expected = if j == k { area / 4.0 } else { 0.0 };
                    assert!(
                        (gram[k * count + j] - expected).abs() < 1e-11 * area,
                        "{edges:?} ({k}, {j})"
                    );
                }
                let lambda = energy[k] / gram[k * count + k];
                assert!(
                    (lambda - mode.stiffness_ratio).abs() <= 1e-10 * mode.stiffness_ratio,
                    "{edges:?} {k}: {lambda} vs {}",
                    mode.stiffness_ratio
                );
                assert!((integral[k][0] - mode.integral).abs() < 1e-11 * area);
                for c in 0..2 {
                    assert!(
                        (integral[k][c + 1] - mode.first_moment[c]).abs() < 1e-11 * area * size[c]
                    );
                }
                let point = [0.3 * l1, 0.8 * l2];
                let direct = derivatives(&basis, k, 0.3, 0.8)[0];
                assert!((basis.deflection(k, point) - direct).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn general_path_agrees_with_the_diagonal_one() {
        for (edges, modes) in [([C, F, F, F], [5, 5]), ([C, S, F, C], [6, 4])] {
            let a = solve(edges, 0.3, [1.2, 0.9], modes, false);
            let b = solve(edges, 0.3, [1.2, 0.9], modes, true);
            for (x, y) in a.modes.iter().zip(&b.modes).take(10) {
                let rel = (x.stiffness_ratio - y.stiffness_ratio).abs() / x.stiffness_ratio;
                assert!(
                    rel < 1e-10,
                    "{edges:?}: {} vs {}",
                    x.stiffness_ratio,
                    y.stiffness_ratio
                );
                for (p, q) in x.coefficients.iter().zip(&y.coefficients) {
                    assert!((p - q).abs() < 1e-8, "{edges:?}: {p} vs {q}");
                }
            }
        }
    }

    #[test]
    fn sign_convention_and_determinism() {
        let run = || plate_modes([C, F, S, F], 0.3, [1.0, 2.0], [7, 6]);
        let (a, b) = (run(), run());
        let bits = |p: &PlateBasis| -> Vec<u64> {
            p.modes
                .iter()
                .flat_map(|m| {
                    [
                        m.stiffness_ratio,
                        m.integral,
                        m.first_moment[0],
                        m.first_moment[1],
                    ]
                    .into_iter()
                    .chain(m.coefficients.iter().copied())
                })
                .map(f64::to_bits)
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
        for (k, _) in a.modes.iter().enumerate() {
            let values: Vec<f64> = sign_points()
                .iter()
                .map(|p| a.deflection(k, [p[0] * a.size[0], p[1] * a.size[1]]))
                .collect();
            let largest = values.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let first = values.iter().position(|x| x.abs() == largest).unwrap();
            assert!(values[first] > 0.0, "mode {k}: {values:?}");
        }
        for w in a.modes.windows(2) {
            assert!(w[0].stiffness_ratio <= w[1].stiffness_ratio);
        }
    }

    #[test]
    fn symmetric_plates_keep_symmetry_classes_apart() {
        // C-C-C-C: the functions alternate symmetric / antisymmetric about the middle, so every
        // mode lives on one parity class (i mod 2, j mod 2); the two modes at 73.4 are the
        // (1, 2) and (2, 1) modes, not a mixture.
        let basis = plate_modes([C; 4], 0.3, [1.0, 1.0], [8, 8]);
        for mode in &basis.modes {
            let classes: std::collections::BTreeSet<(usize, usize)> = (0..64)
                .filter(|&a| mode.coefficients[a] != 0.0)
                .map(|a| (a / 8 % 2, a % 8 % 2))
                .collect();
            assert_eq!(classes.len(), 1, "{classes:?}");
        }
        // Only the symmetric-symmetric class can have a nonzero integral; the others have an
        // exactly zero one (so that uncoupled modes can be recognised).
        for mode in &basis.modes {
            if mode.coefficients[0] == 0.0 {
                assert_eq!(mode.integral, 0.0);
            }
        }
        assert!(basis.modes[0].integral > 0.1);
        let classes: Vec<usize> = basis.modes[1..3]
            .iter()
            .map(|m| m.coefficients.iter().position(|c| *c != 0.0).unwrap())
            .collect();
        assert_eq!(
            classes
                .iter()
                .map(|a| (a / 8 % 2, a % 8 % 2))
                .collect::<std::collections::BTreeSet<_>>()
                .len(),
            2
        );
    }

    #[test]
    fn empty_bases() {
        assert!(
            plate_modes([C; 4], 0.3, [1.0, 1.0], [0, 5])
                .modes
                .is_empty()
        );
        // One term: the C-C beam function has unit norm, so the coefficient is 1/2, and the
        // Rayleigh quotient is 2 b^4 + 2 (∫ X'^2)^2 (as ∫ X'' X = -∫ X'^2 with clamped ends).
        let one = plate_modes([C; 4], 0.3, [1.0, 1.0], [1, 1]);
        assert_eq!(one.modes.len(), 1);
        assert!((one.modes[0].coefficients[0] - 0.5).abs() < 1e-14);
        let f = one.families[0].functions[0];
        let slope = beam::product_integral(&f.derivative(), &f.derivative());
        let expected = 2.0 * f.rate.powi(4) + 2.0 * slope * slope;
        assert!((one.modes[0].stiffness_ratio - expected).abs() < 1e-13 * expected);
    }

    /// Timing aid: `cargo test --release -p derive ritz::tests::timing -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn timing() {
        for edges in [[C, F, F, F], [C, C, C, C], [S, S, S, S], [C, S, F, F]] {
            for m in [8u32, 16, 32] {
                let start = std::time::Instant::now();
                let basis = plate_modes(edges, 0.3, [1.0, 1.0], [m, m]);
                eprintln!(
                    "{edges:?} {m} x {m}: {:?} (first {:.6})",
                    start.elapsed(),
                    basis.modes[0].stiffness_ratio.sqrt()
                );
            }
        }
    }
}
