//! Euler–Bernoulli beams against exact results: the frequencies of a free hub with one beam
//! (the planar frequency equation of the README, "Beams", solved here by bracketing through
//! `oracle::hub_beam`), its clamped (`eta -> inf`) and pinned-hub (`eta = p = 0`,
//! `tan = tanh`) limits, and the sum rule `sum_k b_k b_k^T / mu_k -> C_b` of the generator's
//! closed forms.
//!
//! The frequencies are read from `analyze --json` (the structured eigen-solver on the emitted
//! model's linearisation, `k = 0`, `alpha = 0`), so the whole chain spec -> derivation ->
//! emitted code -> spectrum is checked against a formula that shares nothing with it.

use model_spec::{Beam, Body, Control, Damping, Formulation, Spec};
use oracle::hub_beam::HubBeam;

/// A hub of inertia `I2 = eta2 m' l^3`, `I3 = eta3 m' l^3` (and a large `I1`) with one beam
/// along `e1`, root at `p l e1`, bending stiffness `EI_2` and `EI_3`, tip ratios `m`, `j`.
fn hub_with_beam(eta: [f64; 2], p: f64, tip: [f64; 2], ei: [f64; 2], modes: u32) -> Spec {
    let (l, mpl) = (2.0, 0.5);
    let scale = mpl * l * l * l;
    Spec {
        name: "hub_beam".into(),
        formulation: Formulation::Consistent,
        body: Body {
            // Bending along e'_2 = e2 turns the hub about e3, along e3 about e2.
            inertia: [50.0, eta[1] * scale, eta[0] * scale],
        },
        control: Control {
            k: 0.0,
            alpha: [0.0; 3],
        },
        plates: Vec::new(),
        beams: vec![Beam {
            name: "boom".into(),
            root: [p * l, 0.0, 0.0],
            axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            length: l,
            mass_per_length: mpl,
            bending_stiffness: ei,
            modes: [modes, modes],
            tip_mass: tip[0] * mpl * l,
            tip_inertia: tip[1] * mpl * l * l * l,
            tip_axial_inertia: 0.0,
            damping: Damping::none(),
        }],
        modals: Vec::new(),
    }
}

/// The positive frequencies `|Im lambda|` of `analyze --json`, ascending, without the rigid
/// zeros.
fn analysed_frequencies(spec: &Spec, formulation: Formulation) -> Vec<f64> {
    let analysis = xtask::analyze::analyze(spec, formulation, 0.0).expect("analysis succeeds");
    let json = xtask::analyze::json_report(&analysis);
    assert_eq!(json["appendages"][0]["kind"], "beam");
    assert_eq!(json["appendages"][0]["name"], "boom");
    let mut omega: Vec<f64> = json["eigenvalues"]
        .as_array()
        .expect("eigenvalues")
        .iter()
        .map(|e| e["im"].as_f64().expect("im"))
        .filter(|&im| im > 1e-6)
        .collect();
    omega.sort_by(f64::total_cmp);
    omega
}

