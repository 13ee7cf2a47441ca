//! DOP853: Dormand–Prince 8(5,3) as implemented in Hairer's `dop853.f`
//! (Hairer–Nørsett–Wanner, Solving ODEs I, §II.10): 12 stages, FSAL, an error
//! estimate built from embedded 5th- and 3rd-order solutions, and a 7th-order
//! continuous extension that costs 3 extra stages on steps that need it.
//!
//! Coefficients keep the published digits of `dop853.f` so that they can be
//! compared line by line; stage indices are 0-based (`a_ij` → `(j-1, a_ij)` in
//! row `i-1`). Stage 12 is f(t + h, y_new), stages 13–15 are the dense-output
//! stages (`c14`, `c15`, `c16` in the Fortran).

#![allow(clippy::excessive_precision)]

use super::{BLOCK, Control, Rhs, Scheme, Tolerance, combine, combine_block, stage_input};

/// Nodes c_i of all 16 stages (12 main, FSAL, 3 dense-output stages).
pub(super) const C: [f64; 16] = [
    0.0,
    0.526001519587677318785587544488e-01,
    0.789002279381515978178381316732e-01,
    0.118350341907227396726757197510e+00,
    0.281649658092772603273242802490e+00,
    0.333333333333333333333333333333e+00,
    0.25e+00,
    0.307692307692307692307692307692e+00,
    0.651282051282051282051282051282e+00,
    0.6e+00,
    0.857142857142857142857142857142e+00,
    1.0,
    1.0,
    0.1e+00,
    0.2e+00,
    0.777777777777777777777777777778e+00,
];

/// Butcher rows of all 16 stages; row 12 (FSAL) is `B`.
pub(super) const A: [&[(usize, f64)]; 16] = [
    &[],
    &[(0, 5.26001519587677318785587544488e-2)],
    &[
        (0, 1.97250569845378994544595329183e-2),
        (1, 5.91751709536136983633785987549e-2),
    ],
    &[
        (0, 2.95875854768068491816892993775e-2),
        (2, 8.87627564304205475450678981324e-2),
    ],
    &[
        (0, 2.41365134159266685502369798665e-1),
        (2, -8.84549479328286085344864962717e-1),
        (3, 9.24834003261792003115737966543e-1),
    ],
    &[
        (0, 3.7037037037037037037037037037e-2),
        (3, 1.70828608729473871279604482173e-1),
        (4, 1.25467687566822425016691814123e-1),
    ],
    &[
        (0, 3.7109375e-2),
        (3, 1.70252211019544039314978060272e-1),
        (4, 6.02165389804559606850219397283e-2),
        (5, -1.7578125e-2),
    ],
    &[
        (0, 3.70920001185047927108779319836e-2),
        (3, 1.70383925712239993810214054705e-1),
        (4, 1.07262030446373284651809199168e-1),
        (5, -1.53194377486244017527936158236e-2),
        (6, 8.27378916381402288758473766002e-3),
    ],
    &[
        (0, 6.24110958716075717114429577812e-1),
        (3, -3.36089262944694129406857109825e0),
        (4, -8.68219346841726006818189891453e-1),
        (5, 2.75920996994467083049415600797e1),
        (6, 2.01540675504778934086186788979e1),
        (7, -4.34898841810699588477366255144e1),
    ],
    &[
        (0, 4.77662536438264365890433908527e-1),
        (3, -2.48811461997166764192642586468e0),
        (4, -5.90290826836842996371446475743e-1),
        (5, 2.12300514481811942347288949897e1),
        (6, 1.52792336328824235832596922938e1),
        (7, -3.32882109689848629194453265587e1),
        (8, -2.03312017085086261358222928593e-2),
    ],
    &[
        (0, -9.3714243008598732571704021658e-1),
        (3, 5.18637242884406370830023853209e0),
        (4, 1.09143734899672957818500254654e0),
        (5, -8.14978701074692612513997267357e0),
        (6, -1.85200656599969598641566180701e1),
        (7, 2.27394870993505042818970056734e1),
        (8, 2.49360555267965238987089396762e0),
        (9, -3.0467644718982195003823669022e0),
    ],
    &[
        (0, 2.27331014751653820792359768449e0),
        (3, -1.05344954667372501984066689879e1),
        (4, -2.00087205822486249909675718444e0),
        (5, -1.79589318631187989172765950534e1),
        (6, 2.79488845294199600508499808837e1),
        (7, -2.85899827713502369474065508674e0),
        (8, -8.87285693353062954433549289258e0),
        (9, 1.23605671757943030647266201528e1),
        (10, 6.43392746015763530355970484046e-1),
    ],
    &B,
    &[
        (0, 5.61675022830479523392909219681e-2),
        (6, 2.53500210216624811088794765333e-1),
        (7, -2.46239037470802489917441475441e-1),
        (8, -1.24191423263816360469010140626e-1),
        (9, 1.5329179827876569731206322685e-1),
        (10, 8.20105229563468988491666602057e-3),
        (11, 7.56789766054569976138603589584e-3),
        (12, -8.298e-3),
    ],
    &[
        (0, 3.18346481635021405060768473261e-2),
        (5, 2.83009096723667755288322961402e-2),
        (6, 5.35419883074385676223797384372e-2),
        (7, -5.49237485713909884646569340306e-2),
        (10, -1.08347328697249322858509316994e-4),
        (11, 3.82571090835658412954920192323e-4),
        (12, -3.40465008687404560802977114492e-4),
        (13, 1.41312443674632500278074618366e-1),
    ],
    &[
        (0, -4.28896301583791923408573538692e-1),
        (5, -4.69762141536116384314449447206e0),
        (6, 7.68342119606259904184240953878e0),
        (7, 4.06898981839711007970213554331e0),
        (8, 3.56727187455281109270669543021e-1),
        (12, -1.39902416515901462129418009734e-3),
        (13, 2.9475147891527723389556272149e0),
        (14, -9.15095847217987001081870187138e0),
    ],
];

