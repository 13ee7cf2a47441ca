//! Beam functions: the eigenfunctions of the Euler-Bernoulli beam `X'''' = b^4 X` on
//! `xi in [0, 1]` for every ordered pair of end conditions, and their integrals in closed form.
//!
//! The textbook forms (`cosh - cos - s (sinh - sin)`) cancel catastrophically once `b` is a few
//! tens, because `cosh(b xi)` and `s sinh(b xi)` are both of order `e^b`. Here every function is
//! held instead as an exact combination of functions that stay bounded by one on `[0, 1]`:
//!
//! `X(xi) = c0 + c1 xi + e0 e^{-b xi} + e1 e^{-b (1 - xi)} + c cos(b xi) + s sin(b xi)`,
//!
//! with every coefficient of order one (the large `e^b` of `cosh` is folded into `e1`, which is
//! computed from a cancellation-free formula). Derivatives and the mirror `xi -> 1 - xi` map
//! this form into itself, so all ends and all derivative orders share one representation.
//!
//! The families, with `s` and the frequency equation of each (left end first):
//!
//! | ends | functions | `b` from |
//! |------|-----------|----------|
//! | S-S  | `sin(k pi xi)` | `b = k pi` |
//! | C-C  | `cosh - cos - s (sinh - sin)`, `s = (cosh b - cos b) / (sinh b - sin b)` | `cos b cosh b = 1` |
//! | F-F  | `1`, `2 xi - 1`, then `cosh + cos - s (sinh + sin)`, the same `s` | `cos b cosh b = 1` |
//! | C-F  | `cosh - cos - s (sinh - sin)`, `s = (cosh b + cos b) / (sinh b + sin b)` | `cos b cosh b = -1` |
//! | C-S  | `cosh - cos - s (sinh - sin)`, `s = coth b` | `tan b = tanh b` |
//! | S-F  | `xi`, then `sin + r sinh`, `r = sin b / sinh b` | `tan b = tanh b` |
//!
//! (arguments `b xi` unless written otherwise); F-C, S-C and F-S are the mirrors of C-F, C-S and
//! S-F. Functions are listed in ascending `b`, rigid ones (`b = 0`) first.
//!
//! Integrals over `[0, 1]` of one function, of `xi` times one, and of products of two (with
//! derivatives) are exact: each bounded function is a sum of complex exponentials
//! `x^n e^{z (x - x0)}` anchored at the end where they are largest, so every product is again
//! such a term and integrates to `∫_0^1 x^n e^{z x} dx`, a closed form in `e^z` (evaluated by its
//! Taylor series when `|z|` is small, where the closed form would cancel).

use model_spec::Edge;

/// One beam function (or a derivative of one) in the bounded form of the module doc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamFunction {
    /// `b`, the rate of the exponentials and the frequency of the trigonometric part; the beam
    /// eigenvalue is `b^4`. Zero for the rigid functions.
    pub rate: f64,
    /// `c0`.
    pub constant: f64,
    /// `c1`, the coefficient of `xi`.
    pub linear: f64,
    /// `e0`, the coefficient of `e^{-b xi}`.
    pub decay_left: f64,
    /// `e1`, the coefficient of `e^{-b (1 - xi)}`.
    pub decay_right: f64,
    /// The coefficient of `cos(b xi)`.
    pub cosine: f64,
    /// The coefficient of `sin(b xi)`.
    pub sine: f64,
}

impl BeamFunction {
    /// A rigid function `c0 + c1 xi`.
    fn rigid(constant: f64, linear: f64) -> Self {
        Self {
            rate: 0.0,
            constant,
            linear,
            decay_left: 0.0,
            decay_right: 0.0,
            cosine: 0.0,
            sine: 0.0,
        }
    }

    /// `X(xi)`.
    pub fn value(&self, xi: f64) -> f64 {
        let b = self.rate;
        let (sin, cos) = (b * xi).sin_cos();
        self.constant
            + self.linear * xi
            + self.decay_left * (-b * xi).exp()
            + self.decay_right * (-b * (1.0 - xi)).exp()
            + self.cosine * cos
            + self.sine * sin
    }

    /// `dX/dxi`, exactly, in the same form.
    pub fn derivative(&self) -> Self {
        let b = self.rate;
        Self {
            rate: b,
            constant: self.linear,
            linear: 0.0,
            decay_left: -b * self.decay_left,
            decay_right: b * self.decay_right,
            // cos' = -b sin, sin' = b cos
            cosine: b * self.sine,
            sine: -b * self.cosine,
        }
    }

