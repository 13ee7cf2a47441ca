//! Black-box tests of `dynamics::integrate`: accuracy of the dense output on
//! the output grid, tolerance proportionality and the order seen through the
//! adaptive controller, the output grid itself, and failure reporting.

use dynamics::integrate::{Error, Method, Options, Stats, integrate, integrate_with_progress};
use std::f64::consts::PI;

const METHODS: [Method; 2] = [Method::Dopri5, Method::Dop853];

fn oscillator(_t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = y[1];
    dy[1] = -y[0];
}

fn opts(method: Method, tol: f64) -> Options {
    Options {
        method,
        rtol: tol,
        atol: tol,
        ..Options::default()
    }
}

/// Largest error against (cos t, −sin t) over the output grid.
fn oscillator_run(method: Method, tol: f64, t_end: f64, dt: f64) -> (f64, usize, Stats) {
    let mut worst: f64 = 0.0;
    let mut outputs = 0;
    let stats = integrate(
        oscillator,
        0.0,
        &[1.0, 0.0],
        t_end,
        dt,
        &opts(method, tol),
        |t, y| {
            outputs += 1;
            worst = worst
                .max((y[0] - t.cos()).abs())
                .max((y[1] + t.sin()).abs());
        },
    )
    .unwrap();
    (worst, outputs, stats)
}

#[test]
fn dense_output_matches_exact_solution_between_steps() {
    for method in METHODS {
        for tol in [1e-6, 1e-9, 1e-12] {
            let (err, outputs, stats) = oscillator_run(method, tol, 2.0 * PI, 0.002);
            // Many grid points per step: almost all outputs are interpolated.
            assert!(
                outputs > 5 * stats.steps,
                "{method:?}: {outputs} outputs, {} steps",
                stats.steps
            );
            assert!(err < 10.0 * tol, "{method:?} tol {tol:e}: error {err:e}");
        }
    }
}

#[test]
fn error_is_proportional_to_tolerance() {
    for method in METHODS {
        let tols = [1e-5, 1e-7, 1e-9, 1e-11];
        let errs: Vec<f64> = tols
            .iter()
            .map(|&tol| oscillator_run(method, tol, 20.0, 0.05).0)
            .collect();
        for (tol, err) in tols.iter().zip(&errs) {
            assert!(
                err / tol > 0.1 && err / tol < 10.0,
                "{method:?}: err {err:e} at tol {tol:e}"
            );
        }
        for w in errs.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                ratio > 30.0 && ratio < 300.0,
                "{method:?}: 100x tighter tol gave {ratio:.1}x smaller error"
            );
        }
    }
}

/// Order seen through the controller: error ∝ steps^(−p), so comparing two
/// tolerances gives p = log(e1/e2) / log(n2/n1).
#[test]
fn tolerance_sweep_shows_nominal_order() {
    for (method, order, tols) in [
        (Method::Dopri5, 5.0, [1e-7, 1e-9, 1e-11]),
        (Method::Dop853, 8.0, [1e-8, 1e-10, 1e-12]),
    ] {
        let runs: Vec<(f64, usize)> = tols
            .iter()
            .map(|&tol| {
                let (err, _, stats) = oscillator_run(method, tol, 100.0, 1.0);
                (err, stats.steps)
            })
            .collect();
        for w in runs.windows(2) {
            let p = (w[0].0 / w[1].0).ln() / (w[1].1 as f64 / w[0].1 as f64).ln();
            eprintln!(
                "{method:?}: steps {} -> {}, observed order {p:.2}",
                w[0].1, w[1].1
            );
            assert!(
                (p - order).abs() < 0.5,
                "{method:?}: observed order {p:.2}, nominal {order}"
            );
        }
    }
}

#[test]
fn output_grid_is_regular_and_ends_at_t_end() {
    for method in METHODS {
        let mut ts = Vec::new();
        integrate(
            oscillator,
            1.0,
            &[1.0, 0.0],
            2.05,
            0.1,
            &opts(method, 1e-8),
            |t, _| ts.push(t),
        )
        .unwrap();
        assert_eq!(ts.len(), 12, "{ts:?}");
        for (i, t) in ts[..11].iter().enumerate() {
            assert_eq!(*t, 1.0 + i as f64 * 0.1);
        }
        assert_eq!(*ts.last().unwrap(), 2.05);

        // A multiple of dt up to rounding gives no extra point next to t_end.
        let mut ts = Vec::new();
        integrate(
            oscillator,
            0.0,
            &[1.0, 0.0],
            0.3,
            0.1,
            &opts(method, 1e-8),
            |t, _| ts.push(t),
        )
        .unwrap();
        assert_eq!(ts, [0.0, 0.1, 0.2, 0.3]);

        // t_end == t0: just the initial state.
        let mut ts = Vec::new();
        let stats = integrate(
            oscillator,
            0.5,
            &[1.0, 0.0],
            0.5,
            0.1,
            &opts(method, 1e-8),
            |t, _| ts.push(t),
        )
        .unwrap();
        assert_eq!((ts, stats), (vec![0.5], Stats::default()));
    }
}