/// 8th-order weights (propagated solution).
pub(super) const B: [(usize, f64); 8] = [
    (0, 5.42937341165687622380535766363e-2),
    (5, 4.45031289275240888144113950566e0),
    (6, 1.89151789931450038304281599044e0),
    (7, -5.8012039600105847814672114227e0),
    (8, 3.1116436695781989440891606237e-1),
    (9, -1.52160949662516078556178806805e-1),
    (10, 2.01365400804030348374776537501e-1),
    (11, 4.47106157277725905176885569043e-2),
];

/// Weights of the embedded 3rd-order solution (`bhh` in `dop853.f`).
pub(super) const BHH: [(usize, f64); 3] = [
    (0, 0.244094488188976377952755905512e+00),
    (8, 0.733846688281611857341361741547e+00),
    (11, 0.220588235294117647058823529412e-01),
];

/// b − b̂₅: difference to the embedded 5th-order solution (`er` in `dop853.f`).
pub(super) const ER: [(usize, f64); 8] = [
    (0, 0.1312004499419488073250102996e-01),
    (5, -0.1225156446376204440720569753e+01),
    (6, -0.4957589496572501915214079952e+00),
    (7, 0.1664377182454986536961530415e+01),
    (8, -0.3503288487499736816886487290e+00),
    (9, 0.3341791187130174790297318841e+00),
    (10, 0.8192320648511571246570742613e-01),
    (11, -0.2235530786388629525884427845e-01),
];