    /// The derivative of the given order.
    pub fn derivative_of_order(&self, order: usize) -> Self {
        (0..order).fold(*self, |f, _| f.derivative())
    }

    /// The value of the derivative of the given order at `xi` (order 0 is [`Self::value`]).
    pub fn derivative_value(&self, order: usize, xi: f64) -> f64 {
        self.derivative_of_order(order).value(xi)
    }

    /// `X(1 - xi)`, in the same form: the exponentials swap ends and
    /// `cos b (1 - xi) = cos b cos b xi + sin b sin b xi`, `sin b (1 - xi) = sin b cos b xi -
    /// cos b sin b xi`.
    pub fn mirrored(&self) -> Self {
        let (sb, cb) = self.rate.sin_cos();
        Self {
            rate: self.rate,
            constant: self.constant + self.linear,
            linear: -self.linear,
            decay_left: self.decay_right,
            decay_right: self.decay_left,
            cosine: self.cosine * cb + self.sine * sb,
            sine: self.cosine * sb - self.sine * cb,
        }
    }
}

/// The first functions of the beam with the given ends (`left` at `xi = 0`).
#[derive(Clone, Debug, PartialEq)]
pub struct Family {
    /// The condition at `xi = 0`.
    pub left: Edge,
    /// The condition at `xi = 1`.
    pub right: Edge,
    /// `X_1 .. X_M`, ascending in `b`, rigid functions first.
    pub functions: Vec<BeamFunction>,
}

/// The first `count` beam functions with the given ends (see the module doc for the forms).
pub fn family(left: Edge, right: Edge, count: usize) -> Family {
    use Edge::{Clamped as C, Free as F, SimplySupported as S};
    let elastic = |equation: Equation, shape: fn(f64) -> BeamFunction, first: usize| {
        (1..)
            .map(move |k| shape(root(equation, k)))
            .take(count.saturating_sub(first))
    };
    let functions: Vec<BeamFunction> = match (left, right) {
        (S, S) => (1..=count).map(simply_supported).collect(),
        (C, C) => elastic(Equation::CosCoshOne, clamped_clamped, 0).collect(),
        (F, F) => [
            BeamFunction::rigid(1.0, 0.0),
            BeamFunction::rigid(-1.0, 2.0),
        ]
        .into_iter()
        .chain(elastic(Equation::CosCoshOne, free_free, 2))
        .take(count)
        .collect(),
        (C, F) => elastic(Equation::CosCoshMinusOne, clamped_free, 0).collect(),
        (C, S) => elastic(Equation::TanTanh, clamped_supported, 0).collect(),
        (S, F) => std::iter::once(BeamFunction::rigid(0.0, 1.0))
            .chain(elastic(Equation::TanTanh, supported_free, 1))
            .take(count)
            .collect(),
        (F, C) | (S, C) | (F, S) => family(right, left, count)
            .functions
            .iter()
            .map(BeamFunction::mirrored)
            .collect(),
    };
    Family {
        left,
        right,
        functions,
    }
}

/// The frequency equations, each written in a form that is bounded and well conditioned at its
/// roots for every `b` (no `cosh b` that overflows, no difference of large numbers).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Equation {
    /// `cos b cosh b = 1` as `cos b - sech b = 0`; roots near `(k + 1/2) pi`.
    CosCoshOne,
    /// `cos b cosh b = -1` as `cos b + sech b = 0`; roots near `(k - 1/2) pi`.
    CosCoshMinusOne,
    /// `tan b = tanh b` as `sin b - cos b tanh b = 0`; roots near `(k + 1/4) pi`.
    TanTanh,
}

/// `sech b`, without overflow.
fn sech(b: f64) -> f64 {
    let q = (-b).exp();
    2.0 * q / (1.0 + q * q)
}

/// The equation's left side and its derivative at `b`.
fn residual(equation: Equation, b: f64) -> (f64, f64) {
    let (sin, cos) = b.sin_cos();
    let (sech, tanh) = (sech(b), b.tanh());
    match equation {
        Equation::CosCoshOne => (cos - sech, -sin + sech * tanh),
        Equation::CosCoshMinusOne => (cos + sech, -sin - sech * tanh),
        Equation::TanTanh => (sin - cos * tanh, cos + sin * tanh - cos * sech * sech),
    }
}

