//! Appendages from finite-element modal data, checked physically: a beam of this project
//! written out as modal data (its own modes, participation factors and rigid-body mass
//! matrices about its root, in its own frame) and read back as a `[[modal]]` appendage gives
//! the same model as the beam itself: the same linearised spectrum (`analyze`), the same
//! right-hand side, and the same trajectories, in both formulations. And a body with one modal
//! appendage has, at `k = 0`, `alpha = 0`, the eigenvalues of the data alone.

use model_spec::{Formulation, Spec};
use plate_tests::modal_export::beam_as_modal_data;
use plate_tests::specs;

/// boom-craft with its beams in the order `[boom-2, boom-1]` (so that the last beam has the tip
/// body), and the same spec with `beam` (0 or 1 of that order) made the last appendage as modal
/// data written to `dir`: both have the same state layout when `beam` is the last beam.
fn beam_and_modal(dir: &std::path::Path) -> (Spec, Spec) {
    let mut with_beams = specs::boom_craft();
    with_beams.beams.swap(0, 1);
    let beam = with_beams.beams[1].clone();
    let data = dir.join("boom.modal.toml");
    std::fs::write(&data, beam_as_modal_data(&beam)).unwrap();
    let axes: Vec<String> = beam
        .axes
        .iter()
        .map(|a| format!("[{:?}, {:?}, {:?}]", a[0], a[1], a[2]))
        .collect();
    let text = format!(
        "name = \"modal_boom\"\nformulation = \"consistent\"\n[body]\ninertia = {:?}\n\
         [control]\nk = {:?}\nalpha = {:?}\n{}\n[[beam]]\nname = \"boom-2\"\nroot = {:?}\n\
         axes = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]\nlength = 1.5\n\
         mass_per_length = 0.08\nbending_stiffness = [0.4, 0.4]\nmodes = [4, 4]\ndamping = 0.005\n\
         [[modal]]\nname = \"boom-1\"\ndata = \"boom.modal.toml\"\nattach = [{:?}, {:?}, {:?}]\n\
         axes = [{}]\n",
        with_beams.body.inertia,
        with_beams.control.k,
        with_beams.control.alpha,
        plates_toml(),
        with_beams.beams[0].root,
        beam.root[0],
        beam.root[1],
        beam.root[2],
        axes.join(", "),
    );
    let spec_path = dir.join("modal-boom.toml");
    std::fs::write(&spec_path, &text).unwrap();
    let (modal, _) = model_spec::load(&spec_path).unwrap_or_else(|e| panic!("{e}"));
    (with_beams, modal)
}

/// The paper's two plates, as in boom-craft.
fn plates_toml() -> String {
    let text = std::fs::read_to_string(specs::path("boom-craft.toml")).unwrap();
    let start = text.find("[[plate]]").unwrap();
    let end = text.find("[[beam]]").unwrap();
    text[start..end].to_string()
}

fn eigenvalues(spec: &Spec, formulation: Formulation) -> Vec<dynamics::spectrum::Complex64> {
    let a = xtask::analyze::analyze(spec, formulation, spec.control.k).unwrap();
    a.values()
}

/// The largest distance between the eigenvalues of `a` and `b` matched one to one, each to
/// the nearest unmatched one (sorting alone pairs nearly equal eigenvalues arbitrarily).
fn spectral_distance(
    a: &[dynamics::spectrum::Complex64],
    b: &[dynamics::spectrum::Complex64],
) -> f64 {
    assert_eq!(a.len(), b.len());
    dynamics::spectrum::greedy_mismatch(a, b, |_| 1.0)
}

