//! Adaptive Runge–Kutta integration of y' = f(t, y) with error control and dense output:
//! Dormand–Prince 5(4) ([`Method::Dopri5`]) and DOP853 ([`Method::Dop853`]), following
//! Hairer's `dopri5.f` / `dop853.f` (Hairer–Nørsett–Wanner, *Solving Ordinary Differential
//! Equations I*), and, for a model whose stiff linear part `L` is known
//! ([`crate::linear_part::LinearPart`]), the implicit–explicit pair ARK5(4)8L[2]SAb of
//! Kennedy & Carpenter ([`Method::Imex`], [`integrate_split`]): `L` implicit with `O(N)` solves,
//! the rest explicit, so that the step follows the accuracy the solution needs instead of the
//! explicit methods' stability limit `h omega_max <= ~6`.
//!
//! The caller gets the solution on a regular output grid, interpolated with
//! the methods' continuous extensions, so the output spacing is independent of
//! the step sizes the error control picks.
//!
//! ```
//! use dynamics::integrate::{integrate, Options};
//! // Harmonic oscillator x'' = -x, sampled every 0.5 up to t = 10.
//! let mut samples = Vec::new();
//! let stats = integrate(
//!     |_t, y, dy| { dy[0] = y[1]; dy[1] = -y[0]; },
//!     0.0, &[1.0, 0.0], 10.0, 0.5, &Options::default(),
//!     |t, y| samples.push((t, y[0])),
//! ).unwrap();
//! assert_eq!(samples.len(), 21);
//! assert!((samples[20].1 - 10f64.cos()).abs() < 1e-7);
//! assert!(stats.steps > 0);
//! ```

mod ark;
mod dop853;
mod dopri5;
#[cfg(test)]
mod tests;

use crate::linear_part::LinearPart;
use std::fmt;

/// Which embedded Runge–Kutta pair to use (spelled in lower case in requests and on the
/// command line).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// For a closed-loop simulation ([`crate::trajectory::simulate`]): [`Method::Condensed`]
    /// where the fastest mode would pace an explicit method
    /// (`omega_max * (t_end - t0) > `[`AUTO_CONDENSED_ABOVE`]) and the model has its structure,
    /// otherwise [`Method::Dop853`]; in [`integrate`] and [`integrate_split`] always DOP853.
    Auto,
    /// ARK5(4)8L[2]SAb, implicit in the model's stiff linear part and explicit in the rest:
    /// 8 evaluations and 7 `O(N)` solves per step; needs [`integrate_split`].
    Imex,
    /// ARK4(3)6L[2]SA, the 4th-order pair of the same family (6 evaluations per step), kept for
    /// comparison.
    Imex4,
    /// For a closed-loop simulation ([`crate::trajectory::simulate`]): DOP853 on the
    /// eigen-coordinates of the linear part up to a split frequency, the faster ones in closed
    /// form ([`crate::condensed`]); in [`integrate`] and [`integrate_split`], which have no
    /// engine to split, DOP853.
    Condensed,
    /// Dormand–Prince 5(4), 6 evaluations per step; good for loose tolerances.
    Dopri5,
    /// Dormand–Prince 8(5,3), 12 evaluations per step (+3 on steps that need
    /// dense output); the better choice for tolerances below ~1e-7.
    #[default]
    Dop853,
}

/// Above this `omega_max * (t_end - t0)` (the number of radians the fastest mode turns through,
/// which sets DOP853's step count) [`Method::Auto`] chooses [`Method::Condensed`]. Measured on the
/// paper's spec (consistent, `k = 5`, `t_end = 40`, README "Simulation paced by the body"):
/// condensed took 1.5 times DOP853's wall time at 3 x 3 modes (`omega_max t_end` about 2e3),
/// 0.8 times at 6 x 6 (about 9e3) and 0.44 times at 10 x 10 (about 2.5e4).
pub const AUTO_CONDENSED_ABOVE: f64 = 1.0e4;

