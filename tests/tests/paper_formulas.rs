//! The paper's printed formulas, transcribed by hand, against the oracle and the generator.
//!
//! Nothing here goes through `derive` or `oracle` for the reference values: the frozen-plate
//! inertia `J_ij` is written as the paper's integrals evaluated in closed form for rectangles,
//! the left-hand matrix of (Z-N-11) (`I_1 + sum rho d3^2 l1 l2`, ..., i.e. `L = I + J - C`),
//! `J-hat` with the denominator `D` exactly as printed in (Jinv), the right-hand sides `phi_i`
//! of (Z-N-11) with the plate integrals replaced by their one-mode Galerkin values, the plate
//! equations (Z-N-1)/(Z-N-1-1) projected on the mode, the Poisson equations (Z-N-15), the
//! feedback operator `G` of (op_G), the functional `V` of (Lyapunov), and as a second route
//! to `wdot` the operator `A` of (op_A) plus `B f` of (op_B).
//!
//! The configuration is deliberately general within the paper's setting: TWO UNEQUAL plates
//! with one mode each, nonzero `d1, d2, d3` on both, plate 2 mounted with `e'_i = -e_i`
//! (`R = -Id`), different sizes, densities and stiffnesses. The paper's formulas are written
//! in each plate's own coordinates and are the same expressions for both plates (the README's model section:
//! for `R = -Id`, `r0 x n = (x2 + d2, -(x1 + d1), 0)` in primed coordinates, which is why both
//! plate equations carry the same sign). The spec is built in code and compared, in the PAPER
//! formulation, with (a) the oracle and (b) the generator's lowered programs run by
//! `derive::lower::interpret` (no committed module exists for this spec), to 1e-12 relative
//! in the max norm on random states.
//!
//! One-mode Galerkin values used, with `phi = sin(pi x1 / l1) sin(pi x2 / l2)`,
//! `S1 = ∫(x1 + d1) phi = (l1^2/pi + 2 d1 l1/pi)(2 l2/pi)`,
//! `S2 = ∫(x2 + d2) phi = (2 l1/pi)(l2^2/pi + 2 d2 l2/pi)`, `∫phi^2 = l1 l2 / 4`,
//! `Delta phi = -beta phi`, `beta = pi^2 (1/l1^2 + 1/l2^2)`, so `∫ g Delta^2 w = beta^2 q ∫ g phi`
//! and `∫ (Delta w)^2 = beta^2 q^2 l1 l2 / 4`.

use approx::{abs_diff_eq, relative_eq};
use derive::compile::{UPPER, compile};
use model_spec::{Body, Control, Damping, Edge, Formulation, Plate, Spec};
use oracle::Evaluator;
use plate_tests::compare::{MaxNorm, relative_max_error};
use plate_tests::interpreter::{self, run};
use plate_tests::random::{self, Amplitudes, Attitude, ModalRates, Rng};
use std::f64::consts::PI;

/// `a` equals the reference `b` to [`TOLERANCE`], relative to `b`'s largest entry.
fn close(a: &[f64], b: &[f64]) -> bool {
    relative_eq!(
        MaxNorm(a),
        MaxNorm(b),
        epsilon = 0.0,
        max_relative = TOLERANCE
    )
}

const TOLERANCE: f64 = 1e-12;
const CASES: usize = 1000;

/// One plate in the paper's notation (its own frame, primed for plate 2).
#[derive(Clone, Copy)]
struct PaperPlate {
    l1: f64,
    l2: f64,
    d1: f64,
    d2: f64,
    d3: f64,
    rho: f64,
    a: f64,
}