/// The `k`-th positive root (`k >= 1`): Newton from the asymptotic value, kept inside a bracket
/// of half-width 1/2 around it (which holds exactly one root) by bisection.
fn root(equation: Equation, k: usize) -> f64 {
    let offset = match equation {
        Equation::CosCoshOne => 0.5,
        Equation::CosCoshMinusOne => -0.5,
        Equation::TanTanh => 0.25,
    };
    let guess = (k as f64 + offset) * std::f64::consts::PI;
    let (mut lo, mut hi) = (guess - 0.5, guess + 0.5);
    let lo_negative = residual(equation, lo).0 < 0.0;
    let mut b = guess;
    for _ in 0..200 {
        let (f, df) = residual(equation, b);
        if f == 0.0 {
            return b;
        }
        if (f < 0.0) == lo_negative {
            lo = b;
        } else {
            hi = b;
        }
        let newton = b - f / df;
        // Quadratic convergence: a step this small leaves an error far below one ulp.
        if (newton - b).abs() <= 4.0 * f64::EPSILON * b {
            return newton;
        }
        b = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    b
}

/// `sin(k pi xi)`.
fn simply_supported(k: usize) -> BeamFunction {
    BeamFunction {
        rate: k as f64 * std::f64::consts::PI,
        sine: 1.0,
        ..BeamFunction::rigid(0.0, 0.0)
    }
}

/// `A cosh + B sinh + C cos + D sin` (argument `b xi`) in the bounded form, given
/// `(A + B) e^b / 2` (the coefficient of `e^{-b (1 - xi)}`, which the caller computes without
/// cancellation) and `A - B`.
fn hyperbolic(b: f64, right: f64, a_minus_b: f64, cosine: f64, sine: f64) -> BeamFunction {
    BeamFunction {
        rate: b,
        decay_left: 0.5 * a_minus_b,
        decay_right: right,
        cosine,
        sine,
        ..BeamFunction::rigid(0.0, 0.0)
    }
}

/// The `s` of C-C and F-F, `(cosh b - cos b) / (sinh b - sin b)`, and `(1 - s) e^b / 2 =
/// (cos b - sin b - e^{-b}) / (1 - e^{-2b} - 2 e^{-b} sin b)` (numerator and denominator of
/// both multiplied by `2 e^{-b}`).
fn s_cos_cosh_one(b: f64) -> (f64, f64) {
    let q = (-b).exp();
    let (sin, cos) = b.sin_cos();
    let den = 1.0 - q * q - 2.0 * q * sin;
    ((1.0 + q * q - 2.0 * q * cos) / den, (cos - sin - q) / den)
}

/// C-C: `cosh - cos - s (sinh - sin)`.
fn clamped_clamped(b: f64) -> BeamFunction {
    let (s, right) = s_cos_cosh_one(b);
    hyperbolic(b, right, 1.0 + s, -1.0, s)
}

/// F-F (elastic): `cosh + cos - s (sinh + sin)`.
fn free_free(b: f64) -> BeamFunction {
    let (s, right) = s_cos_cosh_one(b);
    hyperbolic(b, right, 1.0 + s, 1.0, -s)
}

/// C-F: `cosh - cos - s (sinh - sin)` with `s = (cosh b + cos b) / (sinh b + sin b)`;
/// `(1 - s) e^b / 2 = (sin b - cos b - e^{-b}) / (1 - e^{-2b} + 2 e^{-b} sin b)`.
fn clamped_free(b: f64) -> BeamFunction {
    let q = (-b).exp();
    let (sin, cos) = b.sin_cos();
    let den = 1.0 - q * q + 2.0 * q * sin;
    let s = (1.0 + q * q + 2.0 * q * cos) / den;
    hyperbolic(b, (sin - cos - q) / den, 1.0 + s, -1.0, s)
}

/// C-S: `cosh - cos - s (sinh - sin)` with `s = coth b` (equal to `(cosh b - cos b) / (sinh b -
/// sin b)` where `tan b = tanh b`); `(1 - s) e^b / 2 = -e^{-b} / (1 - e^{-2b})`.
fn clamped_supported(b: f64) -> BeamFunction {
    let q = (-b).exp();
    let den = 1.0 - q * q;
    let s = (1.0 + q * q) / den;
    hyperbolic(b, -q / den, 1.0 + s, -1.0, s)
}

/// S-F (elastic): `sin + r sinh` with `r = sin b / sinh b`, so `r e^b / 2 = sin b / (1 -
/// e^{-2b})`.
fn supported_free(b: f64) -> BeamFunction {
    let q = (-b).exp();
    let right = b.sin() / (1.0 - q * q);
    // r sinh(b xi) = (r e^b / 2) e^{-b (1 - xi)} - (r / 2) e^{-b xi}
    hyperbolic(b, right, -2.0 * right * q, 0.0, 1.0)
}

/// The one-dimensional integrals of a family over `[0, 1]` that the plate needs (derivatives in
/// `xi`); the square tables are row-major, entry `(i, j)` at `i * count + j`.
#[derive(Clone, Debug, PartialEq)]
pub struct Tables {
    /// The number of functions `M`.
    pub count: usize,
    /// `∫ X_i`.
    pub integral: Vec<f64>,
    /// `∫ xi X_i`.
    pub moment: Vec<f64>,
    /// `∫ X_i X_j`.
    pub mass: Vec<f64>,
    /// `∫ X_i' X_j'`.
    pub slope: Vec<f64>,
    /// `∫ X_i'' X_j` (not symmetric when an end is free).
    pub curvature_value: Vec<f64>,
    /// `∫ X_i'' X_j''`.
    pub curvature: Vec<f64>,
}

impl Family {
    /// The closed-form integrals of [`Tables`].
    pub fn tables(&self) -> Tables {
        let m = self.functions.len();
        let terms = |order: usize| -> Vec<Terms> {
            let f = self.functions.iter();
            f.map(|f| Terms::of(&f.derivative_of_order(order)))
                .collect()
        };
        let (t0, t1, t2) = (terms(0), terms(1), terms(2));
        // Symmetric tables are computed once per pair so that they are exactly symmetric.
        let symmetric = |t: &[Terms]| {
            let mut out = vec![0.0; m * m];
            for i in 0..m {
                for j in i..m {
                    let v = t[i].product(&t[j]);
                    out[i * m + j] = v;
                    out[j * m + i] = v;
                }
            }
            out
        };
        let mut curvature_value = vec![0.0; m * m];
        for i in 0..m {
            for j in 0..m {
                curvature_value[i * m + j] = t2[i].product(&t0[j]);
            }
        }
        Tables {
            count: m,
            integral: t0.iter().map(|t| t.integral(0)).collect(),
            moment: t0.iter().map(|t| t.integral(1)).collect(),
            mass: symmetric(&t0),
            slope: symmetric(&t1),
            curvature_value,
            curvature: symmetric(&t2),
        }
    }
}

/// `∫_0^1 f`.
pub fn integral(f: &BeamFunction) -> f64 {
    Terms::of(f).integral(0)
}

/// `∫_0^1 xi f`.
pub fn moment(f: &BeamFunction) -> f64 {
    Terms::of(f).integral(1)
}

/// `∫_0^1 f g`.
pub fn product_integral(f: &BeamFunction, g: &BeamFunction) -> f64 {
    Terms::of(f).product(&Terms::of(g))
}

/// A complex number, only for the exponential sums below.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Complex {
    re: f64,
    im: f64,
}

