//! The condensed closed loop on a small model written out by hand: a body with three stiff and
//! three slow modes under the paper's feedback, whose closed loop is `L X` plus the Poisson
//! equations, as the emitted models' are.

use super::*;
use crate::integrate::{Method, Options};
use crate::trajectory::{Trajectory, simulate};

/// `A w' = tau(g~) - k w + sum_j b_j (omega_j^2 q_j + delta_j qdot_j)`,
/// `q_j'' = -omega_j^2 q_j - delta_j qdot_j - b_j . w' / mu_j`, `d/dt g~_i = -w x (g~_i + e_i)`.
struct Toy {
    mass: [[f64; 3]; 3],
    gain: f64,
    alpha: [f64; 3],
    /// `(omega^2, delta, mu, b)`.
    modes: Vec<(f64, f64, f64, [f64; 3])>,
    /// A term `eps w1^2` in `w1'` that the method must refuse.
    extra: f64,
}

impl Toy {
    fn new(stiffness: f64, damping: f64) -> Toy {
        let mut modes = Vec::new();
        for (j, omega) in [3.0, 7.0, 12.0, 400.0, 900.0, 1500.0]
            .into_iter()
            .enumerate()
        {
            let omega: f64 = if omega > 100.0 {
                omega * stiffness.sqrt()
            } else {
                omega
            };
            let t = j as f64;
            let b = [0.05 * (1.0 + t).cos(), 0.04 * (2.0 + t).sin(), 0.03];
            modes.push((omega * omega, damping * omega, 0.2 + 0.05 * t, b));
        }
        Toy {
            mass: [[2.0, 0.1, 0.0], [0.1, 1.5, 0.05], [0.0, 0.05, 1.0]],
            gain: 3.0,
            alpha: [1.0, 2.0, 1.5],
            modes,
            extra: 0.0,
        }
    }

    fn dim(&self) -> usize {
        12 + 2 * self.modes.len()
    }
}

impl Engine for Toy {
    fn dim(&self) -> usize {
        Toy::dim(self)
    }

    fn rhs(&self, x: &[f64], f: &[f64; 3], out: &mut [f64]) {
        let n = self.modes.len();
        let w = [x[9], x[10], x[11]];
        poisson(&x[..9], &w, &mut out[..9]);
        let mut load = *f;
        for (j, &(w2, delta, _, b)) in self.modes.iter().enumerate() {
            for r in 0..3 {
                load[r] += b[r] * (w2 * x[12 + j] + delta * x[12 + n + j]);
            }
        }
        let inverse = inverse3(&self.mass).unwrap();
        let mut a = apply3(&inverse, &load);
        a[0] += self.extra * w[0] * w[0];
        out[9..12].copy_from_slice(&a);
        for (j, &(w2, delta, mu, b)) in self.modes.iter().enumerate() {
            out[12 + j] = x[12 + n + j];
            out[12 + n + j] = -w2 * x[12 + j] - delta * x[12 + n + j] - dot3(&b, &a) / mu;
        }
    }

    fn control(&self, x: &[f64]) -> [f64; 3] {
        let (g, al) = (x, self.alpha);
        let tau = [
            al[1] * g[5] - al[2] * g[7],
            al[2] * g[6] - al[0] * g[2],
            al[0] * g[1] - al[1] * g[3],
        ];
        std::array::from_fn(|i| tau[i] - self.gain * x[9 + i])
    }

    fn closed_loop(&self, x: &[f64], out: &mut [f64]) {
        self.rhs(x, &self.control(x), out)
    }

    fn lyapunov(&self, x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }
}

/// The paper's `X(0)` (a quarter turn about `e1`) with the body spinning.
fn start(dim: usize) -> Vec<f64> {
    let mut x = vec![0.0; dim];
    for (i, v) in [
        (4, -1.0),
        (5, 1.0),
        (7, -1.0),
        (8, -1.0),
        (9, 0.3),
        (11, -0.2),
    ] {
        x[i] = v;
    }
    x
}

fn run(engine: &Toy, method: Method, rtol: f64, split: Option<f64>) -> Trajectory {
    let options = Options {
        method,
        rtol,
        atol: rtol * 1e-3,
        split_frequency: split,
        ..Options::default()
    };
    simulate(
        engine,
        &start(engine.dim()),
        10.0,
        0.1,
        &options,
        &mut |_| {},
    )
    .unwrap()
}

/// Nothing split off: the integration in eigen-coordinates is the model's own trajectory.
#[test]
fn unsplit_eigen_coordinates_follow_the_model() {
    let toy = Toy::new(1.0, 0.0);
    let reference = run(&toy, Method::Dop853, 1e-12, None);
    let whole = run(&toy, Method::Condensed, 1e-10, Some(1e9));
    let stats = whole.stats.condensed.unwrap();
    assert_eq!(stats.closed_form, 0);
    assert_eq!(stats.integrated, 3 + 6);
    let deviation = whole.deviation_from(&reference).unwrap();
    assert!(deviation.worst() < 1e-8, "{deviation:?}");
    // The first sample is X(0).
    let first = &whole.samples[0].x;
    for (a, b) in first.iter().zip(start(toy.dim())) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
}

