//! `cargo xtask eval` through its library functions (`xtask::eval::evaluate`, the code the CLI
//! runs): the interpreting and the generated engine give the same numbers on the paper's spec,
//! and every kind of bad input is refused with exit status 2 and a message that says what
//! is wrong, never a panic.
//!
//! The generated engine builds a scratch runner on first use (tens of seconds once; cargo
//! caches it afterwards); only the paper spec is built here.

use model_spec::Formulation;
use std::path::PathBuf;
use xtask::Failure;
use xtask::engine::EngineKind;
use xtask::eval::{Args, evaluate};
use xtask::options::ModelOptions;

fn paper_spec() -> PathBuf {
    plate_tests::specs::path("paper.toml")
}

fn args(engine: EngineKind) -> Args {
    Args {
        model: ModelOptions {
            spec: Some(paper_spec()),
            ..ModelOptions::default()
        },
        engine,
        state: "-".to_string(),
        ..Args::default()
    }
}

/// The paper's X(0), and one with every coordinate non-zero so that no term of the
/// right-hand side hides behind a zero factor.
const PAPER_X0: &str = r#"{"x": [0,0,0, 0,-1,1, 0,-1,-1, 0,0,0, 0,0, 0,0]}"#;
const GENERIC: &str = r#"{"x": [0.01,-0.02,0.03, 0.015,-1.0,0.98, -0.012,-0.99,-1.01,
    0.3,-0.2,0.1, 0.05,-0.04, 0.2,0.1], "f": [0.5,-0.25,0.125]}"#;

/// `|a - b| <= tol * max(|a|_inf, |b|_inf)`, component-wise over the vector.
fn assert_close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    let scale = a
        .iter()
        .chain(b)
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            approx::abs_diff_eq!(*x, *y, epsilon = tol * scale),
            "{what}[{i}]: {x} vs {y} (scale {scale})"
        );
    }
}

#[test]
fn interp_and_generated_agree_on_the_paper_spec() {
    for formulation in Formulation::ALL {
        for state in [PAPER_X0, GENERIC] {
            let run = |engine| {
                let a = Args {
                    formulation: Some(formulation),
                    ..args(engine)
                };
                evaluate(&a, state).unwrap_or_else(|f| panic!("{engine:?}: {f}"))
            };
            let interp = run(EngineKind::Interp);
            let generated = run(EngineKind::Generated);
            assert_eq!(interp.dim, 16);
            assert_eq!(generated.dim, 16);
            let what = |part: &str| format!("{formulation} {part}");
            assert_close(&what("rhs"), &interp.rhs, &generated.rhs, 1e-12);
            assert_close(&what("control"), &interp.control, &generated.control, 1e-12);
            assert_close(
                &what("closed_loop"),
                &interp.closed_loop,
                &generated.closed_loop,
                1e-12,
            );
            assert_close(
                &what("lyapunov"),
                &[interp.lyapunov],
                &[generated.lyapunov],
                1e-12,
            );
        }
    }
}

#[test]
fn paper_x0_values() {
    // At X(0) the body is at rest: f = tau = (alpha2 g~23 - alpha3 g~32, ..) = (2, 0, 0),
    // V = 1/2 sum alpha_i |g~_i|^2 = 2, and the open-loop rhs with f = 0 vanishes.
    let e = evaluate(&args(EngineKind::Interp), PAPER_X0).unwrap();
    assert_eq!(e.control, [2.0, 0.0, 0.0]);
    assert_eq!(e.lyapunov, 2.0);
    assert!(e.rhs.iter().all(|v| *v == 0.0), "{:?}", e.rhs);
    // Output is the JSON object the CLI prints, keys in the documented order.
    let json = serde_json::to_string(&e).unwrap();
    let order = [
        "\"dim\"",
        "\"rhs\"",
        "\"control\"",
        "\"closed_loop\"",
        "\"lyapunov\"",
    ];
    let positions: Vec<usize> = order.iter().map(|k| json.find(k).unwrap()).collect();
    assert!(positions.windows(2).all(|w| w[0] < w[1]), "{json}");
}

fn refused(args: &Args, state: &str) -> Failure {
    match evaluate(args, state) {
        Ok(e) => panic!("accepted: {e:?}"),
        Err(f) => {
            assert_eq!(f.status, 2, "exit status for: {}", f.message);
            f
        }
    }
}