impl Complex {
    const ZERO: Self = Self::new(0.0, 0.0);

    const fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }

    fn exp(self) -> Self {
        let m = self.re.exp();
        let (sin, cos) = self.im.sin_cos();
        Self::new(m * cos, m * sin)
    }

    fn norm(self) -> f64 {
        self.re.hypot(self.im)
    }

    fn scale(self, k: f64) -> Self {
        Self::new(k * self.re, k * self.im)
    }
}

impl std::ops::Add for Complex {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }
}

impl std::ops::Sub for Complex {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.im - o.im)
    }
}

impl std::ops::Neg for Complex {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.re, -self.im)
    }
}

impl std::ops::Mul for Complex {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}

impl std::ops::Div for Complex {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        // Smith's scaling keeps the quotient free of overflow and needless rounding.
        if o.re.abs() >= o.im.abs() {
            let r = o.im / o.re;
            let d = o.re + o.im * r;
            Self::new((self.re + self.im * r) / d, (self.im - self.re * r) / d)
        } else {
            let r = o.re / o.im;
            let d = o.re * r + o.im;
            Self::new((self.re * r + self.im) / d, (self.im * r - self.re) / d)
        }
    }
}

/// `coefficient x^power e^{rate (x - anchor)}` with `anchor` the end (0 or 1) where
/// `|e^{rate (x - anchor)}|` is largest, so that it is at most 1 on `[0, 1]`
/// (`re(rate) <= 0` at the left anchor, `>= 0` at the right one).
#[derive(Clone, Copy, Debug)]
struct Term {
    coefficient: Complex,
    power: u32,
    rate: Complex,
    right: bool,
}