impl PaperPlate {
    fn area(&self) -> f64 {
        self.l1 * self.l2
    }
    /// ∫∫ (x1 + d1) dx
    fn m1(&self) -> f64 {
        self.l2 * ((self.l1 + self.d1).powi(2) - self.d1.powi(2)) / 2.0
    }
    /// ∫∫ (x2 + d2) dx
    fn m2(&self) -> f64 {
        self.l1 * ((self.l2 + self.d2).powi(2) - self.d2.powi(2)) / 2.0
    }
    /// ∫∫ (x1 + d1)^2 dx
    fn m11(&self) -> f64 {
        self.l2 * ((self.l1 + self.d1).powi(3) - self.d1.powi(3)) / 3.0
    }
    /// ∫∫ (x2 + d2)^2 dx
    fn m22(&self) -> f64 {
        self.l1 * ((self.l2 + self.d2).powi(3) - self.d2.powi(3)) / 3.0
    }
    /// ∫∫ (x1 + d1)(x2 + d2) dx
    fn m12(&self) -> f64 {
        ((self.l1 + self.d1).powi(2) - self.d1.powi(2)) / 2.0
            * (((self.l2 + self.d2).powi(2) - self.d2.powi(2)) / 2.0)
    }
    /// ∫∫ (x1 + d1) phi dx
    fn s1(&self) -> f64 {
        (self.l1 * self.l1 / PI + 2.0 * self.d1 * self.l1 / PI) * (2.0 * self.l2 / PI)
    }
    /// ∫∫ (x2 + d2) phi dx
    fn s2(&self) -> f64 {
        (2.0 * self.l1 / PI) * (self.l2 * self.l2 / PI + 2.0 * self.d2 * self.l2 / PI)
    }
    /// ∫∫ phi^2 dx
    fn phi2(&self) -> f64 {
        self.area() / 4.0
    }
    /// beta with Delta phi = -beta phi.
    fn beta(&self) -> f64 {
        PI * PI * (1.0 / (self.l1 * self.l1) + 1.0 / (self.l2 * self.l2))
    }
}

/// Everything of the paper for two plates, one mode each. State:
/// `X = (g~11..g~33, w1, w2, w3, q1, q2, qdot1, qdot2)`.
struct Paper {
    i: [f64; 3],
    k: f64,
    alpha: [f64; 3],
    plates: [PaperPlate; 2],
    /// J_ij of the paper (frozen plates), row-major.
    j: [[f64; 3]; 3],
    /// The left-hand matrix of (Z-N-11).
    lhs: [[f64; 3]; 3],
    /// J-hat of (Jinv).
    jhat: [[f64; 3]; 3],
    /// D of (Jinv).
    d: f64,
}

impl Paper {
    fn new(i: [f64; 3], k: f64, alpha: [f64; 3], plates: [PaperPlate; 2]) -> Paper {
        let sum = |f: &dyn Fn(&PaperPlate) -> f64| plates.iter().map(|p| p.rho * f(p)).sum::<f64>();
        let j11 = sum(&|p| p.m22() + p.d3 * p.d3 * p.area());
        let j12 = -sum(&|p| p.m12());
        let j22 = sum(&|p| p.m11() + p.d3 * p.d3 * p.area());
        let j23 = -sum(&|p| p.d3 * p.m2());
        let j33 = sum(&|p| p.m11() + p.m22());
        let j13 = -sum(&|p| p.d3 * p.m1());
        let j = [[j11, j12, j13], [j12, j22, j23], [j13, j23, j33]];
        // (Z-N-11): row 1 is (I1 + sum rho d3^2 l1 l2) wdot1 + J13 wdot3, row 2 likewise,
        // row 3 is J31 wdot1 + J32 wdot2 + (J33 + I3) wdot3.
        let e = sum(&|p| p.d3 * p.d3 * p.area());
        let (p1, p2) = (i[0] + e, i[1] + e);
        let p3 = i[2] + j33;
        let lhs = [[p1, 0.0, j13], [0.0, p2, j23], [j13, j23, p3]];
        // (Jinv), verbatim.
        let d = p1 * p2 * p3 - j13 * j13 * p2 - j23 * j23 * p1;
        let h11 = (p2 * p3 - j23 * j23) / d;
        let h12 = j13 * j23 / d;
        let h13 = -(p2 * j13) / d;
        let h22 = (p1 * p3 - j13 * j13) / d;
        let h23 = -(p1 * j23) / d;
        let h33 = p1 * p2 / d;
        let jhat = [[h11, h12, h13], [h12, h22, h23], [h13, h23, h33]];
        Paper {
            i,
            k,
            alpha,
            plates,
            j,
            lhs,
            jhat,
            d,
        }
    }

    fn g(x: &[f64], i: usize, j: usize) -> f64 {
        x[3 * (i - 1) + (j - 1)]
    }