#[test]
fn a_beam_written_as_modal_data_is_the_same_model() {
    let dir = std::env::temp_dir().join(format!("plates-modal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (beams, modal) = beam_and_modal(&dir);
    assert_eq!(beams.state_names().len(), modal.state_names().len());
    for formulation in Formulation::ALL {
        // The spectrum.
        let (a, b) = (
            eigenvalues(&beams, formulation),
            eigenvalues(&modal, formulation),
        );
        assert_eq!(a.len(), b.len());
        let scale = a.iter().fold(0.0f64, |m, e| m.max(e.norm()));
        let worst = spectral_distance(&a, &b);
        eprintln!(
            "{formulation}: spectra differ by {:.1e} of the largest |lambda|",
            worst / scale
        );
        assert!(worst <= 1e-10 * scale, "{formulation}: {worst:e}");
        // Trajectories of the closed loop from the paper's initial attitude with the modes
        // excited, through the oracle (both specs), DOP853 at rtol 1e-11.
        let run = |spec: &Spec| {
            let ev = oracle::Evaluator::new(spec, formulation, spec.control.k, spec.control.alpha)
                .unwrap();
            let mut x0 = vec![0.0; spec.dim()];
            x0[4] = -1.0;
            x0[5] = 1.0;
            x0[7] = -1.0;
            x0[8] = -1.0;
            let layout = spec.layout();
            for (i, q) in layout.deflection_range().enumerate() {
                x0[q] = 0.01 / (i as f64 + 1.0);
            }
            let options = dynamics::integrate::Options {
                rtol: 1e-11,
                atol: 1e-13,
                ..Default::default()
            };
            let mut samples = Vec::new();
            dynamics::integrate::integrate(
                |_, x, dx| ev.closed_loop_into(x, dx).unwrap(),
                0.0,
                &x0,
                5.0,
                0.5,
                &options,
                |_, x| samples.push(x.to_vec()),
            )
            .unwrap();
            samples
        };
        let (p, q) = (run(&beams), run(&modal));
        let mut worst = 0.0f64;
        for (x, y) in p.iter().zip(&q) {
            let norm = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let diff = x
                .iter()
                .zip(y)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            worst = worst.max(diff / norm);
        }
        eprintln!("{formulation}: trajectories over [0, 5] differ by {worst:.1e} (relative)");
        assert!(worst < 1e-9, "{formulation}: {worst:e}");
        // And through `cargo xtask simulate` itself (the generated engine, scratch builds of
        // both specs), from its default initial state.
        let simulated = |spec_path: &std::path::Path| {
            let args = xtask::simulate::Args {
                model: xtask::options::ModelOptions {
                    spec: Some(spec_path.to_path_buf()),
                    ..Default::default()
                },
                formulation: vec![formulation],
                k: Some("5".into()),
                t_end: 5.0,
                rtol: 1e-11,
                ..Default::default()
            };
            let plan = xtask::simulate::plan(&args).unwrap();
            xtask::simulate::simulate_plan(&plan, false)
                .unwrap()
                .remove(0)
                .trajectory
        };
        let beams_path = dir.join("beams-first.toml");
        let mut text = std::fs::read_to_string(specs::path("boom-craft.toml")).unwrap();
        // The same reordering as `beams`: boom-2's table before boom-1's.
        let b1 = text.find("[[beam]]\nname = \"boom-1\"").unwrap();
        let b2 = text.find("[[beam]]\nname = \"boom-2\"").unwrap();
        let (first, second) = (text[b1..b2].to_string(), text[b2..].to_string());
        text.truncate(b1);
        text.push_str(&second);
        text.push('\n');
        text.push_str(&first);
        std::fs::write(&beams_path, text).unwrap();
        let (a, b) = (
            simulated(&beams_path),
            simulated(&dir.join("modal-boom.toml")),
        );
        assert_eq!(a.samples.len(), b.samples.len());
        let mut worst_sim = 0.0f64;
        for (x, y) in a.samples.iter().zip(&b.samples) {
            let norm = x.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let diff =
                x.x.iter()
                    .zip(&y.x)
                    .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            worst_sim = worst_sim.max(diff / norm);
        }
        eprintln!("{formulation}: `simulate` (generated engine) differs by {worst_sim:.1e}");
        assert!(worst_sim < 1e-9, "{formulation}: simulate {worst_sim:e}");
        // The generated right-hand side of both, at the same states.
        let rhs = |spec: &Spec, x: &[f64]| {
            let c = derive::compile::compile_as(spec, derive::modal::Form::StraightLine);
            let (_, constants) =
                derive::compile::model_constants(spec, &c.mass, &c.constant_program, formulation)
                    .unwrap();
            plate_tests::interpreter::run(&c.closed_loop, x, &[0.0; 3], &constants)
        };
        let x = &p[3];
        let (u, v) = (rhs(&beams, x), rhs(&modal, x));
        let scale = u.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        let diff = u
            .iter()
            .zip(&v)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            diff <= 1e-12 * scale,
            "{formulation}: generated rhs {diff:e} of {scale:e}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// One modal appendage on a body, `k = 0`, `alpha = 0`: the eigenvalues of the undamped
/// second-order system `[[I + J, B^T], [B, diag(m)]] x'' + diag(0, omega^2 m) x = 0`, computed
/// here from the data alone, are those `analyze` reports.
#[test]
fn a_body_with_modal_data_has_the_data_eigenvalues() {
    let dir = std::env::temp_dir().join(format!("plates-modal-eig-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (_, mut modal) = beam_and_modal(&dir);
    modal.plates.clear();
    modal.beams.clear();
    modal.control.k = 0.0;
    modal.control.alpha = [0.0; 3];
    modal.modals[0].damping = model_spec::Damping::none();
    let m = &modal.modals[0];
    // From the data: T, B (rows b_k = T^T L_k), J = T^T M_all T.
    let t = oracle::fe_modal::body_to_interface(m);
    let n = m.modes;
    let mut mass = nalgebra::DMatrix::<f64>::zeros(3 + n, 3 + n);
    let mut stiffness = nalgebra::DMatrix::<f64>::zeros(3 + n, 3 + n);
    let all = nalgebra::Matrix6::from_fn(|i, j| m.data.mass_all[i][j]);
    let j = t.transpose() * all * t;
    for p in 0..3 {
        mass[(p, p)] += modal.body.inertia[p];
        for q in 0..3 {
            mass[(p, q)] += j[(p, q)];
        }
    }
    for (k, mode) in m.retained().iter().enumerate() {
        let l = nalgebra::Vector6::from(mode.participation) * mode.generalized_mass;
        let b = t.transpose() * l;
        for p in 0..3 {
            mass[(p, 3 + k)] = b[p];
            mass[(3 + k, p)] = b[p];
        }
        mass[(3 + k, 3 + k)] = mode.generalized_mass;
        stiffness[(3 + k, 3 + k)] = mode.frequency * mode.frequency * mode.generalized_mass;
    }
    // omega^2 are the eigenvalues of M^-1 K (similar to the symmetric L^-1 K L^-T).
    let chol = mass.clone().cholesky().unwrap();
    let linv = chol.l().try_inverse().unwrap();
    let sym = &linv * &stiffness * linv.transpose();
    let mut expected: Vec<f64> = sym
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .filter(|&&w2| w2 > 1e-9)
        .map(|w2| w2.sqrt())
        .collect();
    expected.sort_by(f64::total_cmp);
    let a = xtask::analyze::analyze(&modal, Formulation::Consistent, 0.0).unwrap();
    let mut got: Vec<f64> = a
        .eigenvalues
        .iter()
        .map(|e| e.im)
        .filter(|&im| im > 1e-6)
        .collect();
    got.sort_by(f64::total_cmp);
    // The report names the appendage's kind in its fixed-body frequencies.
    let text = xtask::analyze::report::text_report(&a);
    assert!(
        text.lines().any(|l| l
            .trim_start()
            .starts_with(&format!("{} (modal data", modal.modals[0].name))),
        "{text}"
    );
    assert_eq!(got.len(), expected.len(), "{got:?} vs {expected:?}");
    for (g, e) in got.iter().zip(&expected) {
        assert!((g - e).abs() <= 1e-10 * e, "{g} vs {e}");
    }
    eprintln!(
        "{} frequencies from the data alone, matched to 1e-10",
        expected.len()
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The committed examples `model-spec/fe-array.modal.toml` and `fe-mast.modal.toml` are the
/// modal data of tip-loaded masts written by [`beam_as_modal_data`]: regenerated here, byte for
/// byte.
#[test]
fn the_committed_modal_data_is_reproducible() {
    use plate_tests::modal_export::{example_mast, long_mast};
    for (file, mast) in [
        ("fe-array.modal.toml", example_mast()),
        ("fe-mast.modal.toml", long_mast()),
    ] {
        let written = beam_as_modal_data(&mast);
        let path = specs::path(file);
        if std::env::var_os("PLATES_WRITE_MODAL_EXAMPLE").is_some() {
            std::fs::write(&path, &written).unwrap();
        }
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert_eq!(
            committed, written,
            "{file}: regenerate with PLATES_WRITE_MODAL_EXAMPLE=1"
        );
    }
}

/// The paper's plate 2 written as modal data about the centre of mass (`r_A = 0`, the body
/// frame as the FE frame, so `T = [0; Id]`): `L_k = (0, b_k)`, `M_A^all` with the plate's
/// mass and `J_p`, `M_A^free` with `C_p`, all from the generator's closed forms. The paper
/// model with plate 2 replaced by these data is the paper model.
#[test]
fn a_plate_written_as_modal_data_is_the_same_model() {
    let paper = specs::paper_3x3();
    let mut alone = paper.clone();
    alone.plates.remove(0);
    let compiled = derive::compile::compile_as(&alone, derive::modal::Form::StraightLine);
    let arena = &compiled.arena;
    let mut eval =
        derive::expr::eval::Evaluation::new(arena, |s| match arena.symbol_info(s).kind {
            derive::expr::SymbolKind::Param(p) => p.value(&alone),
            derive::expr::SymbolKind::Literal(v) => v,
            _ => f64::NAN,
        });
    let m = &compiled.mechanics;
    let plate = &alone.plates[0];
    let mass = plate.density * plate.size[0] * plate.size[1];
    let mut all = [[0.0f64; 6]; 6];
    let mut free = [[0.0f64; 6]; 6];
    for i in 0..3 {
        all[i][i] = mass;
        for j in 0..3 {
            all[3 + i][3 + j] = eval.value(m.frozen_inertia[i][j]);
            free[3 + i][3 + j] = eval.value(m.coupling_gram[i][j]);
        }
    }
    let mut data = format!(
        "format = 1\ninterface = \"O\"\nunits = {{ length = \"m\", mass = \"kg\" }}\n\
         [mass]\nall = [{}]\nfree = [{}]\n",
        plate_tests::modal_export::toml_rows(&all),
        plate_tests::modal_export::toml_rows(&free)
    );
    for md in &m.modes {
        let mu = eval.value(md.modal_mass);
        let omega = (eval.value(md.modal_stiffness) / mu).sqrt();
        let b: Vec<String> = (0..3)
            .map(|i| format!("{:?}", eval.value(md.coupling[i]) / mu))
            .collect();
        data += &format!(
            "[[mode]]\nfrequency = {omega:?}\ngeneralized_mass = {mu:?}\n\
             participation = [0.0, 0.0, 0.0, {}]\n",
            b.join(", ")
        );
    }
    let dir = std::env::temp_dir().join(format!("plates-modal-plate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("plate-2.modal.toml"), data).unwrap();
    let text = std::fs::read_to_string(specs::path("paper.toml")).unwrap();
    let cut = text.rfind("[[plate]]").unwrap();
    let text = format!(
        "{}[[modal]]\nname = \"plate-2\"\ndata = \"plate-2.modal.toml\"\nattach = [0.0, 0.0, 0.0]\n\
         axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n",
        text[..cut].replace("modes = [1, 1]", "modes = [3, 3]")
    );
    std::fs::write(dir.join("paper-modal.toml"), text).unwrap();
    let (modal, _) =
        model_spec::load(&dir.join("paper-modal.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(modal.dim(), paper.dim());
    for formulation in Formulation::ALL {
        let (a, b) = (
            eigenvalues(&paper, formulation),
            eigenvalues(&modal, formulation),
        );
        let scale = a.iter().fold(0.0f64, |m, e| m.max(e.norm()));
        let worst = spectral_distance(&a, &b);
        eprintln!(
            "plate as modal data, {formulation}: spectra differ by {:.1e}",
            worst / scale
        );
        assert!(worst <= 1e-10 * scale, "{formulation}: {worst:e}");
        let ev = |s: &Spec| {
            oracle::Evaluator::new(s, formulation, s.control.k, s.control.alpha).unwrap()
        };
        let (p, q) = (ev(&paper), ev(&modal));
        let mut x = vec![0.0; paper.dim()];
        for (i, v) in x.iter_mut().enumerate() {
            *v = ((i * 7 + 3) % 11) as f64 / 11.0 - 0.5;
        }
        let (u, v) = (p.closed_loop(&x).unwrap(), q.closed_loop(&x).unwrap());
        let scale = u.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        let diff = u
            .iter()
            .zip(&v)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            diff <= 1e-10 * scale,
            "{formulation}: closed loop {diff:e} of {scale:e}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A state for `dim = 12 + 2N`: `g~` from a random rotation, rates up to 10, `|q_k| <= 0.1`,
/// `|qdot_k| <= 1`.
fn random_state(rng: &mut plate_tests::random::Rng, dim: usize) -> Vec<f64> {
    let g = plate_tests::random::rotation(rng);
    let mut x = vec![0.0; dim];
    for i in 0..3 {
        for j in 0..3 {
            x[3 * i + j] = g[i][j] - if i == j { 1.0 } else { 0.0 };
        }
    }
    for v in &mut x[9..12] {
        *v = rng.uniform(-10.0, 10.0);
    }
    let n = (dim - 12) / 2;
    for k in 0..n {
        x[12 + k] = rng.uniform(-0.1, 0.1);
        x[12 + n + k] = rng.uniform(-1.0, 1.0);
    }
    x
}

/// The table form of models with modal data (the appendage one group of its modes, coupled
/// on the body axes) is their straight-line form: both lowered from the same spec by
/// `compile_as` and run by the interpreter (`plate_tests::interpreter`, the table form with
/// the tables `Model::new` fills and the loops of its state functions), `rhs`, `control`,
/// `closed_loop` and `lyapunov` at random states in both formulations, to 1e-12 relative.
/// Cases: fe-mast (three components, one damping ratio per mode from the file, a skew frame,
/// beside a damped plate and a damped beam), the same mirrored (`det R = -1`) with one ratio
/// for every mode and another interface point, and fe-array (its mast couples on two body
/// axes only: the third component is absent).
#[test]
fn the_table_form_of_modal_data_is_the_straight_line_form() {
    use derive::compile::compile_as;
    use derive::modal::Form;
    use plate_tests::compare::relative_max_error;
    use plate_tests::interpreter::{TableModel, run};
    const STATES: usize = 300;
    let mut mirrored = specs::fe_mast();
    let mast = &mut mirrored.modals[0];
    mast.axes[2] = mast.axes[2].map(|v| -v);
    mast.damping = model_spec::Damping::uniform(0.02);
    mast.attach = [-0.3, 0.25, 0.5];
    assert!(mast.determinant() < 0.0);
    let cases = [
        ("fe_mast", specs::fe_mast()),
        ("fe_mast mirrored", mirrored),
        ("fe_array", specs::fe_array()),
    ];
    let mut rng = plate_tests::random::Rng::new(0x7A3D_19C2_55E1_04B7);
    for (name, spec) in &cases {
        let straight = compile_as(spec, Form::StraightLine);
        let tables = compile_as(spec, Form::Tables);
        let layout = tables.tables.as_ref().expect("the table form");
        assert!(straight.tables.is_none());
        let mast = layout
            .groups
            .iter()
            .find(|g| g.appendage == spec.modal_number(0))
            .expect("the modal appendage is a group");
        assert_eq!(mast.grid, [1, spec.modals[0].modes]);
        eprintln!(
            "{name}: the mast's components on the body axes: {:?}",
            mast.components
        );
        for formulation in Formulation::ALL {
            let (_, constants) =
                derive::compile::compiled_constants(&straight, formulation).expect("A is PD");
            let model = TableModel::new(&tables, formulation);
            let mut worst = [0.0f64; 4];
            for _ in 0..STATES {
                let x = random_state(&mut rng, spec.dim());
                let f = plate_tests::random::torque(&mut rng);
                let pairs = [
                    (model.rhs(&x, &f), run(&straight.rhs, &x, &f, &constants)),
                    (
                        model.closed_loop(&x),
                        run(&straight.closed_loop, &x, &f, &constants),
                    ),
                    (
                        model.control(&x),
                        run(&straight.control, &x, &f, &constants),
                    ),
                    (
                        vec![model.lyapunov(&x)],
                        run(&straight.lyapunov, &x, &f, &constants),
                    ),
                ];
                for (w, (table, line)) in worst.iter_mut().zip(&pairs) {
                    *w = w.max(relative_max_error(table, line));
                }
            }
            eprintln!(
                "{name} ({formulation}): tables vs straight-line over {STATES} states: rhs \
                 {:.1e}, closed_loop {:.1e}, control {:.1e}, lyapunov {:.1e}",
                worst[0], worst[1], worst[2], worst[3]
            );
            assert!(
                worst.iter().all(|&w| w <= 1e-12),
                "{name} ({formulation}): {worst:?}"
            );
        }
    }
}