#[test]
fn progress_reports_increasing_times_up_to_t_end() {
    for method in METHODS {
        let mut seen = Vec::new();
        let stats = integrate_with_progress(
            oscillator,
            0.0,
            &[1.0, 0.0],
            10.0,
            1.0,
            &opts(method, 1e-9),
            |_, _| {},
            |t| seen.push(t),
        )
        .unwrap();
        assert_eq!(seen.len(), stats.steps);
        assert!(seen.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(*seen.last().unwrap(), 10.0);
    }
}

#[test]
fn stats_count_rhs_calls() {
    for (method, per_step) in [(Method::Dopri5, 6), (Method::Dop853, 12)] {
        let mut calls = 0;
        let stats = integrate(
            |t, y, dy| {
                calls += 1;
                oscillator(t, y, dy)
            },
            0.0,
            &[1.0, 0.0],
            10.0,
            // Output only at step ends here, so DOP853 needs no dense stages.
            10.0,
            &opts(method, 1e-8),
            |_, _| {},
        )
        .unwrap();
        assert_eq!(stats.rhs_calls, calls);
        // f(t0), the initial-step probe, then `per_step` per attempted step.
        assert_eq!(calls, 2 + per_step * (stats.steps + stats.rejected));
    }
}

#[test]
fn given_initial_step_and_rejections_work() {
    for method in METHODS {
        // A far too large first step must be rejected and recovered from.
        let o = Options {
            h_init: Some(5.0),
            ..opts(method, 1e-10)
        };
        let mut last = (0.0, vec![]);
        let stats = integrate(oscillator, 0.0, &[1.0, 0.0], 5.0, 0.5, &o, |t, y| {
            last = (t, y.to_vec())
        })
        .unwrap();
        assert!(stats.rejected >= 1, "{stats:?}");
        assert_eq!(last.0, 5.0);
        assert!((last.1[0] - 5f64.cos()).abs() < 1e-8);
    }
}

#[test]
fn blow_up_reports_time_near_singularity() {
    for method in METHODS {
        // y' = y², y(0) = 1 has y = 1 / (1 − t): infinite at t = 1.
        let err = integrate(
            |_, y, dy| dy[0] = y[0] * y[0],
            0.0,
            &[1.0],
            2.0,
            0.1,
            &opts(method, 1e-8),
            |_, _| {},
        )
        .unwrap_err();
        let t = match err {
            Error::StepSizeCollapsed { t, .. } | Error::NonFinite { t } => t,
            ref other => panic!("{method:?}: unexpected {other:?}"),
        };
        assert!((t - 1.0).abs() < 1e-3, "{method:?}: stopped at t = {t}");
        let msg = err.to_string();
        assert!(msg.contains(&format!("t = {t}")), "{msg}");
    }
}

#[test]
fn nan_in_rhs_is_reported_as_non_finite() {
    for method in METHODS {
        let rhs =
            |t: f64, y: &[f64], dy: &mut [f64]| dy[0] = if t > 0.3 { f64::NAN } else { -y[0] };
        let err =
            integrate(rhs, 0.0, &[1.0], 1.0, 0.1, &opts(method, 1e-8), |_, _| {}).unwrap_err();
        match err {
            Error::NonFinite { t } => assert!((t - 0.3).abs() < 1e-6, "{method:?}: t = {t}"),
            other => panic!("{method:?}: unexpected {other:?}"),
        }
        assert!(err.to_string().contains("not finite"));

        // NaN from the very first evaluation.
        let err = integrate(
            |_, _, dy| dy[0] = f64::NAN,
            0.0,
            &[1.0],
            1.0,
            0.1,
            &opts(method, 1e-8),
            |_, _| {},
        )
        .unwrap_err();
        assert_eq!(err, Error::NonFinite { t: 0.0 });
        // Non-finite initial state.
        let err = integrate(
            oscillator,
            0.0,
            &[f64::INFINITY, 0.0],
            1.0,
            0.1,
            &opts(method, 1e-8),
            |_, _| {},
        )
        .unwrap_err();
        assert_eq!(err, Error::NonFinite { t: 0.0 });
    }
}

#[test]
fn step_limit_is_reported() {
    let o = Options {
        max_steps: 10,
        ..opts(Method::Dopri5, 1e-10)
    };
    let err = integrate(oscillator, 0.0, &[1.0, 0.0], 100.0, 1.0, &o, |_, _| {}).unwrap_err();
    match err {
        Error::TooManySteps { t, steps } => {
            assert_eq!(steps, 10);
            assert!(t > 0.0 && t < 100.0);
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains("max_steps"));
}

#[test]
fn invalid_input_is_rejected() {
    let o = Options::default();
    let run = |t0, y0: &[f64], t_end, dt, o: &Options| {
        integrate(oscillator, t0, y0, t_end, dt, o, |_, _| {})
    };
    for r in [
        run(1.0, &[1.0, 0.0], 0.0, 0.1, &o),
        run(0.0, &[1.0, 0.0], 1.0, 0.0, &o),
        run(0.0, &[1.0, 0.0], f64::NAN, 0.1, &o),
        run(0.0, &[], 1.0, 0.1, &o),
        run(
            0.0,
            &[1.0, 0.0],
            1.0,
            0.1,
            &Options {
                rtol: 0.0,
                atol: 0.0,
                ..o.clone()
            },
        ),
        run(
            0.0,
            &[1.0, 0.0],
            1.0,
            0.1,
            &Options {
                h_init: Some(-1.0),
                ..o.clone()
            },
        ),
    ] {
        assert!(matches!(r, Err(Error::InvalidInput { .. })), "{r:?}");
    }
}
