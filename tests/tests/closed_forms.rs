//! The closed forms of `derive` (exact integrals) against the oracle's Gauss–Legendre
//! quadrature: `mu_k`, `kappa_k`, `b_k`, `J`, `C`, `L`, `S` for the committed specs and for a
//! spec with irrational orientation entries, nonzero offsets in every component and a
//! reflected plate. A disagreement here is a derivation bug (or a quadrature bug), before any
//! code is emitted.

use derive::expr::SymbolKind;
use derive::expr::eval::Evaluation;
use model_spec::{Formulation, Spec};
use plate_tests::specs::load;

/// A spec whose third plate is rotated by 30 degrees about a skew axis (irrational entries),
/// with all three offsets nonzero, and a reflected second plate of another size.
fn skew_spec() -> Spec {
    let text = r#"
name = "skew"
formulation = "consistent"
[body]
inertia = [3.0, 4.0, 5.0]
[control]
k = 2.0
alpha = [1.0, 2.0, 3.0]
[[plate]]
name = "a"
size = [1.3, 0.7]
offset = [0.2, 0.9, -0.3]
orientation = "identity"
density = 0.9
stiffness = 0.4
modes = [3, 2]
[[plate]]
name = "b"
size = [0.6, 1.1]
offset = [-0.4, 0.5, 0.25]
orientation = "inverted"
density = 1.2
stiffness = 0.3
modes = [2, 2]
[[plate]]
name = "c"
size = [0.5, 0.8]
offset = [0.1, -0.6, 0.7]
axis_angle = { axis = [1.0, 2.0, 2.0], degrees = 30.0 }
density = 0.7
stiffness = 0.6
modes = [2, 3]
"#;
    model_spec::parse_str("skew.toml", text).unwrap().0
}

fn close(a: f64, b: f64, scale: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-12 * scale.max(1.0),
        "{what}: closed form {a:e} vs quadrature {b:e}"
    );
}

fn compare(spec: &Spec) {
    let compiled = derive::compile::compile(spec);
    let arena = &compiled.arena;
    let mut eval = Evaluation::new(arena, |s| match arena.symbol_info(s).kind {
        SymbolKind::Param(p) => p.value(spec),
        SymbolKind::Literal(v) => v,
        _ => f64::NAN,
    });
    let oracle = oracle::Evaluator::new(spec, Formulation::Consistent, 1.0, [1.0; 3]).unwrap();
    let q = oracle.constants();
    let m = &compiled.mechanics;
    assert_eq!(m.modes.len(), q.mu.len());
    for (k, mode) in m.modes.iter().enumerate() {
        let what = format!("{} mode {k} {:?}", spec.name, mode.numbers);
        close(
            eval.value(mode.modal_mass),
            q.mu[k],
            q.mu[k],
            &format!("{what} mu"),
        );
        close(
            eval.value(mode.modal_stiffness),
            q.kappa[k],
            q.kappa[k],
            &format!("{what} kappa"),
        );
        for i in 0..3 {
            close(
                eval.value(mode.coupling[i]),
                q.b[k][i],
                1.0,
                &format!("{what} b[{i}]"),
            );
        }
    }
    for (name, ours, theirs) in [
        ("J", &m.frozen_inertia, &q.frozen_inertia),
        ("C", &m.coupling_gram, &q.c_matrix),
        ("L", &m.paper_mass, &q.paper_l),
        ("S", &m.schur_complement, &q.schur),
    ] {
        for i in 0..3 {
            for j in 0..3 {
                let scale = theirs[i][i].abs().max(theirs[j][j].abs());
                close(
                    eval.value(ours[i][j]),
                    theirs[i][j],
                    scale,
                    &format!("{} {name}{i}{j}", spec.name),
                );
            }
        }
    }
}

#[test]
fn paper_closed_forms_match_quadrature() {
    compare(&load("paper.toml"));
    compare(&load("paper.toml").with_modes([4, 5]));
}

#[test]
fn three_plates_closed_forms_match_quadrature() {
    compare(&load("three-plates.toml"));
}

#[test]
fn skew_orientation_closed_forms_match_quadrature() {
    compare(&skew_spec());
}

#[test]
fn even_even_modes_do_not_couple() {
    // By the symmetry of sin(m pi x / l) about l/2, a mode with m and n both even integrates
    // to zero against any linear function: b_k vanishes exactly, not just numerically.
    let spec = load("paper.toml").with_modes([2, 2]);
    let compiled = derive::compile::compile(&spec);
    for mode in &compiled.mechanics.modes {
        let zero = mode.coupling.iter().all(|&b| compiled.arena.is_zero(b));
        assert_eq!(zero, mode.numbers == (2, 2), "{:?}", mode.numbers);
    }
}

#[test]
fn the_paper_plates_give_the_printed_l() {
    // (Z-N-11): with d3 = 0 and normals along e3, L = diag(I1, I2, I3 + J33) exactly.
    let spec = load("paper.toml");
    let c = derive::compile::compile(&spec);
    let m = &c.mechanics;
    let i1 = c.arena.print(m.paper_mass[0][0]);
    assert_eq!(i1, "I1");
    assert_eq!(c.arena.print(m.paper_mass[1][1]), "I2");
    assert!(c.arena.is_zero(m.paper_mass[0][1]));
    assert!(c.arena.is_zero(m.paper_mass[0][2]));
    assert!(c.arena.is_zero(m.paper_mass[1][2]));
}
