//! Additive (implicit–explicit) Runge–Kutta pairs of Kennedy & Carpenter (*Additive
//! Runge–Kutta schemes for convection–diffusion–reaction equations*, Appl. Numer. Math. 44,
//! 2003, and *Higher-order additive Runge–Kutta schemes for ordinary differential equations*,
//! Appl. Numer. Math. 136, 2019): `y' = L y + N(y)` with the stiff linear part `L` in an
//! L-stable, stiffly accurate ESDIRK and the remainder `N = f - L` in an explicit method
//! sharing its nodes and weights. Coefficients as published (ARK5(4)8L[2]SAb of the 2019
//! paper, ARK4(3)6L[2]SA of the 2003 one).
//!
//! A step is `s` stages; stage `i > 0` solves `(I - h gamma L) Y_i = R_i` with the structured
//! solver of [`crate::linear_part`] (`O(N)`), and evaluates `f(Y_i)` once: `L Y_i` is
//! `(Y_i - R_i) / (h gamma)` and `N(Y_i) = f(Y_i) - L Y_i`, so nothing but the model's
//! right-hand side and `L` is ever needed. Because both tableaux share the weights `b`,
//! `y_new = y + h sum_j b_j f(Y_j)`, and the error estimate is `h sum_j (b_j - b^_j) f(Y_j)`,
//! filtered by `(I - h gamma L)^-1` (Hairer & Wanner's device in RADAU5, one more `O(N)`
//! solve) so that its stiff components, which the L-stable method damps, do not limit the step.
//! The first stage at `y_new` is `f(y_new)`, evaluated when the step is accepted (it also
//! serves the dense output, a cubic Hermite interpolant between the step's ends).

// Index loops over the body's axes and rows read like the formulas they transcribe.
#![allow(clippy::needless_range_loop)]
#![allow(clippy::excessive_precision)]

use super::{Control, Rhs, Scheme, Tolerance};
use crate::linear_part::{ImplicitSolver, LinearPart};

/// One ARK pair: explicit rows `explicit[i][j]` (`j < i`), implicit rows `implicit[i][j]`
/// (`j < i`, the diagonal is `gamma` from the second stage on), shared nodes and weights.
pub(crate) struct Tableau {
    pub stages: usize,
    pub gamma: f64,
    pub explicit: &'static [&'static [f64]],
    pub implicit: &'static [&'static [f64]],
    pub b: &'static [f64],
    /// Weights of the embedded solution.
    pub b_hat: &'static [f64],
    pub c: &'static [f64],
    /// Order of the propagated solution.
    pub order: i32,
    /// Order of the embedded solution.
    pub embedded_order: i32,
}