/// The stiff modes split off: close to the model's trajectory at a fraction of DOP853's steps,
/// and the step count does not follow the stiff modes' frequency.
#[test]
fn split_steps_are_paced_by_the_slow_modes() {
    let mut steps = Vec::new();
    for stiffness in [1.0, 4.0] {
        for damping in [0.0, 1e-3] {
            let toy = Toy::new(stiffness, damping);
            let reference = run(&toy, Method::Dop853, 1e-12, None);
            let explicit = run(&toy, Method::Dop853, 1e-9, None);
            let split = run(&toy, Method::Condensed, 1e-9, Some(100.0));
            let stats = split.stats.condensed.unwrap();
            assert_eq!((stats.integrated, stats.closed_form), (3 + 3, 3));
            let deviation = split.deviation_from(&reference).unwrap();
            assert!(deviation.worst() < 1e-6, "{deviation:?}");
            assert!(
                split.stats.steps * 10 < explicit.stats.steps,
                "{} vs {}",
                split.stats.steps,
                explicit.stats.steps
            );
            // The first sample is X(0) also with the split.
            for (a, b) in split.samples[0].x.iter().zip(start(toy.dim())) {
                assert!((a - b).abs() < 1e-9, "{a} vs {b}");
            }
            steps.push((split.stats.steps, explicit.stats.steps));
        }
    }
    // Stiffer stiff modes (omega doubled): the split's steps stay, DOP853's grow.
    for i in 0..2 {
        let (soft, stiff) = (steps[i], steps[i + 2]);
        assert!(stiff.0 as f64 <= 1.2 * soft.0 as f64, "{soft:?} {stiff:?}");
        assert!(stiff.1 > soft.1, "{soft:?} {stiff:?}");
    }
}

/// The split frequency chosen from the tolerance is lower for a looser tolerance.
#[test]
fn split_frequency_follows_the_tolerance() {
    let toy = Toy::new(1.0, 0.0);
    let tight = run(&toy, Method::Condensed, 1e-12, None);
    let loose = run(&toy, Method::Condensed, 1e-6, None);
    let (t, l) = (
        tight.stats.condensed.unwrap(),
        loose.stats.condensed.unwrap(),
    );
    assert!(l.split_frequency < t.split_frequency, "{l:?} {t:?}");
    assert!(l.closed_form > t.closed_form, "{l:?} {t:?}");
    // However loose: the body and the slow modes (3 to 12 rad/s) stay integrated, at least
    // BODY_MARGIN times the body's frequency.
    let loosest = run(&toy, Method::Condensed, 1e-2, None)
        .stats
        .condensed
        .unwrap();
    assert_eq!(loosest.integrated, 3 + 3, "{loosest:?}");
    assert!(
        loosest.split_frequency >= 12.0 && loosest.split_frequency < 400.0,
        "{loosest:?}"
    );
}

/// A model whose closed loop has another nonlinear term, or no damping gain, is refused.
#[test]
fn models_outside_the_structure_are_refused() {
    let mut toy = Toy::new(1.0, 0.0);
    toy.extra = 0.5;
    let options = Options {
        method: Method::Condensed,
        ..Options::default()
    };
    let x0 = start(toy.dim());
    let err = simulate(&toy, &x0, 1.0, 0.1, &options, &mut |_| {}).unwrap_err();
    assert!(err.to_string().contains("only nonlinear terms"), "{err}");
    let mut toy = Toy::new(1.0, 0.0);
    toy.gain = 0.0;
    let err = simulate(&toy, &x0, 1.0, 0.1, &options, &mut |_| {}).unwrap_err();
    assert!(err.to_string().contains("k > 0"), "{err}");
}

/// A stiff mode set ringing: carried in closed form, it keeps its amplitude and phase over
/// 2400 periods (its displacement and velocity against DOP853 at 1e-12: 2.7e-6 of its
/// amplitude, 3.2e-5 without the attitude stiffness's shift of its frequency), where the
/// implicit method's step damps it.
#[test]
fn fast_modes_keep_amplitude_and_phase() {
    let toy = Toy::new(1.0, 0.0);
    let mut x0 = start(toy.dim());
    let ringing = 12 + 5;
    x0[ringing] = 1e-4;
    let options = |method, rtol: f64, split| Options {
        method,
        rtol,
        atol: rtol * 1e-3,
        split_frequency: split,
        ..Options::default()
    };
    let go = |o: Options| simulate(&toy, &x0, 10.0, 0.1, &o, &mut |_| {}).unwrap();
    let reference = go(options(Method::Dop853, 1e-12, None));
    let split = go(options(Method::Condensed, 1e-10, Some(100.0)));
    let implicit = go(options(Method::Imex, 1e-6, None));
    let error = |t: &Trajectory, i: usize| {
        let worst = t
            .samples
            .iter()
            .zip(&reference.samples)
            .map(|(a, b)| (a.x[i] - b.x[i]).abs())
            .fold(0.0, f64::max);
        let size = reference
            .samples
            .iter()
            .map(|b| b.x[i].abs())
            .fold(0.0, f64::max);
        worst / size
    };
    let n = toy.modes.len();
    for i in [ringing, ringing + n] {
        let (kept, damped) = (error(&split, i), error(&implicit, i));
        eprintln!("state entry {i}: condensed {kept:.2e}, imex {damped:.2e}");
        assert!(kept < 1e-5, "{kept}");
        assert!(damped > 1e-2, "{damped}");
    }
}
