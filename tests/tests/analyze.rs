//! `cargo xtask analyze`: the linearisation at the equilibrium and its undamped modes.
//!
//! The closed loop dissipates only through the rate `w` (`dV/dt = -k |w|^2` in the consistent
//! formulation), so a modal motion whose torque on the body cancels is never damped: its
//! eigenvalues stay on the imaginary axis at `±i sqrt(kappa/mu)`. These tests check that the
//! analysis finds exactly those motions, names them, and that the reduced `6 + 2N` chart agrees
//! with the full `12 + 2N` Jacobian.

use model_spec::{Formulation, Spec};
use plate_tests::specs;
use std::f64::consts::PI;
use xtask::analyze::{self, Analysis, Status, linear};

fn run(spec: &Spec, formulation: Formulation) -> Analysis {
    analyze::analyze(spec, formulation, spec.control.k).expect("analysis succeeds")
}

/// `omega = sqrt(kappa/mu) = a beta`, `beta = pi^2 (m^2/l1^2 + n^2/l2^2)`.
fn modal_omega(a: f64, l: [f64; 2], m: f64, n: f64) -> f64 {
    a * PI * PI * (m * m / (l[0] * l[0]) + n * n / (l[1] * l[1]))
}

/// The paper's plates are mirror images (`R_2 = -Id`, same offset), so `b_2 = b_1` and the
/// antisymmetric motion `q_1 - q_2` exerts no net torque: exactly one pair stays at
/// `±i a pi^2 (1 + 1/4)`, in both formulations (the reason is kinematic, not about `A`).
#[test]
fn paper_keeps_one_antisymmetric_pair_undamped() {
    let s = specs::load("paper.toml");
    let omega = modal_omega(0.5, [1.0, 2.0], 1.0, 1.0);
    for formulation in Formulation::ALL {
        let a = run(&s, formulation);
        assert_eq!(a.undamped.len(), 2, "{formulation}: {:#?}", a.undamped);
        assert_eq!(a.undamped_mode_count(), 1);
        let (u, v) = (&a.undamped[0], &a.undamped[1]);
        assert!(
            approx::abs_diff_eq!(u.im, omega, epsilon = 1e-9 * omega),
            "{u:?}"
        );
        assert!(
            approx::abs_diff_eq!(v.im, -omega, epsilon = 1e-9 * omega),
            "{v:?}"
        );
        for u in &a.undamped {
            assert!(approx::abs_diff_eq!(u.re, 0.0, epsilon = a.tolerance));
            assert!(
                u.reason.contains("plate-1 (1,1) minus plate-2 (1,1)"),
                "{}",
                u.reason
            );
            assert_eq!(u.modes, ["plate-1 (1,1)", "plate-2 (1,1)"]);
            assert!(approx::abs_diff_eq!(u.coefficients[0], 1.0, epsilon = 1e-9));
            assert!(approx::abs_diff_eq!(
                u.coefficients[1],
                -1.0,
                epsilon = 1e-9
            ));
        }
        // Everything else decays.
        let damped = a
            .eigenvalues
            .iter()
            .filter(|e| e.status == Status::Damped)
            .count();
        assert_eq!(damped, a.eigenvalues.len() - 2);
        assert_eq!(a.growing_count(), 0);
        assert!(a.slowest_damped().is_some_and(|e| e.re < 0.0));
        // The JSON object carries the same classification.
        let j = analyze::json_report(&a);
        assert_eq!(j["undamped"].as_array().map(Vec::len), Some(2));
        assert_eq!(j["eigenvalues"].as_array().map(Vec::len), Some(10));
        assert!(j["slowest_decay_rate"].as_f64().is_some_and(|r| r > 0.0));
        assert_eq!(j["formulation"], formulation.as_str());
    }
}

/// Making plate 2 shorter (l2 = 1.5) changes its frequency, so no equal-frequency group is
/// left and every coupling is nonzero: the feedback reaches every mode and the whole spectrum
/// lies in the open left half-plane.
#[test]
fn asymmetric_plates_decay_in_every_mode() {
    let mut s = specs::load("paper.toml");
    s.plates[1].size = [1.0, 1.5];
    for formulation in Formulation::ALL {
        let a = run(&s, formulation);
        assert!(a.undamped.is_empty(), "{formulation}: {:#?}", a.undamped);
        assert!(a.unreachable.is_empty());
        for e in &a.eigenvalues {
            assert!(e.re < -a.tolerance, "{formulation}: {e:?}");
        }
        let j = analyze::json_report(&a);
        assert_eq!(j["undamped"].as_array().map(Vec::len), Some(0));
    }
}