/// ARK5(4)8L[2]SAb (Kennedy & Carpenter 2019): 8 stages, order 5, embedded order 4.
pub(crate) const ARK548: Tableau = Tableau {
    stages: 8,
    gamma: 2.0 / 9.0,
    explicit: &[
        &[],
        &[4.0 / 9.0],
        &[1.0 / 9.0, 1183333538310.0 / 1827251437969.0],
        &[
            895379019517.0 / 9750411845327.0,
            477606656805.0 / 13473228687314.0,
            -112564739183.0 / 9373365219272.0,
        ],
        &[
            -4458043123994.0 / 13015289567637.0,
            -2500665203865.0 / 9342069639922.0,
            983347055801.0 / 8893519644487.0,
            2185051477207.0 / 2551468980502.0,
        ],
        &[
            -167316361917.0 / 17121522574472.0,
            1605541814917.0 / 7619724128744.0,
            991021770328.0 / 13052792161721.0,
            2342280609577.0 / 11279663441611.0,
            3012424348531.0 / 12792462456678.0,
        ],
        &[
            6680998715867.0 / 14310383562358.0,
            5029118570809.0 / 3897454228471.0,
            2415062538259.0 / 6382199904604.0,
            -3924368632305.0 / 6964820224454.0,
            -4331110370267.0 / 15021686902756.0,
            -3944303808049.0 / 11994238218192.0,
        ],
        &[
            2193717860234.0 / 3570523412979.0,
            2193717860234.0 / 3570523412979.0,
            5952760925747.0 / 18750164281544.0,
            -4412967128996.0 / 6196664114337.0,
            4151782504231.0 / 36106512998704.0,
            572599549169.0 / 6265429158920.0,
            -457874356192.0 / 11306498036315.0,
        ],
    ],
    implicit: &[
        &[],
        &[2.0 / 9.0],
        &[
            2366667076620.0 / 8822750406821.0,
            2366667076620.0 / 8822750406821.0,
        ],
        &[
            -257962897183.0 / 4451812247028.0,
            -257962897183.0 / 4451812247028.0,
            128530224461.0 / 14379561246022.0,
        ],
        &[
            -486229321650.0 / 11227943450093.0,
            -486229321650.0 / 11227943450093.0,
            -225633144460.0 / 6633558740617.0,
            1741320951451.0 / 6824444397158.0,
        ],
        &[
            621307788657.0 / 4714163060173.0,
            621307788657.0 / 4714163060173.0,
            -125196015625.0 / 3866852212004.0,
            940440206406.0 / 7593089888465.0,
            961109811699.0 / 6734810228204.0,
        ],
        &[
            2036305566805.0 / 6583108094622.0,
            2036305566805.0 / 6583108094622.0,
            -3039402635899.0 / 4450598839912.0,
            -1829510709469.0 / 31102090912115.0,
            -286320471013.0 / 6931253422520.0,
            8651533662697.0 / 9642993110008.0,
        ],
        &[
            0.0,
            0.0,
            3517720773327.0 / 20256071687669.0,
            4569610470461.0 / 17934693873752.0,
            2819471173109.0 / 11655438449929.0,
            3296210113763.0 / 10722700128969.0,
            -1142099968913.0 / 5710983926999.0,
        ],
    ],
    b: &[
        0.0,
        0.0,
        3517720773327.0 / 20256071687669.0,
        4569610470461.0 / 17934693873752.0,
        2819471173109.0 / 11655438449929.0,
        3296210113763.0 / 10722700128969.0,
        -1142099968913.0 / 5710983926999.0,
        2.0 / 9.0,
    ],
    b_hat: &[
        0.0,
        0.0,
        520639020421.0 / 8300446712847.0,
        4550235134915.0 / 17827758688493.0,
        1482366381361.0 / 6201654941325.0,
        5551607622171.0 / 13911031047899.0,
        -5266607656330.0 / 36788968843917.0,
        1074053359553.0 / 5740751784926.0,
    ],
    c: &[
        0.0,
        4.0 / 9.0,
        6456083330201.0 / 8509243623797.0,
        1632083962415.0 / 14158861528103.0,
        6365430648612.0 / 17842476412687.0,
        18.0 / 25.0,
        191.0 / 200.0,
        1.0,
    ],
    order: 5,
    embedded_order: 4,
};

/// ARK4(3)6L[2]SA (Kennedy & Carpenter 2003): 6 stages, order 4, embedded order 3.
pub(crate) const ARK436: Tableau = Tableau {
    stages: 6,
    gamma: 1.0 / 4.0,
    explicit: &[
        &[],
        &[1.0 / 2.0],
        &[13861.0 / 62500.0, 6889.0 / 62500.0],
        &[
            -116923316275.0 / 2393684061468.0,
            -2731218467317.0 / 15368042101831.0,
            9408046702089.0 / 11113171139209.0,
        ],
        &[
            -451086348788.0 / 2902428689909.0,
            -2682348792572.0 / 7519795681897.0,
            12662868775082.0 / 11960479115383.0,
            3355817975965.0 / 11060851509271.0,
        ],
        &[
            647845179188.0 / 3216320057751.0,
            73281519250.0 / 8382639484533.0,
            552539513391.0 / 3454668386233.0,
            3354512671639.0 / 8306763924573.0,
            4040.0 / 17871.0,
        ],
    ],
    implicit: &[
        &[],
        &[1.0 / 4.0],
        &[8611.0 / 62500.0, -1743.0 / 31250.0],
        &[
            5012029.0 / 34652500.0,
            -654441.0 / 2922500.0,
            174375.0 / 388108.0,
        ],
        &[
            15267082809.0 / 155376265600.0,
            -71443401.0 / 120774400.0,
            730878875.0 / 902184768.0,
            2285395.0 / 8070912.0,
        ],
        &[
            82889.0 / 524892.0,
            0.0,
            15625.0 / 83664.0,
            69875.0 / 102672.0,
            -2260.0 / 8211.0,
        ],
    ],
    b: &[
        82889.0 / 524892.0,
        0.0,
        15625.0 / 83664.0,
        69875.0 / 102672.0,
        -2260.0 / 8211.0,
        1.0 / 4.0,
    ],
    b_hat: &[
        4586570599.0 / 29645900160.0,
        0.0,
        178811875.0 / 945068544.0,
        814220225.0 / 1159782912.0,
        -3700637.0 / 11593932.0,
        61727.0 / 225920.0,
    ],
    c: &[0.0, 1.0 / 2.0, 83.0 / 250.0, 31.0 / 50.0, 17.0 / 20.0, 1.0],
    order: 4,
    embedded_order: 3,
};