/// Dense-output rows d4, d5, d6, d7 of `dop853.f` over all 16 stages.
pub(super) const D: [[(usize, f64); 12]; 4] = [
    [
        (0, -0.84289382761090128651353491142e+01),
        (5, 0.56671495351937776962531783590e+00),
        (6, -0.30689499459498916912797304727e+01),
        (7, 0.23846676565120698287728149680e+01),
        (8, 0.21170345824450282767155149946e+01),
        (9, -0.87139158377797299206789907490e+00),
        (10, 0.22404374302607882758541771650e+01),
        (11, 0.63157877876946881815570249290e+00),
        (12, -0.88990336451333310820698117400e-01),
        (13, 0.18148505520854727256656404962e+02),
        (14, -0.91946323924783554000451984436e+01),
        (15, -0.44360363875948939664310572000e+01),
    ],
    [
        (0, 0.10427508642579134603413151009e+02),
        (5, 0.24228349177525818288430175319e+03),
        (6, 0.16520045171727028198505394887e+03),
        (7, -0.37454675472269020279518312152e+03),
        (8, -0.22113666853125306036270938578e+02),
        (9, 0.77334326684722638389603898808e+01),
        (10, -0.30674084731089398182061213626e+02),
        (11, -0.93321305264302278729567221706e+01),
        (12, 0.15697238121770843886131091075e+02),
        (13, -0.31139403219565177677282850411e+02),
        (14, -0.93529243588444783865713862664e+01),
        (15, 0.35816841486394083752465898540e+02),
    ],
    [
        (0, 0.19985053242002433820987653617e+02),
        (5, -0.38703730874935176555105901742e+03),
        (6, -0.18917813819516756882830838328e+03),
        (7, 0.52780815920542364900561016686e+03),
        (8, -0.11573902539959630126141871134e+02),
        (9, 0.68812326946963000169666922661e+01),
        (10, -0.10006050966910838403183860980e+01),
        (11, 0.77771377980534432092869265740e+00),
        (12, -0.27782057523535084065932004339e+01),
        (13, -0.60196695231264120758267380846e+02),
        (14, 0.84320405506677161018159903784e+02),
        (15, 0.11992291136182789328035130030e+02),
    ],
    [
        (0, -0.25693933462703749003312586129e+02),
        (5, -0.15418974869023643374053993627e+03),
        (6, -0.23152937917604549567536039109e+03),
        (7, 0.35763911791061412378285349910e+03),
        (8, 0.93405324183624310003907691704e+02),
        (9, -0.37458323136451633156875139351e+02),
        (10, 0.10409964950896230045147246184e+03),
        (11, 0.29840293426660503123344363579e+02),
        (12, -0.43533456590011143754432175058e+02),
        (13, 0.96324553959188282948394950600e+02),
        (14, -0.39177261675615439165231486172e+02),
        (15, -0.14972683625798562581422125276e+03),
    ],
];

/// Work vectors, allocated once per integration.
pub(super) struct Dop853 {
    pub(super) n: usize,
    /// Stage derivatives, stage `s` at `k[s*n..(s+1)*n]` (16 stages).
    pub(super) k: Vec<f64>,
    ys: Vec<f64>,
    pub(super) y_new: Vec<f64>,
    /// Dense-output coefficients (`cont` in `dop853.f`), 8 blocks of n.
    cont: Vec<f64>,
}

impl Dop853 {
    /// Work vectors for a state of dimension `n`.
    pub(super) fn new(n: usize) -> Self {
        Self {
            n,
            k: vec![0.0; 16 * n],
            ys: vec![0.0; n],
            y_new: vec![0.0; n],
            cont: vec![0.0; 8 * n],
        }
    }

    /// Fills the dense-output coefficients from stages 0–15, y and y_new;
    /// no evaluations, so the tests can drive it with synthetic stages.
    pub(super) fn dense_coefficients(&mut self, y: &[f64], h: f64) {
        let n = self.n;
        let (c0, rest) = self.cont.split_at_mut(n);
        let (c1, rest) = rest.split_at_mut(n);
        let (c2, rest) = rest.split_at_mut(n);
        let (c3, rest) = rest.split_at_mut(n);
        for (r, block) in rest.chunks_exact_mut(n).enumerate() {
            combine(block, &D[r], &self.k, n);
            for v in block.iter_mut() {
                *v *= h;
            }
        }
        let k0 = &self.k[..n];
        let k12 = &self.k[12 * n..13 * n];
        for i in 0..n {
            let ydiff = self.y_new[i] - y[i];
            let bspl = h * k0[i] - ydiff;
            c0[i] = y[i];
            c1[i] = ydiff;
            c2[i] = bspl;
            c3[i] = ydiff - h * k12[i] - bspl;
        }
    }
}

