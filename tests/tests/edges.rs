//! Plates held any way: clamped, simply supported and free edges, and structural damping.
//!
//! - Frequency parameters `lambda^2 = omega l^2 sqrt(rho / D) = omega l^2 / a` of a square
//!   plate (nu = 0.3) from `analyze --json` (its `plates[].frequencies`, the oracle's Ritz
//!   problem) with an 8 x 8 basis: C-F-F-F and C-C-C-C within 0.5 % of Leissa's table, and
//!   not below the converged values (a Ritz basis bounds the frequencies from above; the
//!   bounds used are a little below the published converged values). The Ritz solver on
//!   S-S-S-S is exact.
//! - The generator's basis (`derive::appendage::plate::ritz`, closed-form integrals and its own eigen-solver)
//!   gives the oracle's frequencies (quadrature and nalgebra) to 1e-12, for every family.
//! - With damping and k > 0 every mode of the paper's spacecraft decays; without damping the
//!   antisymmetric pair stays undamped.

use model_spec::{Formulation, Spec};
use plate_tests::specs;
use xtask::analyze;

/// Leissa (1973), square plate, nu = 0.3: C-F-F-F and C-C-C-C.
const CFFF_LEISSA: [f64; 5] = [3.4917, 8.5246, 21.429, 27.331, 31.111];
const CCCC_LEISSA: [f64; 5] = [35.992, 73.413, 73.413, 108.27, 131.64];
/// Just below the converged values of the literature (C-F-F-F about 0.6 % under Leissa's
/// 36-term values, C-C-C-C about 0.02 %): a Ritz result under these is too flexible.
const CFFF_FLOOR: [f64; 5] = [3.47, 8.50, 21.28, 27.19, 30.95];
const CCCC_FLOOR: [f64; 5] = [35.98, 73.39, 73.39, 108.21, 131.57];

/// The paper's body with one square plate `l = 1`, `rho = 1`, `a = 1`, nu = 0.3 (so that the
/// frequency parameter is omega itself).
fn square_plate(edges: &str, modes: u32) -> Spec {
    let text = format!(
        r#"name = "square"
formulation = "consistent"
[body]
inertia = [1.0, 1.0, 1.0]
[control]
k = 1.0
alpha = [1.0, 1.0, 1.0]
[[plate]]
name = "square"
size = [1.0, 1.0]
offset = [0.0, 1.0, 0.0]
orientation = "identity"
density = 1.0
stiffness = 1.0
poisson_ratio = 0.3
edges = "{edges}"
modes = [{modes}, {modes}]
"#
    );
    model_spec::parse_str("square.toml", &text)
        .expect("the square plate is a valid spec")
        .0
}

/// The plate's frequencies as `analyze --json` reports them.
fn analyzed_frequencies(spec: &Spec) -> Vec<f64> {
    let a = analyze::analyze(spec, Formulation::Consistent, 1.0).expect("analysis succeeds");
    let json = analyze::json_report(&a);
    json["plates"][0]["frequencies"]
        .as_array()
        .expect("plates[0].frequencies")
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect()
}

fn check_against_leissa(edges: &str, leissa: &[f64; 5], floor: &[f64; 5]) {
    let got = analyzed_frequencies(&square_plate(edges, 8));
    eprintln!("{edges} 8x8: {:?}", &got[..5]);
    for i in 0..5 {
        let rel = (got[i] - leissa[i]) / leissa[i];
        assert!(
            rel.abs() <= 5e-3,
            "{edges} mode {}: {} vs Leissa {} ({:+.3} %)",
            i + 1,
            got[i],
            leissa[i],
            100.0 * rel
        );
        assert!(
            got[i] >= floor[i],
            "{edges} mode {}: {} is below the converged value {}: a Ritz value cannot be",
            i + 1,
            got[i],
            floor[i]
        );
    }
}

#[test]
fn cantilevered_square_plate_matches_leissa() {
    check_against_leissa("CFFF", &CFFF_LEISSA, &CFFF_FLOOR);
}

#[test]
fn clamped_square_plate_matches_leissa() {
    check_against_leissa("CCCC", &CCCC_LEISSA, &CCCC_FLOOR);
}

/// The generator's Ritz solver fed a simply supported plate (whose sine basis makes the Ritz
/// problem exact) returns `pi^2 (m^2 + n^2)`: the sine path and the Ritz path agree.
#[test]
fn simply_supported_square_plate_is_exact() {
    let e = model_spec::Edge::SimplySupported;
    let basis = derive::appendage::plate::ritz::plate_modes([e; 4], 0.3, [1.0, 1.0], [8, 8]);
    let mut exact: Vec<f64> = (1..=8)
        .flat_map(|m| (1..=8).map(move |n| std::f64::consts::PI.powi(2) * (m * m + n * n) as f64))
        .collect();
    exact.sort_by(f64::total_cmp);
    for (mode, e) in basis.modes.iter().zip(&exact) {
        let g = mode.stiffness_ratio.sqrt();
        assert!((g - e).abs() <= 1e-12 * e, "{g} vs {e}");
    }
}

/// Ritz values of nested bases never increase: 4x4, 6x6, 8x8 on C-F-F-F (the README's
/// convergence table comes from the same runs).
#[test]
fn ritz_values_fall_as_the_basis_grows() {
    let rows: Vec<Vec<f64>> = [4, 6, 8]
        .iter()
        .map(|&m| analyzed_frequencies(&square_plate("CFFF", m))[..5].to_vec())
        .collect();
    for pair in rows.windows(2) {
        for (finer, coarser) in pair[1].iter().zip(&pair[0]) {
            assert!(*finer <= coarser * (1.0 + 1e-10), "{rows:?}");
        }
    }
}

/// The generator's fixed-body frequencies (`cargo xtask spec`) and the oracle's agree for
/// every pair of end conditions.
#[test]
fn generator_and_oracle_agree_on_every_family() {
    for edges in [
        "CFFF", "FCFF", "CCCC", "CSCF", "SFSF", "SCSC", "CFCF", "SSFF", "FSCS",
    ] {
        let spec = square_plate(edges, 5);
        let mut generated = derive::appendage::fixed_body_frequencies(&spec, 0);
        generated.sort_by(f64::total_cmp);
        let oracle = oracle::PlateConstants::frequencies(&spec.plates[0]).unwrap();
        for (g, o) in generated.iter().zip(&oracle) {
            assert!((g - o).abs() <= 1e-12 * o, "{edges}: {g} vs {o}");
        }
    }
}

/// The paper's antisymmetric pair at +-6.17i is out of the feedback's reach; structural
/// damping of the plates damps it (and every other mode).
#[test]
fn damping_reaches_what_the_feedback_cannot() {
    let undamped = specs::paper();
    let mut damped = undamped.clone();
    for plate in &mut damped.plates {
        plate.damping = model_spec::Damping::uniform(0.01);
    }
    for formulation in Formulation::ALL {
        let a = analyze::analyze(&undamped, formulation, 5.0).unwrap();
        assert_eq!(a.undamped_mode_count(), 1, "{formulation}");
        let a = analyze::analyze(&damped, formulation, 5.0).unwrap();
        assert!(a.undamped.is_empty(), "{formulation}: {:#?}", a.undamped);
        assert_eq!(a.growing_count(), 0);
        assert_eq!(a.structurally_damped, 2);
        assert!(
            a.eigenvalues.iter().all(|e| e.re < -1e-4),
            "{formulation}: every eigenvalue must move into the left half-plane"
        );
    }
}