    /// The three brackets of (Z-N-11)/(op_G): `K^J = (I + J) w`, rows 1, 2, 3.
    fn kj(&self, w: [f64; 3]) -> [f64; 3] {
        let j = &self.j;
        let i = &self.i;
        [
            (j[0][0] + i[0]) * w[0] + j[0][1] * w[1] + j[0][2] * w[2],
            j[1][0] * w[0] + (j[1][1] + i[1]) * w[1] + j[1][2] * w[2],
            j[2][0] * w[0] + j[2][1] * w[1] + (j[2][2] + i[2]) * w[2],
        ]
    }

    /// `sum_n rho_n ∫ v_n (x1 + d1n)` and `... (x2 + d2n)` for `v_n = qdot_n phi_n`.
    fn velocity_moments(&self, x: &[f64]) -> (f64, f64) {
        let mut s1 = 0.0;
        let mut s2 = 0.0;
        for (n, p) in self.plates.iter().enumerate() {
            s1 += p.rho * x[14 + n] * p.s1();
            s2 += p.rho * x[14 + n] * p.s2();
        }
        (s1, s2)
    }

    /// `sum_n rho_n a_n^2 ∫ (x1 + d1n) Delta^2 w_n` and the `(x2 + d2n)` one.
    fn elastic_moments(&self, x: &[f64]) -> (f64, f64) {
        let mut e1 = 0.0;
        let mut e2 = 0.0;
        for (n, p) in self.plates.iter().enumerate() {
            let c = p.rho * p.a * p.a * p.beta() * p.beta() * x[12 + n];
            e1 += c * p.s1();
            e2 += c * p.s2();
        }
        (e1, e2)
    }

    /// The right-hand sides phi_i of (Z-N-11).
    fn phi(&self, x: &[f64], f: [f64; 3]) -> [f64; 3] {
        let w = [x[9], x[10], x[11]];
        let [k1, k2, k3] = self.kj(w);
        let (v1, v2) = self.velocity_moments(x);
        let (e1, e2) = self.elastic_moments(x);
        [
            f[0] + w[2] * k2 - w[1] * k3 + (e2 - w[2] * v1),
            f[1] + w[0] * k3 - w[2] * k1 - (e1 + w[2] * v2),
            f[2] - w[0] * k2 + w[1] * k1 + (v1 * w[0] + v2 * w[1]),
        ]
    }

    /// `wdot` by (omega_DE): `J-hat phi`.
    fn wdot(&self, x: &[f64], f: [f64; 3]) -> [f64; 3] {
        let phi = self.phi(x, f);
        let h = &self.jhat;
        [0, 1, 2].map(|i| h[i][0] * phi[0] + h[i][1] * phi[1] + h[i][2] * phi[2])
    }

    /// `wdot` by the operator form: `omega^xi` of (op_A) plus `omega^f = J-hat f` of (op_B).
    fn wdot_operator_form(&self, x: &[f64], f: [f64; 3]) -> [f64; 3] {
        let w = [x[9], x[10], x[11]];
        let [k1, k2, k3] = self.kj(w);
        let h = &self.jhat;
        let mut out = [0.0; 3];
        for (i, o) in out.iter_mut().enumerate() {
            let mut v = (h[i][0] * w[2] - h[i][2] * w[0]) * k2
                + (h[i][1] * w[0] - h[i][0] * w[1]) * k3
                + (h[i][2] * w[1] - h[i][1] * w[2]) * k1;
            for (n, p) in self.plates.iter().enumerate() {
                let qd = x[14 + n];
                let q = x[12 + n];
                v += p.rho
                    * (h[i][2] * (p.s1() * w[0] + p.s2() * w[1])
                        - (h[i][0] * p.s1() + h[i][1] * p.s2()) * w[2])
                    * qd;
                v += p.rho
                    * p.a
                    * p.a
                    * (h[i][0] * p.s2() - h[i][1] * p.s1())
                    * p.beta()
                    * p.beta()
                    * q;
            }
            *o = v + h[i][0] * f[0] + h[i][1] * f[1] + h[i][2] * f[2];
        }
        out
    }