impl Method {
    /// The method [`Method::Auto`] stands for, given the fastest frequency of the linear part
    /// (`None`: not known) and the time span; any other method is itself.
    pub fn resolve(self, omega_max: Option<f64>, span: f64) -> Method {
        match (self, omega_max) {
            (Method::Auto, Some(w)) if w * span > AUTO_CONDENSED_ABOVE => Method::Condensed,
            (Method::Auto, _) => Method::Dop853,
            (m, _) => m,
        }
    }

    /// The name on the command line and in summaries.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Imex => "imex",
            Method::Imex4 => "imex4",
            Method::Condensed => "condensed",
            Method::Dopri5 => "dopri5",
            Method::Dop853 => "dop853",
        }
    }
}

/// Integration settings. `Options::default()` is DOP853 with rtol = 1e-8,
/// atol = 1e-10.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    pub method: Method,
    /// Relative tolerance (per component, scaled by max(|y_old|, |y_new|)).
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// First trial step; `None` selects it with Hairer's heuristic.
    pub h_init: Option<f64>,
    /// Smallest step size before giving up with [`Error::StepSizeCollapsed`].
    /// A rounding floor of 1e-14·|t| always applies on top of it (below it
    /// t + h is barely distinguishable from t), so 0.0 means "floor only".
    pub h_min: f64,
    /// Largest step size (the step is also never longer than t_end − t0).
    pub h_max: f64,
    /// Maximum number of attempted (accepted + rejected) steps.
    pub max_steps: usize,
    /// [`Method::Condensed`]: the split frequency `omega_c` (rad/s); `None` chooses it from
    /// `rtol` ([`crate::condensed::SPLIT_ROTATION`]).
    pub split_frequency: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            method: Method::Dop853,
            rtol: 1e-8,
            atol: 1e-10,
            h_init: None,
            h_min: 0.0,
            h_max: f64::INFINITY,
            max_steps: 1_000_000,
            split_frequency: None,
        }
    }
}

/// Work counters of one integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (error too large, or a non-finite trial).
    pub rejected: usize,
    /// Evaluations of f.
    pub rhs_calls: usize,
}

/// Why an integration stopped early. Every variant carries the time reached.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// The state or its derivative became NaN or infinite at time `t` and
    /// shrinking the step did not avoid it.
    NonFinite { t: f64 },
    /// The step size fell below the minimum at time `t` (typically a
    /// singularity / blow-up of the solution, or a very stiff problem).
    StepSizeCollapsed { t: f64, h: f64 },
    /// `steps` attempted steps (the `max_steps` limit) only reached time `t`.
    TooManySteps { t: f64, steps: usize },
    /// The arguments or options make no sense (message says which).
    InvalidInput { reason: String },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NonFinite { t } => write!(
                f,
                "integration failed at t = {t}: the state or its derivative is not finite (NaN or infinity)"
            ),
            Error::StepSizeCollapsed { t, h } => write!(
                f,
                "integration failed at t = {t}: step size collapsed to h = {h:e} \
                 (the solution may blow up there, or the problem is too stiff for an explicit method)"
            ),
            Error::TooManySteps { t, steps } => write!(
                f,
                "integration stopped at t = {t} after {steps} steps (max_steps); \
                 raise max_steps or loosen the tolerances"
            ),
            Error::InvalidInput { reason } => write!(f, "invalid integration input: {reason}"),
        }
    }
}

impl std::error::Error for Error {}

/// Integrates y' = f(t, y) from `t0` to `t_end` and calls `output(t, &y)` at
/// every point of the regular grid t0, t0 + dt, t0 + 2·dt, …, t_end (the last
/// point is always exactly `t_end`, even if `t_end − t0` is not a multiple of
/// `dt_output`; a grid point closer than 1e-9·dt to `t_end` is merged into it).
/// Values between step ends come from the dense output of the method.
///
/// `f(t, y, dy)` must write y'(t) into `dy`. Requires `t_end >= t0`.
pub fn integrate<F, O>(
    f: F,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    dt_output: f64,
    options: &Options,
    output: O,
) -> Result<Stats, Error>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    O: FnMut(f64, &[f64]),
{
    integrate_with_progress(f, t0, y0, t_end, dt_output, options, output, |_| {})
}