/// A denser plate 2 does not help: `kappa/mu = a^2 beta^2` does not depend on the density, and
/// `b_2 = 1.3 b_1` stays parallel, so `q_1 - q_2 / 1.3` still cancels.
#[test]
fn density_alone_does_not_break_the_symmetry() {
    let mut s = specs::load("paper.toml");
    s.plates[1].density = 1.3;
    let a = run(&s, Formulation::Consistent);
    assert_eq!(a.undamped_mode_count(), 1, "{:#?}", a.undamped);
    let u = &a.undamped[0];
    assert!(approx::abs_diff_eq!(u.coefficients[0], 1.0, epsilon = 1e-9));
    assert!(
        approx::abs_diff_eq!(u.coefficients[1], -1.0 / 1.3, epsilon = 1e-9),
        "{u:?}"
    );
}

/// The reduced spectrum of the emitted Jacobian: the generated model's `closed_loop_jacobian`
/// at `X = 0`, reduced to the attitude chart (`dynamics::study::reduce`), has the eigenvalues
/// that `analyze` finds by the structured route from the oracle's constants (to 1e-10
/// relative); the full `12 + 2N` Jacobian has them plus six zeros (the symmetric part of `g~`
/// leaves SO(3), and `d/dt g~` is skew at first order).
macro_rules! emitted_jacobian_check {
    ($module:ident, $spec:expr) => {{
        use generated::$module as m;
        let spec: Spec = $spec;
        for formulation in Formulation::ALL {
            let mut params = m::Params::default();
            params.formulation = match formulation {
                Formulation::Paper => m::Formulation::Paper,
                Formulation::Consistent => m::Formulation::Consistent,
            };
            let model = m::Model::new(&params).expect("model");
            let mut rows = vec![[0.0f64; m::DIM]; m::DIM];
            let jac: &mut [[f64; m::DIM]; m::DIM] = rows.as_mut_slice().try_into().expect("size");
            model.closed_loop_jacobian(&[0.0; m::DIM], jac);
            let flat: Vec<f64> = rows.iter().flatten().copied().collect();
            let reduced = dynamics::study::reduce(&flat, m::DIM);
            let emitted = linear::eigenvalues(&reduced);
            let a = run(&spec, formulation);
            let found = a.values();
            assert_eq!(found.len(), 6 + 2 * spec.modal_count());
            let mismatch = analyze::relative_mismatch(&found, &emitted);
            assert!(
                mismatch <= 1e-10,
                "{} {formulation}: emitted Jacobian vs analyze: {mismatch:e}",
                spec.name
            );
            let full = dynamics::study::DMatrix::from_row_slice(m::DIM, m::DIM, &flat);
            let mut full = linear::eigenvalues(&full);
            full.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
            let radius = full.last().map(|z| z.norm()).unwrap_or(1.0);
            for z in &full[..6] {
                assert!(z.norm() <= 1e-9 * radius, "{}: zero {z}", spec.name);
            }
        }
    }};
}

#[test]
fn reduced_spectrum_of_the_emitted_jacobian() {
    let paper = specs::load("paper.toml");
    emitted_jacobian_check!(paper, paper.clone());
    emitted_jacobian_check!(paper_3x3, paper.with_modes([3, 3]).unwrap());
    emitted_jacobian_check!(three_plates, specs::load("three-plates.toml"));
    emitted_jacobian_check!(paper_10x10, paper.with_modes([10, 10]).unwrap());
}

