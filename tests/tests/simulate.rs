//! `cargo xtask simulate` through its library functions: on the paper's spec from the paper's
//! X(0), the closed loop decays, faster for k = 5; the consistent formulation is dissipative on
//! the output grid up to the integration tolerance; the attitude stays on SO(3); the generated
//! and the interpreting engine give the same trajectory; the files have the documented names
//! and header; bad options exit 2.

use dynamics::integrate::Method;
use model_spec::Formulation;
use std::path::PathBuf;
use xtask::engine::EngineKind;
use xtask::options::ModelOptions;
use xtask::simulate::{Args, Run, plan, simulate_plan, write_outputs};

fn paper_args() -> Args {
    Args {
        model: ModelOptions {
            spec: Some(plate_tests::specs::path("paper.toml")),
            ..ModelOptions::default()
        },
        ..Args::default()
    }
}

fn find<'a>(runs: &'a [Run], formulation: &str, k: &str) -> &'a Run {
    runs.iter()
        .find(|r| r.formulation.as_str() == formulation && r.gain.label == k)
        .unwrap_or_else(|| panic!("no run {formulation}, k = {k}"))
}

/// A fresh directory under the system temp dir (removed at the end of the test).
fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("plate-tests-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The README's run (both formulations, k = 1 and 5, t_end = 40, rtol = 1e-9, generated
/// engine), checked against the physics.
#[test]
fn default_run_decays_and_consistent_is_dissipative() {
    let args = Args {
        formulation: Formulation::ALL.to_vec(),
        k: Some("1,5".into()),
        ..paper_args()
    };
    let plan = plan(&args).unwrap();
    assert_eq!(
        plan.x0[..9],
        [0.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, -1.0, -1.0]
    );
    let runs = simulate_plan(&plan, false).unwrap();
    assert_eq!(runs.len(), 4);
    // Without --formulation only the spec's formulation runs, and without --k the spec's k.
    let defaults = xtask::simulate::plan(&paper_args()).unwrap();
    assert_eq!(defaults.formulations, vec![model_spec::Formulation::Paper]);
    assert_eq!(
        defaults.gains.iter().map(|g| g.value).collect::<Vec<_>>(),
        [5.0]
    );
    print!("{}", xtask::simulate::summary(&plan, &runs));

    for run in &runs {
        let s = &run.trajectory.samples;
        assert_eq!(s.len(), 801, "{}", run.label());
        assert!(
            s.last().unwrap().norm < s[0].norm,
            "{}: ||X|| did not decay",
            run.label()
        );
        // DOP853 at rtol = 1e-9 over 40 s: the Poisson equations keep G G^T = Id to roughly
        // the accumulated local error, far below 1e-7.
        let orth = run.trajectory.max_orthogonality();
        assert!(
            approx::abs_diff_eq!(orth, 0.0, epsilon = 1e-7),
            "{}: max |G G^T - Id| = {orth:e}",
            run.label()
        );
    }
    for formulation in ["paper", "consistent"] {
        let slow = find(&runs, formulation, "1")
            .trajectory
            .norm_at(20.0)
            .unwrap();
        let fast = find(&runs, formulation, "5")
            .trajectory
            .norm_at(20.0)
            .unwrap();
        println!("{formulation}: ||X(20)|| = {slow:e} (k = 1), {fast:e} (k = 5)");
        if formulation == "consistent" {
            assert!(fast < slow, "k = 5 is not faster: {fast} vs {slow}");
        }
    }

    // Consistent formulation: dV/dt = -k |w|^2 <= 0 exactly, so any rise of V between grid
    // points is integration (and dense-output) error. Each step's error is held below
    // rtol |X| + atol per component and V is a quadratic form in X, so a rise is of order
    // rtol * V. Allow 10 rtol V(0) = 2e-8 (observed: 0).
    for k in ["1", "5"] {
        let tr = &find(&runs, "consistent", k).trajectory;
        let tolerance = 10.0 * plan.rtol * tr.samples[0].lyapunov;
        let rise = tr.max_lyapunov_increase();
        println!("consistent, k = {k}: max V rise {rise:e} (tolerance {tolerance:e})");
        assert!(rise <= tolerance, "V rose by {rise:e} > {tolerance:e}");
    }
    // Paper formulation: the truncated equations are not dissipative; report only.
    for k in ["1", "5"] {
        let tr = &find(&runs, "paper", k).trajectory;
        let rise = tr.max_lyapunov_increase();
        let v: Vec<f64> = tr.samples.iter().map(|s| s.lyapunov).collect();
        let peak = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        println!(
            "paper, k = {k}: V rises: {} (max rise between samples {rise:e}; \
             V(0) = {}, max V = {peak}, V(40) = {:e})",
            rise > 0.0,
            v[0],
            v[v.len() - 1]
        );
    }

    let dir = scratch_dir("default");
    let written = write_outputs(&plan, &runs, &dir).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for name in [
        "paper-k1.csv",
        "paper-k5.csv",
        "consistent-k1.csv",
        "consistent-k5.csv",
        "norm.svg",
        "norm.png",
        "lyapunov.svg",
        "lyapunov.png",
    ] {
        assert!(names.iter().any(|n| n == name), "{name} not in {names:?}");
        assert!(dir.join(name).is_file(), "{name} missing");
    }
    let csv = std::fs::read_to_string(dir.join("consistent-k5.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 16 + 6);
    // The state columns are named as `cargo xtask spec` lists the layout.
    assert_eq!(header[..3], ["t", "g11", "g12"]);
    assert_eq!(header[10..14], ["w1", "w2", "w3", "q_1_1_1"]);
    assert_eq!(
        header[16..],
        [
            "qdot_2_1_1",
            "norm",
            "lyapunov",
            "f1",
            "f2",
            "f3",
            "orthogonality"
        ]
    );
    // The numbers read back exactly.
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let sample = find(&runs, "consistent", "5")
        .trajectory
        .samples
        .last()
        .unwrap();
    assert_eq!(last[0], 40.0);
    assert_eq!(last[1..17], sample.x[..]);
    assert_eq!(last[17], sample.norm);
    assert_eq!(csv.lines().count(), 802);
    // No temporary files left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Same integrator, two right-hand sides that agree to rounding: at rtol = 1e-12 the
/// trajectories agree to 1e-8 relative (sample by sample, max-norm relative to ||X||_inf).
#[test]
fn generated_and_interpreted_trajectories_agree() {
    for formulation in Formulation::ALL {
        let run = |engine| {
            let args = Args {
                formulation: vec![formulation],
                k: Some("5".into()),
                t_end: 5.0,
                rtol: 1e-12,
                engine,
                ..paper_args()
            };
            let plan = plan(&args).unwrap();
            simulate_plan(&plan, false).unwrap().remove(0).trajectory
        };
        let generated = run(EngineKind::Generated);
        let interp = run(EngineKind::Interp);
        assert_eq!(generated.samples.len(), interp.samples.len());
        let mut worst: f64 = 0.0;
        for (g, i) in generated.samples.iter().zip(&interp.samples) {
            assert_eq!(g.t, i.t);
            let scale = i.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let diff =
                g.x.iter()
                    .zip(&i.x)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            worst = worst.max(diff / scale);
            assert!(approx::abs_diff_eq!(
                g.lyapunov,
                i.lyapunov,
                epsilon = 1e-8 * i.lyapunov.abs().max(1e-300)
            ));
        }
        println!(
            "{formulation}: generated vs interp, max relative difference {worst:e}; \
             steps {} vs {}",
            generated.stats.steps, interp.stats.steps
        );
        assert!(
            approx::abs_diff_eq!(worst, 0.0, epsilon = 1e-8),
            "{formulation}: {worst:e}"
        );
    }
}

#[test]
fn gains_keep_their_spelling_in_file_names() {
    let args = Args {
        formulation: vec![Formulation::Paper],
        k: Some("2.5, 0".into()),
        t_end: 0.5,
        engine: EngineKind::Interp,
        ..paper_args()
    };
    let plan = plan(&args).unwrap();
    let runs = simulate_plan(&plan, false).unwrap();
    assert_eq!(runs[0].label(), "paper, k = 2.5");
    let dir = scratch_dir("names");
    write_outputs(&plan, &runs, &dir).unwrap();
    assert!(dir.join("paper-k2.5.csv").is_file());
    assert!(dir.join("paper-k0.csv").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_options_exit_2() {
    let dir = scratch_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let short = dir.join("short.json");
    std::fs::write(&short, "[0, 0, 0]").unwrap();
    let broken = dir.join("broken.json");
    std::fs::write(&broken, "{\"x\": [0,\n 0,").unwrap();
    let cases = [
        (
            Args {
                k: Some("1,-2".into()),
                ..paper_args()
            },
            "gain k must be finite and >= 0",
        ),
        (
            Args {
                k: Some("1,one".into()),
                ..paper_args()
            },
            "`one` is not a number",
        ),
        (
            Args {
                k: Some("5,5".into()),
                ..paper_args()
            },
            "given twice",
        ),
        (
            Args {
                t_end: 0.0,
                ..paper_args()
            },
            "--t-end must be positive",
        ),
        (
            Args {
                rtol: -1.0,
                ..paper_args()
            },
            "--rtol",
        ),
        (
            Args {
                x0: Some(short.clone()),
                ..paper_args()
            },
            "length 3, expected dim X = 16",
        ),
        (
            Args {
                threads: Some(0),
                ..paper_args()
            },
            "--threads must be at least 1",
        ),
        (
            Args {
                x0: Some(broken.clone()),
                ..paper_args()
            },
            "line 2 column",
        ),
        (
            Args {
                condense_above: Some(100.0),
                method: Method::Dop853,
                ..paper_args()
            },
            "--condense-above needs --method condensed",
        ),
        (
            Args {
                condense_above: Some(-1.0),
                method: Method::Condensed,
                ..paper_args()
            },
            "--condense-above must be a frequency",
        ),
    ];
    for (args, needle) in cases {
        let f = plan(&args).unwrap_err();
        assert_eq!(f.status, 2, "{}", f.message);
        assert!(
            f.message.contains(needle),
            "{needle:?} not in: {}",
            f.message
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--method condensed` on the paper's spec at 6 x 6 modes (interpreting engine): both
/// formulations within 1e-6 of DOP853 at 1e-12 over [0, 20] in `w`, `g~` and `||X||`, at fewer
/// steps than DOP853 at the same rtol; `omega_c` and the counts in the summary; V never rises in
/// the consistent formulation.
#[test]
fn condensed_follows_the_reference_at_fewer_steps() {
    let run = |method: Method| {
        let args = Args {
            model: ModelOptions {
                spec: Some(plate_tests::specs::path("paper.toml")),
                modes: Some([6, 6]),
            },
            formulation: Formulation::ALL.to_vec(),
            k: Some("5".into()),
            engine: EngineKind::Interp,
            t_end: 20.0,
            rtol: 1e-9,
            method,
            reference: Some(1e-12),
            threads: Some(1),
            ..Args::default()
        };
        let plan = plan(&args).unwrap();
        let runs = simulate_plan(&plan, false).unwrap();
        let text = xtask::simulate::summary(&plan, &runs);
        (runs, text)
    };
    let (condensed, text) = run(Method::Condensed);
    let (explicit, _) = run(Method::Dop853);
    assert!(
        text.contains("condensed consistent k=5: omega_c = "),
        "{text}"
    );
    for (c, e) in condensed.iter().zip(&explicit) {
        let deviation = c.reference.as_ref().unwrap().deviation;
        assert!(deviation.worst() < 1e-6, "{}: {deviation:?}", c.label());
        let stats = c.trajectory.stats.condensed.unwrap();
        assert!(stats.closed_form > 0 && stats.integrated > 0, "{stats:?}");
        assert!(
            c.trajectory.stats.steps < e.trajectory.stats.steps,
            "{}: {} vs {}",
            c.label(),
            c.trajectory.stats.steps,
            e.trajectory.stats.steps
        );
        if c.formulation == Formulation::Consistent {
            assert!(c.trajectory.max_lyapunov_increase() <= 0.0, "{}", c.label());
        }
    }
}

/// `--threads`: runs integrated at once come back in the plan's order with the same trajectories,
/// bit for bit, and the same references as runs one after another.
#[test]
fn runs_at_once_equal_runs_one_after_another() {
    let simulate = |threads: usize| {
        let args = Args {
            formulation: Formulation::ALL.to_vec(),
            k: Some("1,2.5,5".into()),
            engine: EngineKind::Interp,
            t_end: 3.0,
            reference: Some(1e-11),
            threads: Some(threads),
            ..paper_args()
        };
        simulate_plan(&plan(&args).unwrap(), false).unwrap()
    };
    let (alone, together) = (simulate(1), simulate(4));
    assert_eq!(alone.len(), 6);
    assert_eq!(together.len(), alone.len());
    for (a, b) in alone.iter().zip(&together) {
        assert_eq!(a.label(), b.label());
        assert_eq!(a.trajectory.samples, b.trajectory.samples, "{}", a.label());
        assert_eq!(a.trajectory.stats.steps, b.trajectory.stats.steps);
        let (ra, rb) = (a.reference.as_ref().unwrap(), b.reference.as_ref().unwrap());
        assert_eq!(ra.deviation, rb.deviation, "{}", a.label());
        assert!(ra.deviation.worst() > 0.0, "{}", a.label());
    }
    // The plan's order: formulations outermost, then the gains as typed.
    let labels: Vec<String> = together.iter().map(Run::label).collect();
    assert_eq!(
        labels,
        [
            "paper, k = 1",
            "paper, k = 2.5",
            "paper, k = 5",
            "consistent, k = 1",
            "consistent, k = 2.5",
            "consistent, k = 5"
        ]
    );
}

/// `--reference`: every run is measured against DOP853 at the given tolerance on the same
/// grid; a looser tolerance deviates more, and the summary prints the comparison.
#[test]
fn reference_runs_measure_the_achieved_accuracy() {
    let deviation = |method: &str, rtol: f64| {
        let args = Args {
            formulation: vec![Formulation::Consistent],
            engine: EngineKind::Interp,
            t_end: 8.0,
            rtol,
            method: xtask::options::parse_method(method).unwrap(),
            reference: Some(1e-12),
            ..paper_args()
        };
        let plan = plan(&args).unwrap();
        let runs = simulate_plan(&plan, false).unwrap();
        let text = xtask::simulate::summary(&plan, &runs);
        assert!(
            text.contains("deviation from DOP853 at rtol = 1e-12"),
            "{text}"
        );
        let reference = runs[0].reference.as_ref().unwrap();
        assert_eq!(reference.rtol, 1e-12);
        assert_eq!(reference.stats.method, Method::Dop853);
        assert!(reference.stats.steps > 0);
        reference.deviation
    };
    for method in ["dop853", "imex"] {
        let loose = deviation(method, 1e-5);
        let tight = deviation(method, 1e-9);
        eprintln!("{method}: rtol 1e-5 {loose:?}, rtol 1e-9 {tight:?}");
        assert!(loose.worst() > 0.0 && loose.worst().is_finite());
        assert!(
            tight.worst() < 0.1 * loose.worst(),
            "{loose:?} vs {tight:?}"
        );
    }
    // Without a reference, a run of imex is printed with the note on what it loses.
    let args = Args {
        engine: EngineKind::Interp,
        t_end: 2.0,
        method: xtask::options::parse_method("imex").unwrap(),
        ..paper_args()
    };
    let imex_plan = plan(&args).unwrap();
    let runs = simulate_plan(&imex_plan, false).unwrap();
    let text = xtask::simulate::summary(&imex_plan, &runs);
    assert!(text.contains("note: imex damps the vibrations"), "{text}");
    let bad = Args {
        reference: Some(0.0),
        ..paper_args()
    };
    let err = plan(&bad).unwrap_err();
    assert!(err.message.contains("--reference"), "{}", err.message);
}