/// [`integrate`] with a `progress(t)` callback after every accepted step
/// (t increases to `t_end`), e.g. to drive a progress bar.
#[allow(clippy::too_many_arguments)]
pub fn integrate_with_progress<F, O, P>(
    f: F,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    dt_output: f64,
    options: &Options,
    output: O,
    progress: P,
) -> Result<Stats, Error>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    O: FnMut(f64, &[f64]),
    P: FnMut(f64),
{
    dispatch(f, None, t0, y0, t_end, dt_output, options, output, progress)
}

/// [`integrate_with_progress`] for `y' = f(y)` whose stiff linear part is `part`
/// (`f - part` must be non-stiff): [`Method::Imex`] and [`Method::Imex4`] treat `part`
/// implicitly, [`Method::Auto`] chooses by `omega_max * (t_end - t0)`, and the explicit methods
/// ignore `part`.
#[allow(clippy::too_many_arguments)]
pub fn integrate_split<F, O, P>(
    f: F,
    part: &LinearPart,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    dt_output: f64,
    options: &Options,
    output: O,
    progress: P,
) -> Result<Stats, Error>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    O: FnMut(f64, &[f64]),
    P: FnMut(f64),
{
    dispatch(
        f,
        Some(part),
        t0,
        y0,
        t_end,
        dt_output,
        options,
        output,
        progress,
    )
}

/// The one dispatch of both entry points: the method `options` asks for (resolved with the
/// linear part's `omega_max` where there is one), the implicit-explicit ones only with a
/// linear part.
#[allow(clippy::too_many_arguments)]
fn dispatch<F, O, P>(
    f: F,
    part: Option<&LinearPart>,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    dt_output: f64,
    options: &Options,
    output: O,
    progress: P,
) -> Result<Stats, Error>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    O: FnMut(f64, &[f64]),
    P: FnMut(f64),
{
    validate(t0, y0, t_end, dt_output, options)?;
    if let Some(part) = part.filter(|p| p.dim() != y0.len()) {
        return Err(Error::InvalidInput {
            reason: format!(
                "the linear part has dimension {}, the state {}",
                part.dim(),
                y0.len()
            ),
        });
    }
    let problem = Problem {
        t0,
        y0,
        t_end,
        dt_output,
        options,
    };
    let n = y0.len();
    let implicit = |tableau| match part {
        Some(part) => Ok(ark::Ark::new(tableau, part)),
        None => Err(Error::InvalidInput {
            reason: "the implicit-explicit method needs the linear part (integrate_split)"
                .to_string(),
        }),
    };
    match options
        .method
        .resolve(part.map(LinearPart::omega_max), t_end - t0)
    {
        Method::Dopri5 => run(problem, dopri5::Dopri5::new(n), f, output, progress),
        // Without an engine there is nothing to condense (Method::Condensed).
        Method::Dop853 | Method::Auto | Method::Condensed => {
            run(problem, dop853::Dop853::new(n), f, output, progress)
        }
        Method::Imex => run(problem, implicit(&ark::ARK548)?, f, output, progress),
        Method::Imex4 => run(problem, implicit(&ark::ARK436)?, f, output, progress),
    }
}

