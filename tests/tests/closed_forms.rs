//! The closed forms of `derive` (exact integrals) against the oracle's Gauss–Legendre
//! quadrature: `mu_k`, `kappa_k`, `b_k`, `J`, `C`, `L`, `S` for the committed specs and for a
//! spec with irrational orientation entries, nonzero offsets in every component and a
//! reflected plate. A disagreement here is a derivation bug (or a quadrature bug), before any
//! code is emitted.

use derive::expr::SymbolKind;
use derive::expr::eval::Evaluation;
use model_spec::{Edge, Formulation, Spec};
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
        approx::abs_diff_eq!(a, b, epsilon = 1e-12 * scale.max(1.0)),
        "{what}: closed form {a:e} vs quadrature {b:e}"
    );
}

fn compare(spec: &Spec) {
    // The per-mode closed forms of the straight-line form; the table form's functions of
    // (m, n) are checked by `table_closed_forms_match_quadrature`.
    let compiled = derive::compile::compile_as(spec, derive::modal::Form::StraightLine);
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
        close(
            eval.value(mode.damping),
            q.damping[k],
            q.damping[k],
            &format!("{what} d"),
        );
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
    compare(&load("paper.toml").with_modes([4, 5]).unwrap());
}

#[test]
fn three_plates_closed_forms_match_quadrature() {
    compare(&load("three-plates.toml"));
}

/// Plates with clamped and free edges: the straight-line form's constants from the generator's
/// Ritz basis against the oracle's quadrature and eigen-solver, damping included.
#[test]
fn ritz_plate_constants_match_quadrature() {
    compare(&load("cantilever-pair.toml"));
    compare(&load("mixed-spacecraft.toml"));
}

#[test]
fn skew_orientation_closed_forms_match_quadrature() {
    compare(&skew_spec());
}

/// The table form's closed forms, functions of the mode numbers, evaluated by interpreting
/// the programs that fill the tables in `Model::new` at every `(m, n)`: `mu_k`,
/// `kappa_k = mu_k (kappa_k / mu_k)` and `b_k = R_p beta_k` against the quadrature; modes
/// the layout leaves out of the coupling tables have `b_k = 0` in the quadrature too.
fn compare_tables(spec: &Spec) {
    let compiled = derive::compile::compile_as(spec, derive::modal::Form::Tables);
    let tables = compiled.tables.as_ref().expect("table form");
    let oracle = oracle::Evaluator::new(spec, Formulation::Consistent, 1.0, [1.0; 3]).unwrap();
    let q = oracle.constants();
    let mut covered = vec![0usize; spec.modal_count()];
    // Every table entry a block reads, over all plates: distinct, so no two modes share one.
    let mut entries = std::collections::BTreeSet::new();
    for (t, plate) in tables.groups.iter().zip(&spec.plates) {
        let rotation = plate.rotation();
        let run = |program, m, n| derive::modal::fill_values(program, spec, t, m, n);
        for m in 1..=t.grid[0] {
            for n in 1..=t.grid[1] {
                let k = t.first_mode + (m - 1) * t.grid[1] + (n - 1);
                let v = run(&t.fill_modes, m, n);
                let what = format!("{} plate {} ({m}, {n})", spec.name, t.group + 1);
                close(v[1], q.mu[k], q.mu[k], &format!("{what} mu"));
                close(
                    v[0] * v[1],
                    q.kappa[k],
                    q.kappa[k],
                    &format!("{what} kappa"),
                );
                // A damped model's third output is d_k / mu_k.
                if tables.damped {
                    close(
                        v[2] * v[1],
                        q.damping[k],
                        q.damping[k].max(1e-300),
                        &format!("{what} d"),
                    );
                }
            }
        }
        for b in &t.coupled {
            for (r, row) in b.rows.indices().enumerate() {
                for (j, col) in b.cols.indices().enumerate() {
                    let (m, n) = (row + 1, col + 1);
                    let k = t.first_mode + row * t.grid[1] + col;
                    covered[k] += 1;
                    let beta = run(&t.fill_coupled, m, n);
                    for (i, row) in rotation.iter().enumerate() {
                        let body = row[0] * beta[0] + row[1] * beta[1];
                        close(
                            body,
                            q.b[k][i],
                            1.0,
                            &format!("{} ({m}, {n}) b[{i}]", spec.name),
                        );
                        // (d / mu) beta, the damped table, in body coordinates.
                        if tables.damped {
                            let damped = row[0] * beta[6] + row[1] * beta[7];
                            close(
                                damped,
                                q.damping[k] / q.mu[k] * q.b[k][i],
                                1.0,
                                &format!("{} ({m}, {n}) (d/mu) b[{i}]", spec.name),
                            );
                        }
                    }
                    // The table entry of this mode is where the loops will look for it.
                    let entry = b.table_offset + r * b.cols.count + j;
                    assert!((t.first_coupled..t.first_coupled + t.coupled_count).contains(&entry));
                    assert!(entries.insert(entry), "table entry {entry} read twice");
                }
            }
        }
        for b in &t.uncoupled {
            for row in b.rows.indices() {
                for col in b.cols.indices() {
                    let k = t.first_mode + row * t.grid[1] + col;
                    covered[k] += 1;
                    assert!(
                        q.b[k]
                            .iter()
                            .all(|v| approx::abs_diff_eq!(*v, 0.0, epsilon = 1e-13)),
                        "mode {k}: {:?}",
                        q.b[k]
                    );
                }
            }
        }
    }
    // Every mode is in exactly one block.
    assert!(covered.iter().all(|&c| c == 1), "{covered:?}");
    // Blocks start at even entries (aligned pairs), and the plates' ranges tile the tables.
    for t in &tables.groups {
        assert!(t.coupled.iter().all(|b| b.table_offset % 2 == 0));
    }
    let counts: usize = tables.groups.iter().map(|t| t.coupled_count).sum();
    assert_eq!(counts, tables.coupled);
}