/// The structured solver against the dense one of the same reduced Jacobian (today's route):
/// the same `6 + 2N` eigenvalues to 1e-10 relative (one-to-one, so none lost or duplicated),
/// and for every simple eigenvalue the same participation shares.
#[test]
fn structured_spectrum_equals_the_dense_one() {
    let paper = specs::load("paper.toml");
    let mut damped = paper.with_modes([3, 3]).unwrap();
    for (p, zeta) in damped.plates.iter_mut().zip([0.01, 0.03]) {
        p.damping = model_spec::Damping::uniform(zeta);
    }
    let cases = [
        paper.with_modes([3, 3]).unwrap(),
        paper.with_modes([10, 10]).unwrap(),
        damped,
        specs::load("cantilever-pair.toml"),
        specs::load("mixed-spacecraft.toml"),
    ];
    let dense = analyze::Options {
        dense: true,
        check: false,
    };
    for spec in &cases {
        for formulation in Formulation::ALL {
            let k = spec.control.k;
            let structured = analyze::analyze(spec, formulation, k).expect("structured");
            assert!(matches!(
                structured.solver,
                analyze::Solver::Structured { .. }
            ));
            let reference = analyze::analyze_with(spec, formulation, k, &dense).expect("dense");
            let (zs, zd) = (structured.values(), reference.values());
            assert_eq!(zs.len(), 6 + 2 * spec.modal_count());
            let mismatch = analyze::relative_mismatch(&zs, &zd);
            assert!(
                mismatch <= 1e-10,
                "{} {formulation}: structured vs dense {mismatch:e}",
                spec.name
            );
            let mut compared = 0;
            for (i, e) in structured.eigenvalues.iter().enumerate() {
                let here = zs[i];
                let close =
                    |w: &linear::Complex64| (w - here).norm() <= 1e-6 * here.norm().max(1.0);
                if zs.iter().filter(|w| close(w)).count() > 1 {
                    continue; // a multiple eigenvalue: its eigenvectors are not unique
                }
                let j = zd.iter().position(close).expect("a dense partner");
                let d = &reference.eigenvalues[j];
                same_shares(&e.participation, &d.participation, &spec.name, here);
                same_shares(
                    &e.elastic_participation,
                    &d.elastic_participation,
                    &spec.name,
                    here,
                );
                compared += 1;
            }
            assert!(compared > 0);
        }
    }
}

/// Two lists of participation shares name the same coordinates with the same shares (to
/// 1e-5: the dense route's eigenvectors come from inverse iteration, whose error grows as
/// neighbouring eigenvalues approach); a coordinate listed on one side only must sit at the
/// 5 % threshold on the other.
fn same_shares(
    a: &[analyze::Participation],
    b: &[analyze::Participation],
    spec: &str,
    at: linear::Complex64,
) {
    let share = |list: &[analyze::Participation], name: &str| {
        list.iter().find(|p| p.coordinate == name).map(|p| p.share)
    };
    for (one, other) in [(a, b), (b, a)] {
        for p in one {
            match share(other, &p.coordinate) {
                Some(s) => assert!(
                    (s - p.share).abs() <= 1e-5,
                    "{spec} at {at}: {} {} vs {s}",
                    p.coordinate,
                    p.share
                ),
                None => assert!(
                    p.share < analyze::PARTICIPATION_THRESHOLD + 1e-5,
                    "{spec} at {at}: {} only on one side",
                    p.coordinate
                ),
            }
        }
    }
}

/// `--check` reports the dense and the full-Jacobian comparisons, at rounding level.
#[test]
fn check_option_compares_with_the_dense_routes() {
    let s = specs::load("three-plates.toml");
    let options = analyze::Options {
        dense: false,
        check: true,
    };
    let a = analyze::analyze_with(&s, Formulation::Consistent, 5.0, &options).unwrap();
    let c = a.check.as_ref().expect("checked");
    assert!(c.dense_mismatch <= 1e-10, "{c:?}");
    assert!(c.removed_zeros <= 1e-8 && c.full_mismatch <= 1e-7, "{c:?}");
    assert_eq!(c.full_dim, 12 + 2 * s.modal_count());
    let text = analyze::text_report(&a);
    assert!(text.contains("check: the dense solver"), "{text}");
    let json = analyze::json_report(&a);
    assert_eq!(json["solver"]["method"], "structured");
    assert!(json["full_jacobian"]["dim"].as_u64().is_some());
}

/// At 2x2 modes the (2,2) mode has m and n even: `∫ sin(2 pi x1/l1) = ∫ sin(2 pi x2/l2) = 0`,
/// and the lever arm `r0 x n` is affine in `x`, so `b = 0` — it exerts no torque on the body
/// whatever the other plates do. Both plates' (2,2) are reported with that reason at
/// `omega = a pi^2 (4 + 1)`; the three other equal-frequency pairs give mirror combinations.
#[test]
fn vanishing_coupling_is_undamped_with_that_reason() {
    let s = specs::load("paper.toml").with_modes([2, 2]).unwrap();
    let omega = modal_omega(0.5, [1.0, 2.0], 2.0, 2.0);
    let a = run(&s, Formulation::Paper);
    assert_eq!(a.undamped_mode_count(), 5, "{:#?}", a.undamped);
    for plate in ["plate-1", "plate-2"] {
        let name = format!("{plate} (2,2)");
        let hits: Vec<_> = a
            .undamped
            .iter()
            .filter(|u| u.modes == [name.clone()])
            .collect();
        assert_eq!(hits.len(), 2, "{name}: {:#?}", a.undamped);
        for u in hits {
            assert!(u.reason.contains("vanishes"), "{}", u.reason);
            assert!(approx::abs_diff_eq!(
                u.im.abs(),
                omega,
                epsilon = 1e-9 * omega
            ));
        }
    }
    for (m, n) in [(1, 1), (1, 2), (2, 1)] {
        let want = format!("plate-1 ({m},{n}) minus plate-2 ({m},{n})");
        assert_eq!(
            a.undamped
                .iter()
                .filter(|u| u.reason.contains(&want))
                .count(),
            2,
            "{want}"
        );
    }
}