impl Term {
    /// The product, re-anchored so that its exponential stays bounded by one.
    fn times(&self, o: &Term) -> Term {
        let rate = self.rate + o.rate;
        let power = self.power + o.power;
        let coefficient = self.coefficient * o.coefficient;
        let (coefficient, right) = match (self.right, o.right) {
            (false, false) => (coefficient, false),
            (true, true) => (coefficient, true),
            (l_right, _) => {
                // e^{zl x} e^{zr (x - 1)} = e^{(zl + zr) x} e^{-zr}
                //                         = e^{(zl + zr) (x - 1)} e^{zl}
                let (zl, zr) = if l_right {
                    (o.rate, self.rate)
                } else {
                    (self.rate, o.rate)
                };
                if rate.re <= 0.0 {
                    (coefficient * (-zr).exp(), false)
                } else {
                    (coefficient * zl.exp(), true)
                }
            }
        };
        Term {
            coefficient,
            power,
            rate,
            right,
        }
    }

    /// `∫_0^1` of the term.
    fn integral(&self) -> Complex {
        let value = if self.right {
            // x = 1 - y: ∫ (1 - y)^n e^{-z y} dy, expanded binomially
            let binomial: &[f64] = match self.power {
                0 => &[1.0],
                1 => &[1.0, -1.0],
                2 => &[1.0, -2.0, 1.0],
                3 => &[1.0, -3.0, 3.0, -1.0],
                _ => unreachable!("products of beam functions have degree at most 2"),
            };
            let phi = exponential_moments(-self.rate);
            binomial
                .iter()
                .zip(phi)
                .fold(Complex::ZERO, |acc, (c, p)| acc + p.scale(*c))
        } else {
            exponential_moments(self.rate)[self.power as usize]
        };
        self.coefficient * value
    }
}

/// `[∫_0^1 x^n e^{z x} dx for n in 0..4]`, for `re(z) <= 0`.
fn exponential_moments(z: Complex) -> [Complex; 4] {
    let mut out = [Complex::ZERO; 4];
    if z.norm() <= 2.0 {
        // sum_m z^m / (m! (m + n + 1)); 40 terms leave less than 2^40 / 40! ~ 1e-36.
        let mut term = Complex::new(1.0, 0.0);
        for m in 0..40 {
            for (n, o) in out.iter_mut().enumerate() {
                *o = *o + term.scale(1.0 / (m + n + 1) as f64);
            }
            term = term * z.scale(1.0 / (m + 1) as f64);
        }
    } else {
        // Integration by parts: phi_n = (e^z - n phi_{n-1}) / z; each step multiplies the
        // rounding error by n / |z| < 2.
        let ez = z.exp();
        // phi_{-1} stands for the 1 of phi_0 = (e^z - 1) / z.
        let mut previous = Complex::new(1.0, 0.0);
        for (n, o) in out.iter_mut().enumerate() {
            *o = (ez - previous.scale(n.max(1) as f64)) / z;
            previous = *o;
        }
    }
    out
}

/// A beam function as its terms (those with nonzero coefficients).
#[derive(Clone, Debug)]
struct Terms(Vec<Term>);