    /// The full right-hand side: (Z-N-15), (omega_DE), and (Z-N-1)/(Z-N-1-1) projected on phi:
    /// `qddot ∫phi^2 = -a^2 beta^2 q ∫phi^2 + wdot2 S1 - wdot1 S2`.
    fn rhs_with(&self, x: &[f64], wd: [f64; 3]) -> Vec<f64> {
        let g = |i, j| Paper::g(x, i, j);
        let (w1, w2, w3) = (x[9], x[10], x[11]);
        let mut out = vec![
            w3 * g(1, 2) - w2 * g(1, 3),
            w1 * g(1, 3) - w3 * (g(1, 1) + 1.0),
            w2 * (g(1, 1) + 1.0) - w1 * g(1, 2),
            w3 * (g(2, 2) + 1.0) - w2 * g(2, 3),
            w1 * g(2, 3) - w3 * g(2, 1),
            w2 * g(2, 1) - w1 * (g(2, 2) + 1.0),
            w3 * g(3, 2) - w2 * (g(3, 3) + 1.0),
            w1 * (g(3, 3) + 1.0) - w3 * g(3, 1),
            w2 * g(3, 1) - w1 * g(3, 2),
        ];
        out.extend(wd);
        out.extend([x[14], x[15]]);
        for (n, p) in self.plates.iter().enumerate() {
            let q = x[12 + n];
            let b2 = p.beta() * p.beta();
            out.push(-p.a * p.a * b2 * q + (wd[1] * p.s1() - wd[0] * p.s2()) / p.phi2());
        }
        out
    }

    fn rhs(&self, x: &[f64], f: [f64; 3]) -> Vec<f64> {
        self.rhs_with(x, self.wdot(x, f))
    }

    /// The feedback operator G of (op_G).
    fn control(&self, x: &[f64]) -> [f64; 3] {
        let g = |i, j| Paper::g(x, i, j);
        let w = [x[9], x[10], x[11]];
        let [k1, k2, k3] = self.kj(w);
        let (v1, v2) = self.velocity_moments(x);
        let [a1, a2, a3] = self.alpha;
        let k = self.k;
        [
            -w[2] * k2 - k * w[0] + a2 * g(2, 3) - a3 * g(3, 2) + w[1] * k3 + w[2] * v1,
            -w[0] * k3 - k * w[1] - a1 * g(1, 3) + a3 * g(3, 1) + w[2] * k1 + w[2] * v2,
            -w[1] * k1 - k * w[2] + a1 * g(1, 2) - a2 * g(2, 1) + w[0] * k2
                - (v1 * w[0] + v2 * w[1]),
        ]
    }

    fn closed_loop(&self, x: &[f64]) -> Vec<f64> {
        self.rhs(x, self.control(x))
    }

    /// (Lyapunov), one mode per plate.
    fn lyapunov(&self, x: &[f64]) -> f64 {
        let w = [x[9], x[10], x[11]];
        let (i, j) = (&self.i, &self.j);
        let mut twice = (i[0] + j[0][0]) * w[0] * w[0]
            + (i[1] + j[1][1]) * w[1] * w[1]
            + (i[2] + j[2][2]) * w[2] * w[2]
            + 2.0 * j[0][1] * w[0] * w[1]
            + 2.0 * j[0][2] * w[0] * w[2]
            + 2.0 * j[1][2] * w[1] * w[2];
        for r in 1..=3 {
            for c in 1..=3 {
                twice += self.alpha[r - 1] * Paper::g(x, r, c).powi(2);
            }
        }
        for (n, p) in self.plates.iter().enumerate() {
            let (q, qd) = (x[12 + n], x[14 + n]);
            twice += p.rho * qd * qd * p.phi2();
            twice += p.rho
                * (2.0 * qd * (w[0] * p.s2() - w[1] * p.s1())
                    + p.a * p.a * p.beta() * p.beta() * q * q * p.phi2());
        }
        0.5 * twice
    }
}