/// Stage derivatives, work vectors and the factored implicit operator of one integration.
pub(crate) struct Ark<'a> {
    n: usize,
    tableau: &'static Tableau,
    part: &'a LinearPart,
    solver: ImplicitSolver,
    /// `f(Y_j)`, stage `j` at `f[j*n..(j+1)*n]`.
    pub(super) f: Vec<f64>,
    /// `L Y_j`, likewise.
    pub(super) lin: Vec<f64>,
    /// The stage's right-hand side `R_i`.
    r: Vec<f64>,
    pub(super) y_new: Vec<f64>,
    /// `f(y_new)`, the next step's first stage.
    pub(super) f_new: Vec<f64>,
    /// The step's start for the dense output.
    pub(super) y_old: Vec<f64>,
    pub(super) h_dense: f64,
    /// The previous step's start `y`, `f(y)` and length, for the quintic dense output
    /// (valid once a step has been accepted).
    pub(super) y_prev: Vec<f64>,
    pub(super) f_prev: Vec<f64>,
    pub(super) h_prev: f64,
    pub(super) has_prev: bool,
    /// The length of the last attempted step.
    h_attempt: f64,
    /// The error norm's weights: `omega_j |A^-1 b_j|` for `q_j`, `|A^-1 b_j|` for `qdot_j`, 1
    /// for the body's coordinates.
    weight: Vec<f64>,
    /// Whether `lin` holds `L y` of the current step's start.
    first_stage_ready: bool,
}

impl<'a> Ark<'a> {
    /// Work space for `tableau` on the model whose linear part is `part`.
    pub(crate) fn new(tableau: &'static Tableau, part: &'a LinearPart) -> Ark<'a> {
        let n = part.dim();
        let s = tableau.stages;
        Ark {
            n,
            tableau,
            part,
            solver: ImplicitSolver::new(part),
            f: vec![0.0; s * n],
            lin: vec![0.0; s * n],
            r: vec![0.0; n],
            y_new: vec![0.0; n],
            f_new: vec![0.0; n],
            y_old: vec![0.0; n],
            h_dense: 0.0,
            y_prev: vec![0.0; n],
            f_prev: vec![0.0; n],
            h_prev: 0.0,
            has_prev: false,
            h_attempt: 0.0,
            weight: (0..n)
                .map(|i| {
                    let modes = part.modes.len();
                    let reach = |j: usize| {
                        let m = &part.modes[j];
                        let s = m.stiffness_load;
                        (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt() / m.omega_squared
                    };
                    match i.checked_sub(crate::linear_part::BODY) {
                        Some(j) if j < modes => part.modes[j].omega_squared.sqrt() * reach(j),
                        Some(j) if j < 2 * modes => reach(j - modes),
                        _ => 1.0,
                    }
                })
                .collect(),
            first_stage_ready: false,
        }
    }