impl Terms {
    fn of(f: &BeamFunction) -> Self {
        let b = f.rate;
        let term = |re: f64, im: f64, power: u32, rate: Complex, right: bool| Term {
            coefficient: Complex::new(re, im),
            power,
            rate,
            right,
        };
        let zero = Complex::ZERO;
        let candidates = [
            term(f.constant, 0.0, 0, zero, false),
            term(f.linear, 0.0, 1, zero, false),
            term(f.decay_left, 0.0, 0, Complex::new(-b, 0.0), false),
            term(f.decay_right, 0.0, 0, Complex::new(b, 0.0), true),
            // c cos + s sin = ((c - i s) / 2) e^{i b x} + ((c + i s) / 2) e^{-i b x}
            term(
                0.5 * f.cosine,
                -0.5 * f.sine,
                0,
                Complex::new(0.0, b),
                false,
            ),
            term(
                0.5 * f.cosine,
                0.5 * f.sine,
                0,
                Complex::new(0.0, -b),
                false,
            ),
        ];
        Self(
            candidates
                .into_iter()
                .filter(|t| t.coefficient != Complex::ZERO)
                .collect(),
        )
    }

    /// `∫_0^1 x^power f` (power 0 or 1); the imaginary parts cancel in exact arithmetic.
    fn integral(&self, power: u32) -> f64 {
        let x = Term {
            coefficient: Complex::new(1.0, 0.0),
            power,
            rate: Complex::ZERO,
            right: false,
        };
        self.0
            .iter()
            .fold(Complex::ZERO, |acc, t| acc + t.times(&x).integral())
            .re
    }

    /// `∫_0^1 f g`.
    fn product(&self, o: &Terms) -> f64 {
        let mut acc = Complex::ZERO;
        for t in &self.0 {
            for u in &o.0 {
                acc = acc + t.times(u).integral();
            }
        }
        acc.re
    }
}