/// Bad input is refused with exit status 2.
#[test]
fn negative_gain_is_bad_input() {
    let s = specs::load("paper.toml");
    let err = analyze::analyze(&s, Formulation::Paper, -1.0).expect_err("refused");
    assert_eq!(err.status, 2);
}

/// The command line path: `run` refuses a plot file that is neither SVG nor PNG before doing
/// any work (exit status 2), and writes an SVG of the spectrum otherwise. The JSON object
/// round-trips through text with the documented keys.
#[test]
fn cli_plot_and_json() {
    let args = |plot: Option<std::path::PathBuf>| analyze::Args {
        model: xtask::options::ModelOptions::default(),
        closed_loop: xtask::options::LoopOptions {
            formulation: Some(Formulation::Consistent),
            k: Some(1.0),
            alpha: None,
        },
        json: true,
        plot,
        check: false,
        dense: false,
    };
    let err = analyze::run(&args(Some("spectrum.txt".into()))).expect_err("refused");
    assert_eq!(err.status, 2);
    assert!(err.message.contains(".svg or .png"), "{}", err.message);

    let path = std::env::temp_dir().join(format!("analyze-{}.svg", std::process::id()));
    analyze::run(&args(Some(path.clone()))).expect("plot written");
    let svg = std::fs::read_to_string(&path).expect("svg exists");
    let _ = std::fs::remove_file(&path);
    assert!(svg.contains("<svg"));

    let a = run(&specs::load("paper.toml"), Formulation::Consistent);
    let text = analyze::json_report(&a).to_string();
    let v: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    for key in [
        "eigenvalues",
        "undamped",
        "slowest_decay_rate",
        "formulation",
        "k",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let first = &v["eigenvalues"][0];
    assert!(first["re"].is_f64() && first["im"].is_f64());
    assert!(v["undamped"][0]["reason"].is_string());
}

/// The paper's body and plates with a third plate added as TOML text.
fn paper_with_third_plate(name: &str, plate3: &str) -> Spec {
    let paper = std::fs::read_to_string(specs::path("paper.toml")).unwrap();
    let text = format!(
        "{}\n[[plate]]\nname = \"plate-3\"\n{plate3}",
        paper.replacen("name = \"paper\"", &format!("name = \"{name}\""), 1)
    );
    model_spec::parse_str(name, &text).expect("valid spec").0
}

/// The eigenvalue with `Im > 0` nearest to `omega`.
fn near(a: &Analysis, omega: f64) -> &analyze::Eigenvalue {
    a.eigenvalues
        .iter()
        .filter(|e| e.im > 0.0)
        .min_by(|x, y| (x.im - omega).abs().total_cmp(&(y.im - omega).abs()))
        .expect("an oscillating eigenvalue")
}

/// Three plates with well separated frequencies (stiffness 0.5, 0.5 and 4 with a smaller third
/// plate: its (1,1) mode is 13x faster than the others), and no mirror symmetry broken: every
/// label is known in advance. The pair at the third plate's frequency is that plate alone;
/// the antisymmetric pair of the paper's plates is those two at 50 % each; every share is
/// in (0, 1], listed largest first, and the whole-energy shares add up to at most 1.
#[test]
fn participation_of_well_separated_plates() {
    let s = paper_with_third_plate(
        "separated",
        "size = [0.5, 0.8]\noffset = [0.0, 0.0, 1.0]\naxis_angle = { axis = [1.0, 0.0, 0.0], \
         degrees = 90.0 }\ndensity = 1.0\nstiffness = 4.0\nmodes = [1, 1]\n",
    );
    let a = run(&s, Formulation::Consistent);
    let omega3 = modal_omega(4.0, [0.5, 0.8], 1.0, 1.0);
    let e3 = near(&a, omega3);
    assert!(
        (e3.im - omega3).abs() < 0.1 * omega3,
        "{} vs {omega3}",
        e3.im
    );
    assert_eq!(
        e3.participation[0].coordinate, "plate-3 (1,1)",
        "{}",
        e3.mode
    );
    assert!(e3.participation[0].share > 0.9, "{}", e3.mode);
    assert!(e3.mode.starts_with("plate-3 (1,1) 9"), "{}", e3.mode);

    let antisymmetric = near(&a, modal_omega(0.5, [1.0, 2.0], 1.0, 1.0));
    assert_eq!(antisymmetric.mode, "plate-1 (1,1) 50%, plate-2 (1,1) 50%");

    for e in &a.eigenvalues {
        let total: f64 = e.participation.iter().map(|p| p.share).sum();
        assert!(total <= 1.0 + 1e-12 && total > 0.5, "{}: {total}", e.mode);
        for pair in e.participation.windows(2) {
            assert!(pair[0].share >= pair[1].share - 1e-6, "{}", e.mode);
        }
        assert!(
            e.participation
                .iter()
                .all(|p| p.share >= analyze::PARTICIPATION_THRESHOLD && p.share <= 1.0)
        );
    }
}

/// The mixed case of a tilted third plate with a 2x2 grid: the pairs at 11.96, 20.87 and
/// 25.59 rad/s share their energy between all three plates, and each label lists plate-3's
/// modes with the paper's two (before, all were labelled "plate-1 (1,1) and plate-2 (1,1)").
/// The slow pair at 0.28 rad/s is a rigid rotation about e3 whose elastic energy is 91 %
/// plate-3 (1,1); its label says so (before: "body axis e3" alone).
#[test]
fn participation_of_a_mixed_three_plate_spacecraft() {
    let s = paper_with_third_plate(
        "mixed",
        "size = [0.8, 1.5]\noffset = [0.3, 0.5, 0.2]\naxis_angle = { axis = [1.0, 1.0, 0.0], \
         degrees = 35.0 }\ndensity = 0.8\nstiffness = 0.7\nmodes = [2, 2]\n",
    );
    let a = run(&s, Formulation::Paper);
    let share = |e: &analyze::Eigenvalue, name: &str| {
        e.participation
            .iter()
            .find(|p| p.coordinate == name)
            .map_or(0.0, |p| p.share)
    };
    for (omega, plate3) in [
        (11.96, &["plate-3 (1,1)"][..]),
        (20.87, &["plate-3 (1,1)", "plate-3 (1,2)"][..]),
        (25.59, &["plate-3 (1,1)", "plate-3 (1,2)"][..]),
    ] {
        let e = near(&a, omega);
        assert!((e.im - omega).abs() < 0.01, "{} vs {omega}", e.im);
        for name in ["plate-1 (1,1)", "plate-2 (1,1)"].iter().chain(plate3) {
            assert!(share(e, name) > 0.09, "{name} in {}", e.mode);
            assert!(e.mode.contains(name), "{name} not in {}", e.mode);
        }
        let third: f64 = plate3.iter().map(|n| share(e, n)).sum();
        assert!(third > 0.2, "plate-3 carries {third} of {}", e.mode);
    }
    let slow = near(&a, 0.28);
    assert!((slow.im - 0.2818).abs() < 1e-3, "{}", slow.im);
    assert_eq!(slow.participation[0].coordinate, "body axis e3");
    let elastic = &slow.elastic_participation[0];
    assert_eq!(elastic.coordinate, "plate-3 (1,1)");
    assert!((elastic.share - 0.91).abs() < 0.01, "{}", elastic.share);
    assert!(
        slow.mode.contains("elastic energy: plate-3 (1,1) 91%"),
        "{}",
        slow.mode
    );
    // The JSON report carries the same shares.
    let json = analyze::json_report(&a);
    let first = &json["eigenvalues"][0]["participation"][0];
    assert!(first["coordinate"].is_string() && first["share"].is_f64());
}

/// A generated model as a [`dynamics::Engine`] (`rhs` and `closed_loop`, what the linear part is
/// read from).
macro_rules! emitted_engine {
    ($engine:ident, $module:ident) => {
        struct $engine(generated::$module::Model);

        impl dynamics::Engine for $engine {
            fn dim(&self) -> usize {
                generated::$module::DIM
            }
            fn rhs(&self, x: &[f64], f: &[f64; 3], out: &mut [f64]) {
                const DIM: usize = generated::$module::DIM;
                let x: &[f64; DIM] = x.try_into().expect("dim");
                let out: &mut [f64; DIM] = out.try_into().expect("dim");
                self.0.rhs_into(x, f, out);
            }
            fn control(&self, _: &[f64]) -> [f64; 3] {
                [f64::NAN; 3]
            }
            fn closed_loop(&self, x: &[f64], out: &mut [f64]) {
                const DIM: usize = generated::$module::DIM;
                let x: &[f64; DIM] = x.try_into().expect("dim");
                let out: &mut [f64; DIM] = out.try_into().expect("dim");
                self.0.closed_loop_into(x, out);
            }
            fn lyapunov(&self, _: &[f64]) -> f64 {
                f64::NAN
            }
        }
    };
}

emitted_engine!(Paper10x10, paper_10x10);
emitted_engine!(FourPlates, four_plates);

/// The sweep's route at `N = 4096`: the linearisation read from the emitted closed loop of
/// `four_plates` gives the slowest decay rate `analyze` reports from the oracle's constants.
#[test]
fn four_plates_decay_rate_from_the_emitted_closed_loop() {
    use generated::four_plates as m;
    let spec = specs::load("four-plates.toml");
    let engine = FourPlates(m::Model::new(&m::Params::default()).expect("model"));
    let (k, alpha) = (spec.control.k, spec.control.alpha);
    let part = dynamics::linear_part::LinearPart::closed_loop_of(&engine).unwrap();
    let read = dynamics::study::linear_model(&part, k, linear::attitude_spring(alpha)).unwrap();
    let values = dynamics::study::linear_eigenvalues(&read).unwrap();
    let [decay, _, _] = dynamics::study::spectrum_metrics(&values);
    let a = run(&spec, spec.formulation);
    assert_eq!(values.len(), 6 + 2 * spec.modal_count());
    let (swept, analyzed) = (decay.unwrap(), a.slowest_damped().unwrap().decay_rate());
    assert!(
        (swept - analyzed).abs() <= 1e-10 * analyzed,
        "{swept:e} vs {analyzed:e}"
    );
}

/// The sweep's route: the linearisation read from the emitted code (table form) equals the
/// oracle's constants, and its spectrum the one `analyze` reports.
#[test]
fn linearisation_read_from_the_emitted_closed_loop() {
    use generated::paper_10x10 as m;
    let spec = specs::load("paper.toml").with_modes([10, 10]).unwrap();
    for formulation in Formulation::ALL {
        let params = m::Params {
            formulation: match formulation {
                Formulation::Paper => m::Formulation::Paper,
                Formulation::Consistent => m::Formulation::Consistent,
            },
            ..m::Params::default()
        };
        let engine = Paper10x10(m::Model::new(&params).expect("model"));
        let (k, alpha) = (spec.control.k, spec.control.alpha);
        let part = dynamics::linear_part::LinearPart::closed_loop_of(&engine).unwrap();
        let read = dynamics::study::linear_model(&part, k, linear::attitude_spring(alpha)).unwrap();
        let constants = oracle::PlateConstants::new(&spec, formulation).unwrap();
        let oracle = linear::linear_model(&constants, k, alpha);
        for i in 0..3 {
            for j in 0..3 {
                assert!((read.mass[i][j] - oracle.mass[i][j]).abs() <= 1e-12);
            }
        }
        let b_max = oracle
            .modes
            .iter()
            .flat_map(|m| m.coupling)
            .fold(0.0f64, |a, b| a.max(b.abs()));
        for (r, o) in read.modes.iter().zip(&oracle.modes) {
            assert!((r.omega_squared - o.omega_squared).abs() <= 1e-12 * o.omega_squared);
            assert_eq!(r.damping_rate, 0.0);
            for c in 0..3 {
                assert!((r.coupling[c] - o.coupling[c]).abs() <= 1e-11 * b_max);
            }
            if o.coupling.iter().any(|c| c.abs() > 1e-9 * b_max) {
                assert!((r.mass - o.mass).abs() <= 1e-10 * o.mass);
            }
        }
        let values = dynamics::study::linear_eigenvalues(&read).unwrap();
        let a = run(&spec, formulation);
        let found = a.values();
        let mismatch = analyze::relative_mismatch(&values, &found);
        assert!(mismatch <= 1e-10, "{formulation}: {mismatch:e}");
    }
}