/// The largest relative distance from each expected frequency to the nearest analysed one.
fn worst_match(expected: &[f64], analysed: &[f64]) -> f64 {
    expected
        .iter()
        .map(|w| {
            analysed
                .iter()
                .map(|a| (a - w).abs() / w)
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// The first four exact frequencies of both bending families.
fn exact_frequencies(spec: &Spec, eta: [f64; 2], p: f64, tip: [f64; 2]) -> Vec<f64> {
    let b = &spec.beams[0];
    let mut out = Vec::new();
    for (eta, stiffness) in eta.into_iter().zip(b.bending_stiffness) {
        let hub = HubBeam {
            eta,
            p,
            m: tip[0],
            j: tip[1],
        };
        out.extend(hub.frequencies(4, stiffness, b.mass_per_length, b.length));
    }
    out
}

#[test]
fn hub_and_beam_frequencies_are_the_exact_roots() {
    // (eta_2, eta_3), p, (m, j): bare beams and tip bodies, the root at the hub's centre and
    // off it. EI_3 / EI_2 = 1.7 keeps the two families apart.
    let cases = [
        ([1.0, 2.0], 0.0, [0.0, 0.0]),
        ([1.0, 0.5], 0.2, [0.0, 0.0]),
        ([3.0, 1.0], 0.1, [0.5, 0.02]),
        ([1.0, 1.5], 0.2, [1.0, 0.05]),
    ];
    for (eta, p, tip) in cases {
        let spec = hub_with_beam(eta, p, tip, [3.0, 5.1], 8);
        let exact = exact_frequencies(&spec, eta, p, tip);
        let consistent = worst_match(
            &exact,
            &analysed_frequencies(&spec, Formulation::Consistent),
        );
        let paper = worst_match(&exact, &analysed_frequencies(&spec, Formulation::Paper));
        eprintln!(
            "eta = {eta:?}, p = {p}, (m, j) = {tip:?}: first four of both families, worst \
             relative error consistent {consistent:.1e}, paper {paper:.1e}"
        );
        assert!(consistent < 1e-6, "consistent formulation: {consistent:e}");
        // The paper formulation's A = L is the infinite-mode limit, not the truncated
        // model's, so it only converges with the modes (reported, loosely bounded).
        assert!(paper < 5e-3, "paper formulation: {paper:e}");
    }
}

#[test]
fn the_limits_of_the_frequency_equation() {
    // A hub a million times heavier than the beam holds it clamped: 1.87510, 4.69409.
    let eta = [1e6, 1e6];
    let spec = hub_with_beam(eta, 0.0, [0.0, 0.0], [3.0, 5.1], 8);
    let analysed = analysed_frequencies(&spec, Formulation::Consistent);
    let b = &spec.beams[0];
    let scale =
        |c: usize| (b.bending_stiffness[c] / b.mass_per_length).sqrt() / (b.length * b.length);
    let clamped: Vec<f64> = [1.875_104_068_711_961, 4.694_091_132_974_175]
        .iter()
        .flat_map(|l| [0, 1].map(|c| l * l * scale(c)))
        .collect();
    let err = worst_match(&clamped, &analysed);
    eprintln!("eta = 1e6: clamped roots to {err:.1e}");
    assert!(err < 1e-5, "{err:e}");
    // A hub without inertia turning about the root: tan lambda = tanh lambda, 3.92660, 7.06858.
    let eta = [1e-7, 1e-7];
    let spec = hub_with_beam(eta, 0.0, [0.0, 0.0], [3.0, 5.1], 8);
    let analysed = analysed_frequencies(&spec, Formulation::Consistent);
    let pinned: Vec<f64> = [3.926_602_312_047_919, 7.068_582_745_628_732]
        .iter()
        .flat_map(|l| [0, 1].map(|c| l * l * scale(c)))
        .collect();
    let err = worst_match(&pinned, &analysed);
    eprintln!("eta = 1e-7, p = 0: tan = tanh roots to {err:.1e}");
    assert!(err < 1e-5, "{err:e}");
}

/// Share of `trace C_b` that the retained modes' `sum_k b_k b_k^T / mu_k` captures, from the
/// generator's closed forms at the spec's values.
fn captured_share(spec: &Spec) -> f64 {
    let compiled = derive::compile::compile_as(spec, derive::modal::Form::StraightLine);
    let arena = &compiled.arena;
    let mut eval =
        derive::expr::eval::Evaluation::new(arena, |s| match arena.symbol_info(s).kind {
            derive::expr::SymbolKind::Param(p) => p.value(spec),
            derive::expr::SymbolKind::Literal(v) => v,
            _ => f64::NAN,
        });
    let m = &compiled.mechanics;
    let mut captured = 0.0;
    for md in &m.modes {
        let mu = eval.value(md.modal_mass);
        for i in 0..3 {
            let b = eval.value(md.coupling[i]);
            captured += b * b / mu;
        }
    }
    let complete: f64 = (0..3).map(|i| eval.value(m.coupling_gram[i][i])).sum();
    captured / complete
}

#[test]
fn the_modal_sum_approaches_the_complete_coupling() {
    // One beam with a tip body, its root off the centre of mass, a tilted frame.
    let mut shares = Vec::new();
    for modes in [4, 8, 16] {
        let mut spec = hub_with_beam([2.0, 2.0], 0.3, [0.4, 0.01], [3.0, 5.1], modes);
        spec.beams[0].root = [0.6, 0.2, -0.1];
        spec.beams[0].axes = [[0.6, 0.8, 0.0], [-0.8, 0.6, 0.0], [0.0, 0.0, 1.0]];
        let share = captured_share(&spec);
        // The same share from the oracle's quadrature and its own modes.
        let constants = oracle::PlateConstants::new(&spec, Formulation::Consistent).unwrap();
        let beam = &constants.beams[0];
        let complete: f64 = (0..3).map(|i| beam.c_matrix[i][i]).sum();
        let generated_complete = {
            let compiled = derive::compile::compile_as(&spec, derive::modal::Form::StraightLine);
            let arena = &compiled.arena;
            let mut eval =
                derive::expr::eval::Evaluation::new(arena, |s| match arena.symbol_info(s).kind {
                    derive::expr::SymbolKind::Param(p) => p.value(&spec),
                    derive::expr::SymbolKind::Literal(v) => v,
                    _ => f64::NAN,
                });
            (0..3)
                .map(|i| eval.value(compiled.mechanics.coupling_gram[i][i]))
                .sum::<f64>()
        };
        assert!(
            (generated_complete - complete).abs() < 1e-12 * complete,
            "C_b: {generated_complete} vs the oracle's {complete}"
        );
        eprintln!("{modes} modes per plane: sum b b^T / mu captures {share:.6} of trace C_b");
        shares.push(share);
    }
    // Bessel: below the complete coupling, and rising towards it.
    assert!(shares.iter().all(|&s| s < 1.0));
    assert!(shares.windows(2).all(|w| w[1] > w[0]), "{shares:?}");
    assert!(shares[2] > 0.98, "{shares:?}");
}