fn validate(t0: f64, y0: &[f64], t_end: f64, dt: f64, o: &Options) -> Result<(), Error> {
    let bad = |reason: String| Err(Error::InvalidInput { reason });
    if !(t0.is_finite() && t_end.is_finite()) {
        return bad(format!("t0 = {t0} and t_end = {t_end} must be finite"));
    }
    if t_end < t0 {
        return bad(format!("t_end = {t_end} is before t0 = {t0}"));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return bad(format!("dt_output = {dt} must be positive"));
    }
    if !(o.rtol >= 0.0 && o.atol >= 0.0 && o.rtol.is_finite() && o.atol.is_finite())
        || o.rtol + o.atol == 0.0
    {
        return bad(format!(
            "tolerances rtol = {}, atol = {} must be >= 0 and not both zero",
            o.rtol, o.atol
        ));
    }
    if let Some(h) = o.h_init
        && !(h.is_finite() && h > 0.0)
    {
        return bad(format!("h_init = {h} must be positive"));
    }
    if !(o.h_min >= 0.0 && o.h_max > 0.0) {
        return bad(format!(
            "h_min = {} must be >= 0 and h_max = {} positive",
            o.h_min, o.h_max
        ));
    }
    if y0.is_empty() {
        return bad("the initial state y0 is empty".to_string());
    }
    if y0.iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFinite { t: t0 });
    }
    Ok(())
}

struct Problem<'a> {
    t0: f64,
    y0: &'a [f64],
    t_end: f64,
    dt_output: f64,
    options: &'a Options,
}

/// Step-size controller constants (Hairer's `safe`, `fac1`, `fac2`, `beta`).
#[derive(Clone, Copy)]
pub(crate) struct Control {
    pub safe: f64,
    /// Smallest allowed ratio h_new / h.
    pub fac_min: f64,
    /// Largest allowed ratio h_new / h.
    pub fac_max: f64,
    /// Lund (PI) stabilisation exponent.
    pub beta: f64,
    /// Exponent of the error in the step-size formula.
    pub expo: f64,
}

#[derive(Clone, Copy)]
pub(crate) struct Tolerance {
    pub rtol: f64,
    pub atol: f64,
}

/// The user's f plus an evaluation counter.
pub(crate) struct Rhs<F> {
    f: F,
    calls: usize,
}

impl<F: FnMut(f64, &[f64], &mut [f64])> Rhs<F> {
    fn eval(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.calls += 1;
        (self.f)(t, y, dy);
    }
}

/// One embedded pair with its dense output. All work vectors live in the
/// implementing struct, created once per integration.
pub(crate) trait Scheme {
    /// Order of the propagated solution (for the initial step heuristic).
    const ORDER: i32;
    const CONTROL: Control;
    /// The controller of this instance (the type's, unless its tableau is chosen at run time).
    fn control(&self) -> Control {
        Self::CONTROL
    }
    /// The order of this instance (the type's, unless its tableau is chosen at run time).
    fn order(&self) -> i32 {
        Self::ORDER
    }
    /// f(t, y) at the start of the step (FSAL: set by `advance`).
    fn k1_mut(&mut self) -> &mut [f64];
    /// Computes y_new for the step t → t + h and returns the scaled error norm
    /// (<= 1: acceptable); NaN if anything non-finite turned up.
    fn attempt<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        rhs: &mut Rhs<F>,
        t: f64,
        h: f64,
        y: &[f64],
        tol: Tolerance,
    ) -> f64;
    /// Completes an acceptable step (f at the new point, if `attempt` did not
    /// need it); false if that derivative is non-finite.
    fn finish<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        rhs: &mut Rhs<F>,
        t: f64,
        h: f64,
    ) -> bool;
    /// Builds the interpolant of the finished step (before `advance`).
    fn prepare_dense<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        rhs: &mut Rhs<F>,
        t: f64,
        h: f64,
        y: &[f64],
    );
    /// Interpolated state at t + theta·h, 0 <= theta <= 1.
    fn dense(&self, theta: f64, out: &mut [f64]);
    fn y_new(&self) -> &[f64];
    /// y ← y_new and k1 ← f(t + h, y_new).
    fn advance(&mut self, y: &mut [f64]);
}