impl Scheme for Dop853 {
    const ORDER: i32 = 8;
    const CONTROL: Control = Control {
        safe: 0.9,
        fac_min: 0.333,
        fac_max: 6.0,
        beta: 0.0,
        expo: 1.0 / 8.0,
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
        for s in 1..12 {
            stage_input(&mut self.ys, y, h, A[s], &self.k, n);
            rhs.eval(t + C[s] * h, &self.ys, &mut self.k[s * n..(s + 1) * n]);
        }
        stage_input(&mut self.y_new, y, h, &B, &self.k, n);

        // Hairer's combined estimate: err5² / sqrt(err5² + 0.01·err3²) behaves
        // like an 8th-order estimate yet stays robust when err3 is tiny.
        let k = &self.k;
        let (mut err5, mut err3) = (0.0, 0.0);
        // By blocks (see `BLOCK`): the two error combinations of a block, then their norms.
        let mut e3 = [0.0; BLOCK];
        let mut e5 = [0.0; BLOCK];
        let mut low = [0.0; BLOCK];
        let mut start = 0;
        while start < n {
            let end = (start + BLOCK).min(n);
            let len = end - start;
            // e3 = (sum B k) - (sum BHH k), each sum in the order of its weights.
            combine_block(&mut e3[..len], &B, k, n, start);
            combine_block(&mut low[..len], &BHH, k, n, start);
            for (v, l) in e3[..len].iter_mut().zip(&low[..len]) {
                *v -= l;
            }
            combine_block(&mut e5[..len], &ER, k, n, start);
            // The scaled errors in one loop without branches (its divisions run two to a
            // register), their squares summed in order in another.
            let mut finite = true;
            let (e3, e5) = (&mut e3[..len], &mut e5[..len]);
            let (y, y_new) = (&y[start..end], &self.y_new[start..end]);
            for i in 0..len {
                finite &= y_new[i].is_finite();
                let sk = tol.atol + tol.rtol * y[i].abs().max(y_new[i].abs());
                e3[i] /= sk;
                e5[i] /= sk;
            }
            if !finite {
                return f64::NAN;
            }
            for (a, b) in e3.iter().zip(e5.iter()) {
                err3 += a * a;
                err5 += b * b;
            }
            start = end;
        }
        let mut deno = err5 + 0.01 * err3;
        if deno <= 0.0 {
            deno = 1.0;
        }
        let err = h.abs() * err5 * (1.0 / (n as f64 * deno)).sqrt();
        if err.is_finite() { err } else { f64::NAN }
    }

    fn finish<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        rhs: &mut Rhs<F>,
        t: f64,
        h: f64,
    ) -> bool {
        let n = self.n;
        let k12 = &mut self.k[12 * n..13 * n];
        rhs.eval(t + h, &self.y_new, k12);
        k12.iter().all(|v| v.is_finite())
    }

    fn prepare_dense<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        rhs: &mut Rhs<F>,
        t: f64,
        h: f64,
        y: &[f64],
    ) {
        let n = self.n;
        for s in 13..16 {
            stage_input(&mut self.ys, y, h, A[s], &self.k, n);
            rhs.eval(t + C[s] * h, &self.ys, &mut self.k[s * n..(s + 1) * n]);
        }
        self.dense_coefficients(y, h);
    }

    fn dense(&self, theta: f64, out: &mut [f64]) {
        let n = self.n;
        let s1 = 1.0 - theta;
        let c = |b: usize, i: usize| self.cont[b * n + i];
        for (i, o) in out.iter_mut().enumerate() {
            let conpar = c(4, i) + theta * (c(5, i) + s1 * (c(6, i) + theta * c(7, i)));
            *o = c(0, i) + theta * (c(1, i) + s1 * (c(2, i) + theta * (c(3, i) + s1 * conpar)));
        }
    }

    fn y_new(&self) -> &[f64] {
        &self.y_new
    }

    fn advance(&mut self, y: &mut [f64]) {
        let n = self.n;
        y.copy_from_slice(&self.y_new);
        self.k.copy_within(12 * n..13 * n, 0);
    }
}