#[test]
fn bad_states_exit_2_with_messages() {
    let a = args(EngineKind::Interp);
    let cases: &[(&str, &[&str])] = &[
        (
            r#"{"x": [0, 0, 0]}"#,
            &["x has length 3", "expected dim X = 16"],
        ),
        (
            r#"{"x": [0,0,0, 0,-1,1, 0,-1,-1, 0,0,0, 0,0, 0,0], "f": [1, 2]}"#,
            &["f has length 2, expected 3"],
        ),
        (
            r#"{"x": [0,0,0, 0,-1,1, 0,-1,-1, 0,0,0, 0,0, 0,1e999]}"#,
            &["malformed JSON", "line 1 column"],
        ),
        (
            "{\"x\": [0,0,0,\n 0,-1,1, 0,-1,-1, 0,0,0, 0,0, 0,0",
            &["malformed JSON", "line 2 column"],
        ),
        (r#"{"x": [0, NaN]}"#, &["malformed JSON", "line 1 column"]),
        (r#"{"y": []}"#, &["malformed JSON", "unknown field `y`"]),
        (r#"[1, 2]"#, &["x has length 2", "expected dim X = 16"]),
        (r#"[1, "a"]"#, &["malformed JSON", "bare array"]),
        (r#"{"x": "a"}"#, &["malformed JSON", "or a bare array"]),
    ];
    for (state, needles) in cases {
        let f = refused(&a, state);
        for needle in *needles {
            assert!(
                f.message.contains(needle),
                "message for {state:?} lacks {needle:?}: {}",
                f.message
            );
        }
    }
}

#[test]
fn bad_options_exit_2_with_messages() {
    let base = args(EngineKind::Interp);
    let cases = [
        (
            Args {
                k: Some(-1.0),
                ..base.clone()
            },
            "gain k must be finite and >= 0",
        ),
        (
            Args {
                k: Some(f64::NAN),
                ..base.clone()
            },
            "gain k must be finite",
        ),
        (
            Args {
                alpha: Some("1,1".into()),
                ..base.clone()
            },
            "expected 3 comma-separated weights",
        ),
        (
            Args {
                alpha: Some("1,x,1".into()),
                ..base.clone()
            },
            "`x` is not a number",
        ),
        (
            Args {
                alpha: Some("1,-1,1".into()),
                ..base.clone()
            },
            "alpha2 must be finite and >= 0",
        ),
        (
            Args {
                model: ModelOptions {
                    spec: Some(PathBuf::from("/nonexistent/spec.toml")),
                    ..base.model.clone()
                },
                ..base.clone()
            },
            "/nonexistent/spec.toml",
        ),
    ];
    for (a, needle) in cases {
        let f = refused(&a, PAPER_X0);
        assert!(
            f.message.contains(needle),
            "{needle:?} not in: {}",
            f.message
        );
    }
}

#[test]
fn modes_change_the_dimension() {
    // 3x3 modes on both plates: dim X = 12 + 2 * 18 = 48, so the 16-state is refused.
    let base = args(EngineKind::Interp);
    let a = Args {
        model: ModelOptions {
            modes: Some([3, 3]),
            ..base.model.clone()
        },
        ..base
    };
    let f = refused(&a, PAPER_X0);
    assert!(f.message.contains("expected dim X = 48"), "{}", f.message);
    let x = format!(r#"{{"x": [0,0,0, 0,-1,1, 0,-1,-1{}]}}"#, ",0".repeat(39));
    assert_eq!(evaluate(&a, &x).unwrap().dim, 48);
}

#[test]
fn non_positive_definite_a_exits_2_with_the_engines_message() {
    // No valid spec file has an indefinite A (J - C is positive semi-definite and the parser
    // wants I > 0), so the spec is built in code, as the engine layer sees it.
    let path = paper_spec();
    let mut spec = xtask::spec::load_spec(&path).unwrap();
    spec.body.inertia = [1.0, 1.0, -30.0];
    let request = dynamics::runner::EvalRequest {
        formulation: Formulation::Paper,
        k: 5.0,
        alpha: [1.0; 3],
        x: vec![0.0; 16],
        f: [0.0; 3],
    };
    let f = xtask::engine::evaluate(&spec, EngineKind::Interp, &request).unwrap_err();
    assert_eq!(f.status, 2);
    assert!(
        f.message
            .starts_with("A = I + J - C (formulation \"paper\") is not positive definite"),
        "{}",
        f.message
    );
}