/// Entries of a state handled together by the stage combinations: the block of the result
/// stays in the L1 cache while every stage's block is added to it, so each stage derivative
/// is read once per step instead of the result being read and written once per stage (at
/// `N = 4096` the sixteen stages of DOP853 are 1 MB, more than the L2 cache). Within a block
/// the stages are added four per pass (`add_stages`).
pub(crate) const BLOCK: usize = 256;

/// ys = y + h Σ a_j k_j over the sparse row (j, a_j); k holds the stages
/// contiguously, stage j at k[j·n..(j+1)·n].
pub(crate) fn stage_input(
    ys: &mut [f64],
    y: &[f64],
    h: f64,
    row: &[(usize, f64)],
    k: &[f64],
    n: usize,
) {
    let mut start = 0;
    for (out, y) in ys.chunks_mut(BLOCK).zip(y.chunks(BLOCK)) {
        add_stages(out, Some(y), row, h, k, n, start);
        start += out.len();
    }
}

/// out = Σ w_j k_j over the sparse weights.
pub(crate) fn combine(out: &mut [f64], w: &[(usize, f64)], k: &[f64], n: usize) {
    let mut start = 0;
    for out in out.chunks_mut(BLOCK) {
        let end = start + out.len();
        combine_block(out, w, k, n, start);
        start = end;
    }
}

/// One block of [`combine`]: `out = Σ w_j k_j[start..start + out.len()]`.
pub(crate) fn combine_block(
    out: &mut [f64],
    w: &[(usize, f64)],
    k: &[f64],
    n: usize,
    start: usize,
) {
    add_stages(out, None, w, 1.0, k, n, start);
}

/// `out = base + Σ (scale a_j) k_j[start..start + out.len()]` over `row` (`base` absent: `0.0`), the terms
/// added one after the other to each entry, in the order of `row`. Up to four terms are added
/// per pass over `out`, so that its entries are loaded and stored once per four stages, not
/// once per stage; the first pass reads `base` instead of `out`. Each entry is the same
/// sequence of roundings as one pass per term.
#[inline(always)]
fn add_stages(
    out: &mut [f64],
    base: Option<&[f64]>,
    row: &[(usize, f64)],
    scale: f64,
    k: &[f64],
    n: usize,
    start: usize,
) {
    let end = start + out.len();
    let stage = |j: usize| &k[j * n + start..j * n + end];
    let mut first = true;
    for group in row.chunks(4) {
        // One pass adds the group to `out`; the first adds it to `base` (or zero) instead.
        macro_rules! pass {
            ($($w:ident $s:ident),+) => {{
                let len = out.len();
                $( let $s = &$s[..len]; )+
                if !first {
                    for i in 0..len {
                        let mut v = out[i];
                        $( v += $w * $s[i]; )+
                        out[i] = v;
                    }
                } else if let Some(b) = base {
                    let b = &b[..len];
                    for i in 0..len {
                        let mut v = b[i];
                        $( v += $w * $s[i]; )+
                        out[i] = v;
                    }
                } else {
                    for i in 0..len {
                        let mut v = 0.0;
                        $( v += $w * $s[i]; )+
                        out[i] = v;
                    }
                }
            }};
        }
        match *group {
            [(j0, a0), (j1, a1), (j2, a2), (j3, a3)] => {
                let (w0, w1, w2, w3) = (scale * a0, scale * a1, scale * a2, scale * a3);
                let (s0, s1, s2, s3) = (stage(j0), stage(j1), stage(j2), stage(j3));
                pass!(w0 s0, w1 s1, w2 s2, w3 s3);
            }
            [(j0, a0), (j1, a1), (j2, a2)] => {
                let (w0, w1, w2) = (scale * a0, scale * a1, scale * a2);
                let (s0, s1, s2) = (stage(j0), stage(j1), stage(j2));
                pass!(w0 s0, w1 s1, w2 s2);
            }
            [(j0, a0), (j1, a1)] => {
                let (w0, w1) = (scale * a0, scale * a1);
                let (s0, s1) = (stage(j0), stage(j1));
                pass!(w0 s0, w1 s1);
            }
            [(j0, a0)] => {
                let (w0, s0) = (scale * a0, stage(j0));
                pass!(w0 s0);
            }
            _ => unreachable!("chunks of one to four"),
        }
        first = false;
    }
    if first {
        // No terms: the base alone.
        match base {
            Some(b) => out.copy_from_slice(b),
            None => out.fill(0.0),
        }
    }
}