/// The test configuration, as the paper's parameters and as a spec.
fn configuration() -> (Paper, Spec) {
    let p1 = PaperPlate {
        l1: 1.2,
        l2: 0.7,
        d1: 0.3,
        d2: 0.8,
        d3: 0.25,
        rho: 1.3,
        a: 0.6,
    };
    let p2 = PaperPlate {
        l1: 0.9,
        l2: 1.6,
        d1: 0.15,
        d2: 1.1,
        d3: -0.4,
        rho: 0.7,
        a: 0.45,
    };
    let inertia = [2.0, 2.5, 3.0];
    let (k, alpha) = (2.5, [1.0, 1.5, 0.5]);
    let plate = |name: &str, p: &PaperPlate, axes: [[f64; 3]; 3]| Plate {
        name: name.to_string(),
        size: [p.l1, p.l2],
        offset: [p.d1, p.d2, p.d3],
        axes,
        density: p.rho,
        stiffness: p.a,
        modes: [1, 1],
        edges: [Edge::SimplySupported; 4],
        poisson_ratio: None,
        damping: Damping::none(),
    };
    let spec = Spec {
        name: "two_unequal_plates".to_string(),
        formulation: Formulation::Paper,
        body: Body { inertia },
        control: Control { k, alpha },
        plates: vec![
            plate(
                "plate-1",
                &p1,
                [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            ),
            plate(
                "plate-2",
                &p2,
                [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]],
            ),
        ],
        beams: Vec::new(),
        modals: Vec::new(),
    };
    (Paper::new(inertia, k, alpha, [p1, p2]), spec)
}

/// A state on SO(3) (`g~` from a random rotation), plus rates and modal values.
fn random_state(rng: &mut Rng) -> [f64; 16] {
    random::state(
        rng,
        Attitude::Rotation,
        Amplitudes::Uniform,
        ModalRates::Uniform,
    )
}