/// Composite Gauss-Legendre nodes and weights on `[0, 1]` (`panels` panels of `points` points),
/// for the tests of this module and of the plate.
#[cfg(test)]
pub(super) fn gauss_legendre(panels: usize, points: usize) -> Vec<(f64, f64)> {
    // Nodes on [-1, 1] by Newton on P_n from the Chebyshev-like guesses.
    let n = points;
    let mut rule = Vec::new();
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        rule.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    let h = 1.0 / panels as f64;
    let mut out = Vec::with_capacity(panels * points);
    for p in 0..panels {
        let a = p as f64 * h;
        for &(x, w) in &rule {
            out.push((a + 0.5 * h * (x + 1.0), 0.5 * h * w));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use Edge::{Clamped as C, Free as F, SimplySupported as S};

    const ALL: [(Edge, Edge); 9] = [
        (S, S),
        (C, C),
        (F, F),
        (C, F),
        (F, C),
        (C, S),
        (S, C),
        (S, F),
        (F, S),
    ];

    fn max_abs(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    #[test]
    fn closed_form_integrals_match_quadrature() {
        let rule = gauss_legendre(200, 10);
        for (left, right) in ALL {
            let fam = family(left, right, 10);
            let t = fam.tables();
            let m = fam.functions.len();
            assert_eq!(m, 10);
            let quad = |f: &dyn Fn(f64) -> f64| rule.iter().map(|&(x, w)| w * f(x)).sum::<f64>();
            let d = |k: usize, o: usize| fam.functions[k].derivative_of_order(o);
            let check = |name: &str, closed: &[f64], numeric: &[f64]| {
                let scale = max_abs(closed);
                let mut worst = 0.0f64;
                for (c, q) in closed.iter().zip(numeric) {
                    assert!(
                        (c - q).abs() <= 1e-12 * scale,
                        "{left:?}-{right:?} {name}: closed {c:e}, quadrature {q:e}"
                    );
                    worst = worst.max((c - q).abs() / scale);
                }
                eprintln!(
                    "{left:?}-{right:?} {name}: largest difference {worst:.1e} of max |entry|"
                );
            };
            let single = |xi_power: i32| -> Vec<f64> {
                (0..m)
                    .map(|k| quad(&|x| x.powi(xi_power) * d(k, 0).value(x)))
                    .collect()
            };
            let pairs = |oi: usize, oj: usize| -> Vec<f64> {
                let mut out = Vec::new();
                for i in 0..m {
                    for j in 0..m {
                        let (fi, fj) = (d(i, oi), d(j, oj));
                        out.push(quad(&|x| fi.value(x) * fj.value(x)));
                    }
                }
                out
            };
            check("integral", &t.integral, &single(0));
            check("moment", &t.moment, &single(1));
            check("mass", &t.mass, &pairs(0, 0));
            check("slope", &t.slope, &pairs(1, 1));
            check("curvature_value", &t.curvature_value, &pairs(2, 0));
            check("curvature", &t.curvature, &pairs(2, 2));
        }
    }

    /// The conditions of an end: the derivative orders that vanish there.
    fn vanishing(edge: Edge) -> [usize; 2] {
        match edge {
            Edge::Clamped => [0, 1],
            Edge::SimplySupported => [0, 2],
            Edge::Free => [2, 3],
        }
    }

    #[test]
    fn boundary_conditions_and_orthogonality() {
        for (left, right) in ALL {
            // 40 functions reach b ~ 130, where the textbook form has lost every digit.
            let fam = family(left, right, 40);
            assert_eq!(fam.functions.len(), 40);
            for (k, f) in fam.functions.iter().enumerate() {
                // X^(n) is of order b^n (and 1 for the rigid functions).
                let size = f.rate.max(1.0);
                let peak = (0..=100).fold(0.0f64, |m, i| m.max(f.value(i as f64 / 100.0).abs()));
                assert!(
                    peak > 0.5 && peak < 3.0,
                    "{left:?}-{right:?} {k}: peak {peak}"
                );
                for (edge, xi) in [(left, 0.0), (right, 1.0)] {
                    for order in vanishing(edge) {
                        let v = f.derivative_value(order, xi);
                        assert!(
                            v.abs() <= 1e-12 * size.powi(order as i32),
                            "{left:?}-{right:?} function {k}: X^({order})({xi}) = {v:e}"
                        );
                    }
                }
                // The beam equation holds by construction except for the rigid functions,
                // whose fourth derivative is zero.
                let x4 = f.derivative_value(4, 0.3);
                let bx = f.rate.powi(4) * f.value(0.3);
                assert!((x4 - bx).abs() <= 1e-12 * size.powi(4));
            }
            let t = fam.tables();
            let m = t.count;
            for i in 0..m {
                for j in 0..m {
                    if i != j {
                        let scale = (t.mass[i * m + i] * t.mass[j * m + j]).sqrt();
                        assert!(
                            t.mass[i * m + j].abs() <= 1e-12 * scale,
                            "{left:?}-{right:?}: ∫X_{i} X_{j} = {:e}",
                            t.mass[i * m + j]
                        );
                    }
                }
            }
            // Ascending, rigid first, distinct.
            for w in fam.functions.windows(2) {
                assert!(w[0].rate < w[1].rate || (w[0].rate == 0.0 && w[1].rate == 0.0));
            }
        }
    }

    #[test]
    fn first_roots_and_rigid_functions() {
        let rates =
            |l, r| -> Vec<f64> { family(l, r, 4).functions.iter().map(|f| f.rate).collect() };
        let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * b;
        let cc = rates(C, C);
        assert!(close(cc[0], 4.730_040_744_862_704), "{}", cc[0]);
        assert!(close(cc[1], 7.853_204_624_095_838), "{}", cc[1]);
        let cf = rates(C, F);
        assert!(close(cf[0], 1.875_104_068_711_961_1), "{}", cf[0]);
        assert!(close(cf[1], 4.694_091_132_974_175), "{}", cf[1]);
        let cs = rates(C, S);
        assert!(close(cs[0], 3.926_602_312_047_919), "{}", cs[0]);
        let ff = rates(F, F);
        assert_eq!(&ff[..2], &[0.0, 0.0]);
        assert_eq!(&ff[2..], &cc[..2]);
        let sf = rates(S, F);
        assert_eq!(sf[0], 0.0);
        assert_eq!(&sf[1..], &cs[..3]);
        // The frequency equations in their textbook form, where they are still usable.
        for &b in &cc {
            assert!((b.cos() * b.cosh() - 1.0).abs() < 1e-12 * b.cosh());
        }
        for &b in &cf {
            assert!((b.cos() * b.cosh() + 1.0).abs() < 1e-12 * b.cosh());
        }
        for &b in &cs {
            assert!((b.tan() - b.tanh()).abs() < 1e-13);
        }
        let fam = family(F, F, 2);
        assert_eq!(fam.functions[0].value(0.3), 1.0);
        assert!((fam.functions[1].value(0.3) - (2.0 * 0.3 - 1.0)).abs() < 1e-16);
        assert_eq!(family(S, F, 1).functions[0].value(0.3), 0.3);
        assert!((family(F, S, 1).functions[0].value(0.3) - 0.7).abs() < 1e-16);
        assert!(family(C, C, 0).functions.is_empty());
        assert_eq!(family(F, F, 1).functions.len(), 1);
    }

    #[test]
    fn bounded_form_equals_textbook_form() {
        // For small b the textbook forms are accurate; the bounded ones must agree with them.
        let textbook = |l: Edge, r: Edge, b: f64, x: f64| -> f64 {
            let (ch, sh, c, s) = ((b * x).cosh(), (b * x).sinh(), (b * x).cos(), (b * x).sin());
            let (chb, shb, cb, sb) = (b.cosh(), b.sinh(), b.cos(), b.sin());
            match (l, r) {
                (C, C) => ch - c - (chb - cb) / (shb - sb) * (sh - s),
                (F, F) => ch + c - (chb - cb) / (shb - sb) * (sh + s),
                (C, F) => ch - c - (chb + cb) / (shb + sb) * (sh - s),
                (C, S) => ch - c - (chb - cb) / (shb - sb) * (sh - s),
                (S, F) => s + sb / shb * sh,
                _ => unreachable!(),
            }
        };
        for (l, r) in [(C, C), (F, F), (C, F), (C, S), (S, F)] {
            for f in family(l, r, 5)
                .functions
                .iter()
                .filter(|f| f.rate > 0.0)
                .take(3)
            {
                for i in 0..=10 {
                    let x = i as f64 / 10.0;
                    let (a, b) = (f.value(x), textbook(l, r, f.rate, x));
                    // The textbook form's own rounding grows like eps cosh b.
                    assert!(
                        (a - b).abs() < 64.0 * f64::EPSILON * f.rate.cosh(),
                        "{l:?}-{r:?} b = {}: {a} vs {b}",
                        f.rate
                    );
                }
            }
        }
    }

    #[test]
    fn mirrors_are_reflections() {
        for (l, r) in [(C, F), (C, S), (S, F)] {
            let (a, b) = (family(l, r, 8), family(r, l, 8));
            for (f, g) in a.functions.iter().zip(&b.functions) {
                for i in 0..=10 {
                    let x = i as f64 / 10.0;
                    assert!((f.value(x) - g.value(1.0 - x)).abs() < 1e-13);
                    assert!(
                        (f.derivative_value(1, x) + g.derivative_value(1, 1.0 - x)).abs()
                            < 1e-13 * f.rate.max(1.0)
                    );
                }
            }
        }
    }

    #[test]
    fn elementary_integrals() {
        // Nearly equal rates: ∫ e^{-a x} e^{-b (1 - x)} = (e^{-a} - e^{-b}) / (b - a) -> e^{-a}.
        let e = |left: f64, right: f64, rate: f64| BeamFunction {
            rate,
            decay_left: left,
            decay_right: right,
            ..BeamFunction::rigid(0.0, 0.0)
        };
        for (a, b) in [(30.0, 30.0 + 1e-9), (30.0, 30.0), (5.0, 7.0)] {
            let v = product_integral(&e(1.0, 0.0, a), &e(0.0, 1.0, b));
            let exact: f64 = if a == b {
                (-a).exp()
            } else {
                // e^{-a} (1 - e^{-(b - a)}) / (b - a)
                (-a).exp() * -(-(b - a)).exp_m1() / (b - a)
            };
            assert!(
                (v - exact).abs() <= 1e-14 * exact,
                "{a} {b}: {v} vs {exact}"
            );
        }
        // Equal frequencies: ∫ sin^2(b x) = 1/2 - sin(2b) / (4b).
        let sine = |b: f64| BeamFunction {
            rate: b,
            sine: 1.0,
            ..BeamFunction::rigid(0.0, 0.0)
        };
        for b in [0.1, 1.0, 3.3, 77.0] {
            let v = product_integral(&sine(b), &sine(b));
            let exact = 0.5 - (2.0 * b).sin() / (4.0 * b);
            assert!((v - exact).abs() < 1e-15, "{b}: {v} vs {exact}");
            // ∫ x sin(b x) = (sin b - b cos b) / b^2
            let exact = (b.sin() - b * b.cos()) / (b * b);
            assert!((moment(&sine(b)) - exact).abs() < 1e-15);
        }
        assert!((integral(&BeamFunction::rigid(0.0, 1.0)) - 0.5).abs() < 1e-16);
    }
}