    /// The step-size controller of a pair whose embedded solution has order `p`: the error
    /// estimate is `O(h^(p+1))`; PI control as in `dopri5.f`.
    pub(crate) const fn control(tableau: &Tableau) -> Control {
        let beta = 0.04;
        Control {
            safe: 0.9,
            fac_min: 0.2,
            fac_max: 5.0,
            beta,
            expo: 1.0 / (tableau.embedded_order as f64 + 1.0) - 0.75 * beta,
        }
    }
}

impl Ark<'_> {
    /// The dense output from the second step on: the quintic Hermite interpolant of the values
    /// and derivatives at the previous step's start, this step's start and its end (nodes
    /// `-h_prev, 0, h`, Newton form on the doubled nodes). Its error is `O(h^6)`, below the
    /// method's own `O(h^5)`; the cubic one on the step alone (`O(h^4)`) set the error on the
    /// output grid at loose tolerances (README, "Simulation paced by the body").
    fn quintic_dense(&self, theta: f64, out: &mut [f64]) {
        let n = self.n;
        let (a, c) = (-self.h_prev, self.h_dense);
        let x = theta * c;
        // Products of the Newton basis at x: (x - a)^2, (x - a)^2 x, (x - a)^2 x^2,
        // (x - a)^2 x^2 (x - c).
        let p2 = (x - a) * (x - a);
        let p3 = p2 * x;
        let p4 = p3 * x;
        let p5 = p4 * (x - c);
        let (ba, cb, ca) = (-a, c, c - a);
        for k in 0..n {
            let (ya, yb, yc) = (self.y_prev[k], self.y_old[k], self.y_new[k]);
            let (da, db, dc) = (self.f_prev[k], self.f[k], self.f_new[k]);
            let s_ab = (yb - ya) / ba;
            let s_bc = (yc - yb) / cb;
            let d2_0 = (s_ab - da) / ba;
            let d2_1 = (db - s_ab) / ba;
            let d2_2 = (s_bc - db) / cb;
            let d2_3 = (dc - s_bc) / cb;
            let d3_0 = (d2_1 - d2_0) / ba;
            let d3_1 = (d2_2 - d2_1) / ca;
            let d3_2 = (d2_3 - d2_2) / cb;
            let d4_0 = (d3_1 - d3_0) / ca;
            let d4_1 = (d3_2 - d3_1) / ca;
            let d5 = (d4_1 - d4_0) / ca;
            out[k] = ya + da * (x - a) + d2_0 * p2 + d3_0 * p3 + d4_0 * p4 + d5 * p5;
        }
    }
}

