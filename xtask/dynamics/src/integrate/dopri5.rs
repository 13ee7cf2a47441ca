//! Dormand–Prince 5(4) (Hairer's DOPRI5): 7 stages with FSAL, a 4th-order
//! embedded error estimate and the 4th-order continuous extension of
//! Hairer–Nørsett–Wanner, Solving ODEs I, §II.6 (coefficients as in `dopri5.f`).

use super::{Control, Rhs, Scheme, Tolerance, combine, stage_input};

/// Nodes c_i; stage 6 (0-based) is the FSAL stage f(t + h, y_new).
pub(super) const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];

/// Rows of the Butcher matrix as (stage, a_ij); the last row equals `B`.
pub(super) const A: [&[(usize, f64)]; 7] = [
    &[],
    &[(0, 1.0 / 5.0)],
    &[(0, 3.0 / 40.0), (1, 9.0 / 40.0)],
    &[(0, 44.0 / 45.0), (1, -56.0 / 15.0), (2, 32.0 / 9.0)],
    &[
        (0, 19372.0 / 6561.0),
        (1, -25360.0 / 2187.0),
        (2, 64448.0 / 6561.0),
        (3, -212.0 / 729.0),
    ],
    &[
        (0, 9017.0 / 3168.0),
        (1, -355.0 / 33.0),
        (2, 46732.0 / 5247.0),
        (3, 49.0 / 176.0),
        (4, -5103.0 / 18656.0),
    ],
    &B,
];

/// 5th-order weights (propagated solution).
pub(super) const B: [(usize, f64); 5] = [
    (0, 35.0 / 384.0),
    (2, 500.0 / 1113.0),
    (3, 125.0 / 192.0),
    (4, -2187.0 / 6784.0),
    (5, 11.0 / 84.0),
];

/// Error weights b_i − b̂_i (b̂ is the embedded 4th-order solution).
pub(super) const E: [(usize, f64); 6] = [
    (0, 71.0 / 57600.0),
    (2, -71.0 / 16695.0),
    (3, 71.0 / 1920.0),
    (4, -17253.0 / 339200.0),
    (5, 22.0 / 525.0),
    (6, -1.0 / 40.0),
];

/// Dense-output weights (the `d` coefficients of `dopri5.f`).
pub(super) const D: [(usize, f64); 6] = [
    (0, -12715105075.0 / 11282082432.0),
    (2, 87487479700.0 / 32700410799.0),
    (3, -10690763975.0 / 1880347072.0),
    (4, 701980252875.0 / 199316789632.0),
    (5, -1453857185.0 / 822651844.0),
    (6, 69997945.0 / 29380423.0),
];

/// Work vectors, allocated once per integration.
pub(super) struct Dopri5 {
    pub(super) n: usize,
    /// Stage derivatives, stage `s` at `k[s*n..(s+1)*n]`.
    pub(super) k: Vec<f64>,
    ys: Vec<f64>,
    pub(super) y_new: Vec<f64>,
    /// Dense-output coefficients r1..r5 (`rcont` in `dopri5.f`).
    r: Vec<f64>,
}

impl Dopri5 {
    /// Work vectors for a state of dimension `n`.
    pub(super) fn new(n: usize) -> Self {
        Self {
            n,
            k: vec![0.0; 7 * n],
            ys: vec![0.0; n],
            y_new: vec![0.0; n],
            r: vec![0.0; 5 * n],
        }
    }

    /// Fills the dense-output coefficients from the stored stages; needs
    /// only y, y_new and k (no evaluations), so the tests can drive it.
    pub(super) fn dense_coefficients(&mut self, y: &[f64], h: f64) {
        let n = self.n;
        let (r0, rest) = self.r.split_at_mut(n);
        let (r1, rest) = rest.split_at_mut(n);
        let (r2, rest) = rest.split_at_mut(n);
        let (r3, r4) = rest.split_at_mut(n);
        let k0 = &self.k[..n];
        let k6 = &self.k[6 * n..7 * n];
        combine(r4, &D, &self.k, n);
        for i in 0..n {
            let ydiff = self.y_new[i] - y[i];
            let bspl = h * k0[i] - ydiff;
            r0[i] = y[i];
            r1[i] = ydiff;
            r2[i] = bspl;
            r3[i] = ydiff - h * k6[i] - bspl;
            r4[i] *= h;
        }
    }
}

impl Scheme for Dopri5 {
    const ORDER: i32 = 5;
    const CONTROL: Control = Control {
        safe: 0.9,
        fac_min: 0.2,
        fac_max: 10.0,
        beta: 0.04,
        // Hairer: expo1 = 1/5 − 0.75·beta (PI control with beta = 0.04).
        expo: 0.2 - 0.04 * 0.75,
    };

    fn k1_mut(&mut self) -> &mut [f64] {
        &mut self.k[..self.n]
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
        for s in 1..6 {
            stage_input(&mut self.ys, y, h, A[s], &self.k, n);
            rhs.eval(t + C[s] * h, &self.ys, &mut self.k[s * n..(s + 1) * n]);
        }
        stage_input(&mut self.y_new, y, h, &B, &self.k, n);
        rhs.eval(t + h, &self.y_new, &mut self.k[6 * n..7 * n]);

        // ys is free now: reuse it for the error vector.
        combine(&mut self.ys, &E, &self.k, n);
        // The scaled errors in one loop without branches (its divisions run two to a
        // register), their squares summed in order in another.
        let (k6, y_new, y) = (&self.k[6 * n..7 * n], &self.y_new[..n], &y[..n]);
        let e = &mut self.ys[..n];
        let mut finite = true;
        for i in 0..n {
            finite &= y_new[i].is_finite() & k6[i].is_finite();
            let sk = tol.atol + tol.rtol * y[i].abs().max(y_new[i].abs());
            e[i] = h * e[i] / sk;
        }
        if !finite {
            return f64::NAN;
        }
        let sum = e.iter().fold(0.0, |sum, e| sum + e * e);
        (sum / n as f64).sqrt()
    }

    fn finish<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        _rhs: &mut Rhs<F>,
        _t: f64,
        _h: f64,
    ) -> bool {
        // FSAL stage already evaluated (and checked) in `attempt`.
        true
    }

    fn prepare_dense<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        _rhs: &mut Rhs<F>,
        _t: f64,
        h: f64,
        y: &[f64],
    ) {
        self.dense_coefficients(y, h);
    }

    fn dense(&self, theta: f64, out: &mut [f64]) {
        let n = self.n;
        let th1 = 1.0 - theta;
        let r = &self.r;
        for (i, o) in out.iter_mut().enumerate() {
            *o = r[i]
                + theta
                    * (r[n + i]
                        + th1 * (r[2 * n + i] + theta * (r[3 * n + i] + th1 * r[4 * n + i])));
        }
    }

    fn y_new(&self) -> &[f64] {
        &self.y_new
    }

    fn advance(&mut self, y: &mut [f64]) {
        let n = self.n;
        y.copy_from_slice(&self.y_new);
        self.k.copy_within(6 * n..7 * n, 0);
    }
}