/// The regular output grid t0 + i·dt, ending exactly at t_end.
struct Grid {
    t0: f64,
    dt: f64,
    t_end: f64,
    next: usize,
    done: bool,
}

impl Grid {
    /// Next output time, if any. Computed as t0 + i·dt (not by repeated
    /// addition) so that rounding does not drift over long runs.
    fn peek(&self) -> Option<f64> {
        if self.done {
            return None;
        }
        if self.next == 0 {
            return Some(self.t0);
        }
        let t = self.t0 + self.next as f64 * self.dt;
        Some(if t < self.t_end - 1e-9 * self.dt {
            t
        } else {
            self.t_end
        })
    }

    fn pop(&mut self) {
        let is_end = self.peek() == Some(self.t_end);
        if is_end && (self.next > 0 || self.t0 == self.t_end) {
            self.done = true;
        }
        self.next += 1;
    }
}

/// The adaptive loop: one attempted step per iteration (error estimate, step-size control,
/// acceptance), then the dense output of the accepted step. Kept in one function because the
/// step-size controller's state (last error, rejection flag) is shared by all of its parts.
fn run<S, F, O, P>(
    p: Problem<'_>,
    mut scheme: S,
    f: F,
    mut output: O,
    mut progress: P,
) -> Result<Stats, Error>
where
    S: Scheme,
    F: FnMut(f64, &[f64], &mut [f64]),
    O: FnMut(f64, &[f64]),
    P: FnMut(f64),
{
    let o = p.options;
    let n = p.y0.len();
    let tol = Tolerance {
        rtol: o.rtol,
        atol: o.atol,
    };
    let ctl = scheme.control();
    let mut rhs = Rhs { f, calls: 0 };
    let mut stats = Stats::default();
    let mut y = p.y0.to_vec();
    let mut out = vec![0.0; n];
    let mut grid = Grid {
        t0: p.t0,
        dt: p.dt_output,
        t_end: p.t_end,
        next: 0,
        done: false,
    };

    let mut t = p.t0;
    output(t, &y);
    grid.pop();
    if p.t_end == p.t0 {
        return Ok(stats);
    }

    rhs.eval(t, &y, scheme.k1_mut());
    if scheme.k1_mut().iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFinite { t });
    }
    let h_max = o.h_max.min(p.t_end - p.t0);
    let mut h = match o.h_init {
        Some(h) => h.min(h_max),
        None => {
            // `out` is free until the first output: use it for hinit's f1.
            let mut y1 = vec![0.0; n];
            let order = scheme.order();
            initial_step(
                &mut rhs,
                t,
                &y,
                &mut scheme,
                order,
                h_max,
                tol,
                &mut y1,
                &mut out,
            )
        }
    };

    let mut fac_old: f64 = 1e-4;
    let mut rejected_last = false;
    let mut nonfinite_last = false;
    let mut attempts = 0usize;
    loop {
        let h_floor = o.h_min.max(1e-14 * t.abs());
        if h < h_floor || h <= 0.0 {
            return Err(if nonfinite_last {
                Error::NonFinite { t }
            } else {
                Error::StepSizeCollapsed { t, h }
            });
        }
        if attempts >= o.max_steps {
            return Err(Error::TooManySteps { t, steps: attempts });
        }
        attempts += 1;

        // Stretch the step to t_end if it would otherwise leave a sliver.
        let last = t + 1.01 * h >= p.t_end;
        if last {
            h = p.t_end - t;
        }

        let err = scheme.attempt(&mut rhs, t, h, &y, tol);
        let acceptable = err <= 1.0;
        let finite = err.is_finite() && (!acceptable || scheme.finish(&mut rhs, t, h));
        if !finite {
            // Overflow or NaN in the trial: retreat hard, the error estimate
            // is meaningless. Persisting down to the step floor is reported
            // as NonFinite.
            stats.rejected += 1;
            nonfinite_last = true;
            rejected_last = true;
            h *= 0.25;
            continue;
        }
        nonfinite_last = false;

        let fac11 = err.powf(ctl.expo);
        if !acceptable {
            stats.rejected += 1;
            rejected_last = true;
            h /= (1.0 / ctl.fac_min).min(fac11 / ctl.safe);
            continue;
        }

        // Accepted step: PI controller (Lund stabilisation via beta).
        let fac =
            (fac11 / fac_old.powf(ctl.beta) / ctl.safe).clamp(1.0 / ctl.fac_max, 1.0 / ctl.fac_min);
        let mut h_new = (h / fac).min(h_max);
        if rejected_last {
            h_new = h_new.min(h);
        }
        fac_old = err.max(1e-4);
        rejected_last = false;
        stats.steps += 1;

        let t_new = if last { p.t_end } else { t + h };
        let mut dense_ready = false;
        while let Some(t_out) = grid.peek() {
            if t_out > t_new {
                break;
            }
            if t_out == t_new {
                output(t_out, scheme.y_new());
            } else {
                if !dense_ready {
                    scheme.prepare_dense(&mut rhs, t, h, &y);
                    dense_ready = true;
                }
                scheme.dense((t_out - t) / h, &mut out);
                if out.iter().any(|v| !v.is_finite()) {
                    return Err(Error::NonFinite { t: t_out });
                }
                output(t_out, &out);
            }
            grid.pop();
        }
        scheme.advance(&mut y);
        t = t_new;
        progress(t);
        if last {
            stats.rhs_calls = rhs.calls;
            return Ok(stats);
        }
        h = h_new;
    }
}