impl Scheme for Ark<'_> {
    // The type's defaults; every instance answers with its tableau's (`order`, `control`).
    const ORDER: i32 = 5;
    const CONTROL: Control = Ark::control(&ARK548);

    fn control(&self) -> Control {
        Ark::control(self.tableau)
    }

    fn order(&self) -> i32 {
        self.tableau.order
    }

    fn k1_mut(&mut self) -> &mut [f64] {
        self.first_stage_ready = false;
        self.has_prev = false;
        &mut self.f[..self.n]
    }

    fn attempt<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        rhs: &mut Rhs<F>,
        t: f64,
        h: f64,
        y: &[f64],
        tol: Tolerance,
    ) -> f64 {
        let n = self.n;
        let tab = self.tableau;
        self.h_attempt = h;
        if !self.first_stage_ready {
            self.part.apply(y, &mut self.lin[..n]);
            self.first_stage_ready = true;
        }
        let hg = h * tab.gamma;
        if !self.solver.prepare(self.part, hg) {
            return f64::NAN;
        }
        for i in 1..tab.stages {
            // R_i = y + h sum_j [aE_ij f_j + (aI_ij - aE_ij) L Y_j].
            self.r.copy_from_slice(y);
            for (j, (&ae, &ai)) in tab.explicit[i].iter().zip(tab.implicit[i]).enumerate() {
                let (cf, cl) = (h * ae, h * (ai - ae));
                let fj = &self.f[j * n..(j + 1) * n];
                let lj = &self.lin[j * n..(j + 1) * n];
                for ((r, &fv), &lv) in self.r.iter_mut().zip(fj).zip(lj) {
                    *r += cf * fv + cl * lv;
                }
            }
            // Y_i (in `y_new`, free until the end of the step), then L Y_i and f(Y_i).
            self.solver.solve(self.part, &self.r, &mut self.y_new);
            let inv = 1.0 / hg;
            let li = &mut self.lin[i * n..(i + 1) * n];
            for ((l, &yv), &rv) in li.iter_mut().zip(&self.y_new).zip(&self.r) {
                *l = (yv - rv) * inv;
            }
            rhs.eval(
                t + tab.c[i] * h,
                &self.y_new,
                &mut self.f[i * n..(i + 1) * n],
            );
        }
        for k in 0..n {
            let (mut inc, mut est) = (0.0, 0.0);
            for j in 0..tab.stages {
                let fv = self.f[j * n + k];
                inc += tab.b[j] * fv;
                est += (tab.b[j] - tab.b_hat[j]) * fv;
            }
            let yn = y[k] + h * inc;
            if !yn.is_finite() {
                return f64::NAN;
            }
            self.y_new[k] = yn;
            self.r[k] = h * est;
        }
        // The estimate filtered by (I - h gamma L)^-1, as in Hairer's RADAU5: its stiff
        // components, which the L-stable method damps anyway, do not shrink the step.
        self.solver.solve(self.part, &self.r, &mut self.f_new);
        // The body's coordinates are measured each against itself, as DOP853 measures every
        // coordinate (so that `rtol` means the same on the body for both). A modal error counts
        // by the rate it gives the body (qdot_j by |A^-1 b_j|, q_j by omega_j |A^-1 b_j|, what
        // it rings with), relative to the largest coordinate of the state in the same units:
        // the step is paced by what the body feels, not by each vibration's own (tiny) size.
        let mut size: f64 = 0.0;
        for ((&w, &yo), &yn) in self.weight.iter().zip(y).zip(&self.y_new) {
            size = size.max(w * yo.abs()).max(w * yn.abs());
        }
        let modal_scale = tol.atol + tol.rtol * size;
        let mut err = 0.0;
        for (i, (&e, &w)) in self.f_new.iter().zip(&self.weight).enumerate() {
            let sk = if i < crate::linear_part::BODY {
                tol.atol + tol.rtol * y[i].abs().max(self.y_new[i].abs())
            } else {
                modal_scale
            };
            err += (w * e / sk) * (w * e / sk);
        }
        let err = (err / n as f64).sqrt();
        if err.is_finite() { err } else { f64::NAN }
    }

    fn finish<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        rhs: &mut Rhs<F>,
        t: f64,
        h: f64,
    ) -> bool {
        rhs.eval(t + h, &self.y_new, &mut self.f_new);
        self.f_new.iter().all(|v| v.is_finite())
    }

    fn prepare_dense<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        _rhs: &mut Rhs<F>,
        _t: f64,
        h: f64,
        y: &[f64],
    ) {
        self.y_old.copy_from_slice(y);
        self.h_dense = h;
    }

    fn dense(&self, theta: f64, out: &mut [f64]) {
        if self.has_prev {
            return self.quintic_dense(theta, out);
        }
        // First step: cubic Hermite between (y, f(y)) and (y_new, f(y_new)).
        let h = self.h_dense;
        let t2 = theta * theta;
        let t3 = t2 * theta;
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = (t3 - 2.0 * t2 + theta) * h;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = (t3 - t2) * h;
        for (k, o) in out.iter_mut().enumerate() {
            *o = h00 * self.y_old[k] + h10 * self.f[k] + h01 * self.y_new[k] + h11 * self.f_new[k];
        }
    }

    fn y_new(&self) -> &[f64] {
        &self.y_new
    }

    fn advance(&mut self, y: &mut [f64]) {
        let n = self.n;
        self.y_prev.copy_from_slice(y);
        self.f_prev.copy_from_slice(&self.f[..n]);
        self.h_prev = self.h_attempt;
        self.has_prev = true;
        y.copy_from_slice(&self.y_new);
        self.f[..n].copy_from_slice(&self.f_new);
        self.first_stage_ready = false;
    }
}