fn flat(m: &[[f64; 3]; 3]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

fn upper(m: &[[f64; 3]; 3]) -> Vec<f64> {
    UPPER.iter().map(|&(i, j)| m[i][j]).collect()
}

/// The oracle of `spec` in the paper formulation with the spec's gains.
fn paper_oracle(spec: &Spec) -> Evaluator {
    Evaluator::new(spec, Formulation::Paper, spec.control.k, spec.control.alpha).expect("oracle")
}

/// `J`, the left-hand matrix of (Z-N-11) and the modal constants against the oracle's
/// quadrature and the generator's mass program; `J-hat` of (Jinv) is the inverse of `L`.
#[test]
fn matrices_match_the_paper() {
    let (paper, spec) = configuration();
    let oracle = paper_oracle(&spec);
    let c = oracle.constants();
    let e_j = relative_max_error(&flat(&c.frozen_inertia), &flat(&paper.j));
    assert!(
        close(&flat(&c.frozen_inertia), &flat(&paper.j)),
        "J: oracle {:?} vs paper {:?}",
        c.frozen_inertia,
        paper.j
    );
    let e_l = relative_max_error(&flat(&c.paper_l), &flat(&paper.lhs));
    assert!(
        close(&flat(&c.paper_l), &flat(&paper.lhs)),
        "L: oracle {:?} vs paper {:?}",
        c.paper_l,
        paper.lhs
    );
    // The paper's zero L12 is the exact cancellation of J12 against C12.
    assert!(
        abs_diff_eq!(c.paper_l[0][1], 0.0, epsilon = 1e-14 * c.paper_l[0][0]),
        "L12 = {}",
        c.paper_l[0][1]
    );

    let compiled = compile(&spec);
    let (mass, _) = interpreter::constants(&compiled, Formulation::Paper);
    let e_gen_l = relative_max_error(&mass[0..6], &upper(&paper.lhs));
    assert!(
        close(&mass[0..6], &upper(&paper.lhs)),
        "L: generator {:?} vs paper {:?}",
        &mass[0..6],
        upper(&paper.lhs)
    );

    // J-hat L = Id, and J-hat against the oracle's L inverted independently (cofactors).
    let mut e_inv = 0.0f64;
    for i in 0..3 {
        for j in 0..3 {
            let p: f64 = (0..3).map(|k| paper.jhat[i][k] * c.paper_l[k][j]).sum();
            let id = if i == j { 1.0 } else { 0.0 };
            e_inv = e_inv.max((p - id).abs());
        }
    }
    assert!(
        abs_diff_eq!(e_inv, 0.0, epsilon = TOLERANCE),
        "J-hat L - Id = {e_inv:e}"
    );
    assert!(paper.d > 0.0, "D = {}", paper.d);

    // The couplings b_k = rho (S2, -S1, 0) (README, "The model"), mu = rho l1 l2 / 4, kappa = mu a^2 beta^2.
    for (n, p) in paper.plates.iter().enumerate() {
        let b = [p.rho * p.s2(), -p.rho * p.s1(), 0.0];
        assert!(
            close(&c.b[n], &b),
            "b_{}: oracle {:?} vs paper {:?} ({:e} relative)",
            n + 1,
            c.b[n],
            b,
            relative_max_error(&c.b[n], &b)
        );
        let mu = p.rho * p.phi2();
        let kappa = mu * p.a * p.a * p.beta() * p.beta();
        assert!(close(&[c.mu[n]], &[mu]), "mu_{}", n + 1);
        assert!(close(&[c.kappa[n]], &[kappa]), "kappa_{}", n + 1);
    }
    eprintln!(
        "matrices: J rel {e_j:.1e}, L (oracle) rel {e_l:.1e}, L (generator) rel {e_gen_l:.1e}, \
         |J-hat L - Id| {e_inv:.1e}, D = {}",
        paper.d
    );
}

/// rhs, control, closed loop and V of the paper, against the oracle and the generator.
#[test]
fn equations_match_the_paper() {
    let (paper, spec) = configuration();
    let oracle = paper_oracle(&spec);
    let compiled = compile(&spec);
    let (_, constants) = interpreter::constants(&compiled, Formulation::Paper);
    let mut rng = Rng::new(0x2545_F491_4F6C_DD1D);
    // worst[source][quantity]: source 0 = oracle, 1 = generator; plus the (op_A) route.
    let mut worst = [[0.0f64; 4]; 2];
    let mut worst_operator = 0.0f64;
    for case in 0..CASES {
        let x = random_state(&mut rng);
        let f = random::torque(&mut rng);
        let reference = [
            paper.rhs(&x, f),
            paper.control(&x).to_vec(),
            paper.closed_loop(&x),
            vec![paper.lyapunov(&x)],
        ];
        let from_oracle = [
            oracle.rhs(&x, f).unwrap(),
            oracle.control(&x).unwrap().to_vec(),
            oracle.closed_loop(&x).unwrap(),
            vec![oracle.lyapunov(&x).unwrap()],
        ];
        let from_generator = [
            run(&compiled.rhs, &x, &f, &constants),
            run(&compiled.control, &x, &f, &constants),
            run(&compiled.closed_loop, &x, &f, &constants),
            run(&compiled.lyapunov, &x, &f, &constants),
        ];
        let names = ["rhs", "control", "closed_loop", "lyapunov"];
        for (s, (source, values)) in [("oracle", &from_oracle), ("generator", &from_generator)]
            .into_iter()
            .enumerate()
        {
            for q in 0..4 {
                let err = relative_max_error(&values[q], &reference[q]);
                worst[s][q] = worst[s][q].max(err);
                assert!(
                    close(&values[q], &reference[q]),
                    "case {case}: {} of the {source} differs from the paper's formulas by {err:e}\n\
                     X = {x:?}\nf = {f:?}\n{source} = {:?}\npaper = {:?}",
                    names[q],
                    values[q],
                    reference[q]
                );
            }
        }
        // The operator form (op_A) + (op_B) is the same wdot as J-hat phi.
        let via_operator = paper.rhs_with(&x, paper.wdot_operator_form(&x, f));
        let err = relative_max_error(&via_operator, &reference[0]);
        worst_operator = worst_operator.max(err);
        assert!(
            close(&via_operator, &reference[0]),
            "case {case}: (op_A) + (op_B) vs (omega_DE): {err:e}"
        );
    }
    eprintln!(
        "paper formulas, {CASES} cases, max relative error: oracle rhs {:.1e} control {:.1e} \
         closed_loop {:.1e} lyapunov {:.1e}; generator rhs {:.1e} control {:.1e} closed_loop {:.1e} \
         lyapunov {:.1e}; (op_A)+(op_B) vs J-hat phi {:.1e}",
        worst[0][0],
        worst[0][1],
        worst[0][2],
        worst[0][3],
        worst[1][0],
        worst[1][1],
        worst[1][2],
        worst[1][3],
        worst_operator
    );
}