/// Hairer's initial step-size guess (`hinit` in `dopri5.f`/`dop853.f`):
/// an explicit Euler step probes the second derivative, and h is chosen so
/// that h^order · max(|f|, |f'|) ≈ 0.01 in the tolerance-scaled norm.
#[allow(clippy::too_many_arguments)]
fn initial_step<S: Scheme, F: FnMut(f64, &[f64], &mut [f64])>(
    rhs: &mut Rhs<F>,
    t: f64,
    y: &[f64],
    scheme: &mut S,
    order: i32,
    h_max: f64,
    tol: Tolerance,
    y1: &mut [f64],
    f1: &mut [f64],
) -> f64 {
    let f0 = scheme.k1_mut();
    let sk = |yi: f64| tol.atol + tol.rtol * yi.abs();
    let (mut dnf, mut dny) = (0.0, 0.0);
    for (&yi, &fi) in y.iter().zip(f0.iter()) {
        dnf += (fi / sk(yi)).powi(2);
        dny += (yi / sk(yi)).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(h_max);
    for ((v, &yi), &fi) in y1.iter_mut().zip(y).zip(f0.iter()) {
        *v = yi + h * fi;
    }
    rhs.eval(t + h, y1, f1);
    let f0 = scheme.k1_mut();
    let mut der2 = 0.0;
    for ((&yi, &a), &b) in y.iter().zip(f0.iter()).zip(f1.iter()) {
        der2 += ((b - a) / sk(yi)).powi(2);
    }
    let der2 = der2.sqrt() / h;
    // f64::max ignores a NaN der2 (f non-finite at the probe): the main loop
    // will then meet the problem itself and report it.
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / f64::from(order))
    };
    (100.0 * h).min(h1).min(h_max)
}