#[test]
fn table_closed_forms_match_quadrature() {
    compare_tables(&load("paper.toml").with_modes([5, 4]).unwrap());
    compare_tables(&skew_spec().with_modes([4, 5]).unwrap());
    compare_tables(&load("three-plates.toml").with_modes([3, 6]).unwrap());
}

/// The same for plates with clamped and free edges (their per-mode data) and damping: a
/// uniform ratio (`cantilever-pair`), one ratio per mode on a Ritz plate and, with the
/// paper's plates given a damping profile, on sine plates.
#[test]
fn table_closed_forms_of_ritz_and_damped_plates_match_quadrature() {
    compare_tables(&load("cantilever-pair.toml"));
    compare_tables(&load("mixed-spacecraft.toml"));
    let mut paper = load("paper.toml").with_modes([3, 2]).unwrap();
    for (p, plate) in paper.plates.iter_mut().enumerate() {
        plate.damping =
            model_spec::Damping::per_mode((0..6).map(|k| 0.01 * (1 + k + p) as f64).collect());
    }
    compare_tables(&paper);
    // A sine plate and a Ritz plate with damping profiles, in both orders: each reads its own
    // column of per-mode data.
    for ritz_first in [false, true] {
        let mut mixed = paper.clone();
        let p = usize::from(!ritz_first);
        mixed.plates[p].edges = [Edge::Free, Edge::Clamped, Edge::Free, Edge::Free];
        mixed.plates[p].poisson_ratio = Some(0.3);
        compare_tables(&mixed);
        compare(&mixed);
    }
}

#[test]
fn even_even_modes_do_not_couple() {
    // By the symmetry of sin(m pi x / l) about l/2, a mode with m and n both even integrates
    // to zero against any linear function: b_k vanishes exactly, not just numerically.
    let spec = load("paper.toml").with_modes([2, 2]).unwrap();
    let compiled = derive::compile::compile_as(&spec, derive::modal::Form::StraightLine);
    for mode in &compiled.mechanics.modes {
        let zero = mode.coupling.iter().all(|&b| compiled.arena.is_zero(b));
        assert_eq!(zero, mode.numbers == Some((2, 2)), "{:?}", mode.numbers);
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
