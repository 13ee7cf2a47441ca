//! `cargo xtask export --to c` of the paper's spec: the shared and the static library and the
//! C99 header. A C program (`tests/export/paper_check.c`), compiled with
//! `gcc -std=c99 -Wall -Wextra -Werror` against the header and linked once statically and
//! once against the shared library, evaluates 50 random states per formulation through the C
//! interface; every number must equal the Rust model's (`generated::paper`) bit for bit. The
//! error paths (a rejected parameter with its message, an unknown formulation, a NULL model)
//! give their documented statuses. The same for `boom-craft.toml` (plates and beams, through
//! `tests/export/boom_craft_check.c`): the closed loop, the right-hand side, the Lyapunov
//! functional and the Jacobian for the spec's parameters and for changed beam parameters,
//! the default parameters through the C struct, and the refused beam parameters with the
//! Rust messages. And for `fe-array.toml` (a plate and an appendage from finite-element modal
//! data, through `tests/export/fe_array_check.c`): the same with changed and refused
//! parameters of the modal appendage.

use generated::boom_craft as b;
use generated::fe_array as fe;
use generated::paper as m;
use model_spec::Formulation;
use plate_tests::random::{self, Amplitudes, Attitude, ModalRates, Rng};
use plate_tests::{specs, to_generated};
use std::io::Write as _;
use std::path::Path;
use std::process::{Command, Stdio};

const STATES: usize = 50;

fn gcc(dir: &Path, out: &str, link: &[&str]) {
    gcc_source(dir, "paper_check.c", out, link);
}

/// Compiles `tests/export/<source>` against the header in `dir` into `dir/<out>`.
fn gcc_source(dir: &Path, source: &str, out: &str, link: &[&str]) {
    let status = Command::new("gcc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I"])
        .arg(dir)
        .arg(specs::root().join("tests/export").join(source))
        .args(link)
        .arg("-o")
        .arg(dir.join(out))
        .status()
        .expect("gcc runs");
    assert!(status.success(), "gcc failed for {out}");
}

/// The Rust side of one case, as the C program prints it.
fn expected(formulation: Formulation, x: &[f64; m::DIM], f: &[f64; 3]) -> String {
    let params = m::Params {
        formulation: to_generated!(m, formulation),
        ..m::Params::default()
    };
    let model = m::Model::new(&params).unwrap();
    let mut values: Vec<f64> = model.rhs(x, f).to_vec();
    values.extend(model.control(x));
    values.extend(model.closed_loop(x));
    values.push(model.lyapunov(x));
    let mut jac = [[0.0; m::DIM]; m::DIM];
    model.closed_loop_jacobian(x, &mut jac);
    values.extend(jac.iter().flatten());
    model.rhs_jacobian_state(x, f, &mut jac);
    values.extend(jac.iter().flatten());
    let mut jac_f = [[0.0; 3]; m::DIM];
    model.rhs_jacobian_torque(x, f, &mut jac_f);
    values.extend(jac_f.iter().flatten());
    let bits: Vec<String> = values
        .iter()
        .map(|v| format!("{:016x}", v.to_bits()))
        .collect();
    format!("case {}", bits.join(" "))
}

#[test]
fn the_c_interface_gives_the_rust_numbers_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("plates-export-c-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let written =
        xtask::export::export_c(&specs::paper(), &dir, "tests/tests/export_c.rs").expect("export");
    for name in ["paper.h", "libpaper.so", "libpaper.a"] {
        assert!(written.contains(&dir.join(name)), "{name} not written");
    }
    gcc(
        &dir,
        "check_static",
        &[
            dir.join("libpaper.a").to_str().unwrap(),
            "-lm",
            "-lpthread",
            "-ldl",
        ],
    );
    gcc(
        &dir,
        "check_shared",
        &["-L", dir.to_str().unwrap(), "-lpaper"],
    );

    let mut rng = Rng::new(2024);
    let mut input = format!("{}\n", 2 * STATES);
    let mut want = Vec::new();
    for formulation in Formulation::ALL {
        for _ in 0..STATES {
            let x: [f64; m::DIM] = random::state(
                &mut rng,
                Attitude::Rotation,
                Amplitudes::Uniform,
                ModalRates::Uniform,
            );
            let f = random::torque(&mut rng);
            let code = match formulation {
                Formulation::Paper => 0,
                Formulation::Consistent => 1,
            };
            let bits: Vec<String> = x
                .iter()
                .chain(&f)
                .map(|v| format!("{:016x}", v.to_bits()))
                .collect();
            input.push_str(&format!("{code} {}\n", bits.join(" ")));
            want.push(expected(formulation, &x, &f));
        }
    }
    for binary in ["check_static", "check_shared"] {
        let mut child = Command::new(dir.join(binary))
            .env("LD_LIBRARY_PATH", &dir)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("the C program runs");
        child
            .stdin
            .take()
            .unwrap()
            .write_all(input.as_bytes())
            .unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(out.status.success(), "{binary}: {:?}", out.status);
        let text = String::from_utf8(out.stdout).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), want.len() + 3, "{binary}");
        for (i, (got, want)) in lines.iter().zip(&want).enumerate() {
            assert!(
                got == want,
                "{binary}: case {i} differs from the Rust model"
            );
        }
        // negative gain: NON_PHYSICAL (5), model left NULL, describe gives the same status;
        // formulation 7: UNKNOWN_FORMULATION (2); NULL model: NULL_POINTER (1).
        assert_eq!(lines[want.len()], "statuses 5 1 5 2 1", "{binary}");
        let params = m::Params {
            k: -1.0,
            ..m::Params::default()
        };
        let rust_message = m::Model::new(&params).unwrap_err().to_string();
        assert_eq!(
            lines[want.len() + 1],
            format!("message {rust_message}"),
            "{binary}"
        );
        assert!(
            lines[want.len() + 2].starts_with("status-text a parameter is outside"),
            "{binary}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The FMU of the same spec is the same file twice (fixed zip times, deterministic
/// description and library), and holds the description and the linux64 binary. FMPy's
/// validation and simulation of it run in `.ci/run` (`tests/export/fmu_check.py`).
#[test]
fn the_fmu_is_deterministic() {
    let base = std::env::temp_dir().join(format!("plates-export-fmu-{}", std::process::id()));
    let (a, b) = (base.join("a"), base.join("b"));
    let spec = specs::paper();
    xtask::export::export_fmu(&spec, &a, "test").unwrap();
    xtask::export::export_fmu(&spec, &b, "test").unwrap();
    let (fa, fb) = (
        std::fs::read(a.join("paper.fmu")).unwrap(),
        std::fs::read(b.join("paper.fmu")).unwrap(),
    );
    assert!(fa == fb, "two exports of one spec differ");
    let text = String::from_utf8_lossy(&fa);
    for entry in ["modelDescription.xml", "binaries/linux64/paper.so"] {
        assert!(text.contains(entry), "{entry} not in the FMU");
    }
    let _ = std::fs::remove_dir_all(&base);
}

/// The input of a C check program and the lines it must print for them: `CASES` random
/// states and torques per formulation (seeded), each line the formulation's code and the
/// numbers' bit patterns, with `expected` of each case.
fn random_cases<const DIM: usize>(
    seed: u64,
    expected: fn(Formulation, &[f64; DIM], &[f64; 3]) -> String,
) -> (String, Vec<String>) {
    const CASES: usize = 10;
    let mut rng = Rng::new(seed);
    let mut input = format!("{}\n", 2 * CASES);
    let mut want = Vec::new();
    for formulation in Formulation::ALL {
        for _ in 0..CASES {
            let x: [f64; DIM] = random::state(
                &mut rng,
                Attitude::Rotation,
                Amplitudes::Uniform,
                ModalRates::Uniform,
            );
            let f = random::torque(&mut rng);
            let code = match formulation {
                Formulation::Paper => 0,
                Formulation::Consistent => 1,
            };
            input.push_str(&format!("{code}{}\n", bits(&[&x[..], &f[..]].concat())));
            want.push(expected(formulation, &x, &f));
        }
    }
    (input, want)
}

/// The hex bit patterns of `values`, each after a space.
fn bits(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!(" {:016x}", v.to_bits()))
        .collect()
}

/// The free parameters `change` of `boom_craft_check.c` changes, changed the same way.
fn changed(mut p: b::Params) -> b::Params {
    p.beams[0].bending_stiffness[1] = 0.9;
    p.beams[0].tip_axial_inertia = 0.0007;
    p.beams[0].root[0] = 0.55;
    p.beams[1].length = 1.7;
    p.beams[1].mass_per_length = 0.09;
    p.beams[1].damping = 0.01;
    p.plates[1].density = 1.5;
    p
}

/// The Rust side of one case of `boom_craft_check.c`, as it prints it.
fn expected_boom(formulation: Formulation, x: &[f64; b::DIM], f: &[f64; 3]) -> String {
    let params = b::Params {
        formulation: to_generated!(b, formulation),
        ..b::Params::default()
    };
    let model = b::Model::new(&params).unwrap();
    let other = b::Model::new(&changed(params)).unwrap();
    let mut values: Vec<f64> = model.rhs(x, f).to_vec();
    values.extend(model.control(x));
    values.extend(model.closed_loop(x));
    values.push(model.lyapunov(x));
    let mut jac = [[0.0; b::DIM]; b::DIM];
    model.closed_loop_jacobian(x, &mut jac);
    values.extend(jac.iter().flatten());
    values.extend(other.rhs(x, f));
    values.extend(other.closed_loop(x));
    // The changed parameters do change the model (else the check would not see them).
    assert_ne!(model.closed_loop(x), other.closed_loop(x));
    format!("case{}", bits(&values))
}

#[test]
fn the_c_interface_of_a_model_with_beams_gives_the_rust_numbers_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("plates-export-c-beams-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let spec = specs::boom_craft();
    let written = xtask::export::export_c(&spec, &dir, "tests/tests/export_c.rs").expect("export");
    for name in ["boom_craft.h", "libboom_craft.so", "libboom_craft.a"] {
        assert!(written.contains(&dir.join(name)), "{name} not written");
    }
    let header = std::fs::read_to_string(dir.join("boom_craft.h")).unwrap();
    for text in [
        "#define BOOM_CRAFT_BEAMS 2",
        "boom_craft_beam_params beams[BOOM_CRAFT_BEAMS];",
        "beams: boom-1, boom-2",
        "beams[0] (boom-1): fixed by its tip body: length = 2.0, mass_per_length = 0.1, \
         tip_mass = 0.05, tip_inertia = 0.001; structural zeros: root[1], damping",
        "#define BOOM_CRAFT_X_QDOT_4_E3_4 47",
    ] {
        assert!(header.contains(text), "the header lacks {text:?}");
    }
    compile_both(&dir, "boom_craft_check.c", "boom_craft");

    let (input, mut want) = random_cases::<{ b::DIM }>(2025, expected_boom);
    // The defaults in the order of the C struct.
    let p = b::Params::default();
    let formulation = match p.formulation {
        b::Formulation::Paper => 0,
        b::Formulation::Consistent => 1,
    };
    let mut numbers: Vec<f64> = p.inertia.to_vec();
    numbers.push(p.k);
    numbers.extend(p.alpha);
    for q in &p.plates {
        numbers.extend(q.size);
        numbers.extend(q.offset);
        numbers.extend([q.density, q.stiffness, q.damping]);
    }
    for q in &p.beams {
        numbers.extend(q.root);
        numbers.extend([q.length, q.mass_per_length]);
        numbers.extend(q.bending_stiffness);
        numbers.extend([q.tip_mass, q.tip_inertia, q.tip_axial_inertia, q.damping]);
    }
    want.push(format!("defaults {formulation}{}", bits(&numbers)));
    // The refusals: status of new, model left NULL, status of describe, the Rust message.
    let mut refusal = |what: &str, status: i32, change: &dyn Fn(&mut b::Params)| {
        let mut p = b::Params::default();
        change(&mut p);
        let message = b::Model::new(&p).unwrap_err().to_string();
        want.push(format!("refused {what} {status} 1 {status} {message}"));
    };
    refusal("tip-body-length", 4, &|p| p.beams[0].length = 2.5);
    refusal("structural-zero", 4, &|p| p.beams[1].tip_mass = 0.01);
    refusal("negative-stiffness", 5, &|p| {
        p.beams[1].bending_stiffness[0] = -1.0
    });

    run_checks(&dir, &input, &want);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Compiles `tests/export/<source>` against the export in `dir` of the library `lib`, once
/// linked statically and once against the shared library.
fn compile_both(dir: &Path, source: &str, lib: &str) {
    gcc_source(
        dir,
        source,
        "check_static",
        &[
            dir.join(format!("lib{lib}.a")).to_str().unwrap(),
            "-lm",
            "-lpthread",
            "-ldl",
        ],
    );
    gcc_source(
        dir,
        source,
        "check_shared",
        &["-L", dir.to_str().unwrap(), &format!("-l{lib}")],
    );
}

/// Runs both programs of [`compile_both`] on `input`; their lines must be `want`.
fn run_checks(dir: &Path, input: &str, want: &[String]) {
    for binary in ["check_static", "check_shared"] {
        let mut child = Command::new(dir.join(binary))
            .env("LD_LIBRARY_PATH", dir)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("the C program runs");
        let mut stdin = child.stdin.take().unwrap();
        let text = input.to_string();
        // The output is large: write from another thread while it is read.
        let writer = std::thread::spawn(move || stdin.write_all(text.as_bytes()).unwrap());
        let out = child.wait_with_output().unwrap();
        writer.join().unwrap();
        assert!(out.status.success(), "{binary}: {:?}", out.status);
        let text = String::from_utf8(out.stdout).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), want.len(), "{binary}");
        for (i, (got, want)) in lines.iter().zip(want).enumerate() {
            assert!(
                got == want,
                "{binary}: line {i} differs from the Rust model:\n{}\n{}",
                &got[..got.len().min(300)],
                &want[..want.len().min(300)]
            );
        }
    }
}

/// The free parameters `change` of `fe_array_check.c` changes, changed the same way.
fn changed_fe(mut p: fe::Params) -> fe::Params {
    p.modals[0].attach[2] = 0.7;
    p.modals[0].damping = 2.0;
    p.plates[0].density = 1.2;
    p
}

/// The Rust side of one case of `fe_array_check.c`, as it prints it.
fn expected_fe(formulation: Formulation, x: &[f64; fe::DIM], f: &[f64; 3]) -> String {
    let params = fe::Params {
        formulation: to_generated!(fe, formulation),
        ..fe::Params::default()
    };
    let model = fe::Model::new(&params).unwrap();
    let other = fe::Model::new(&changed_fe(params)).unwrap();
    let mut values: Vec<f64> = model.rhs(x, f).to_vec();
    values.extend(model.control(x));
    values.extend(model.closed_loop(x));
    values.push(model.lyapunov(x));
    let mut jac = [[0.0; fe::DIM]; fe::DIM];
    model.closed_loop_jacobian(x, &mut jac);
    values.extend(jac.iter().flatten());
    values.extend(other.rhs(x, f));
    values.extend(other.closed_loop(x));
    // The changed parameters do change the model (else the check would not see them).
    assert_ne!(model.closed_loop(x), other.closed_loop(x));
    format!("case{}", bits(&values))
}

#[test]
fn the_c_interface_of_a_model_with_modal_data_gives_the_rust_numbers_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("plates-export-c-modal-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let spec = specs::fe_array();
    let written = xtask::export::export_c(&spec, &dir, "tests/tests/export_c.rs").expect("export");
    for name in ["fe_array.h", "libfe_array.so", "libfe_array.a"] {
        assert!(written.contains(&dir.join(name)), "{name} not written");
    }
    let header = std::fs::read_to_string(dir.join("fe_array.h")).unwrap();
    for text in [
        "#define FE_ARRAY_MODALS 1",
        "fe_array_modal_params modals[FE_ARRAY_MODALS];",
        "plates: panel; modal appendages: mast",
        "modals[0] (mast): structural zeros: attach[0], attach[1]",
        "#define FE_ARRAY_X_QDOT_2_10 39",
    ] {
        assert!(header.contains(text), "the header lacks {text:?}");
    }
    compile_both(&dir, "fe_array_check.c", "fe_array");

    let (input, mut want) = random_cases::<{ fe::DIM }>(2026, expected_fe);
    // The defaults in the order of the C struct.
    let p = fe::Params::default();
    let formulation = match p.formulation {
        fe::Formulation::Paper => 0,
        fe::Formulation::Consistent => 1,
    };
    let mut numbers: Vec<f64> = p.inertia.to_vec();
    numbers.push(p.k);
    numbers.extend(p.alpha);
    for q in &p.plates {
        numbers.extend(q.size);
        numbers.extend(q.offset);
        numbers.extend([q.density, q.stiffness, q.damping]);
    }
    for q in &p.modals {
        numbers.extend(q.attach);
        numbers.push(q.damping);
    }
    want.push(format!("defaults {formulation}{}", bits(&numbers)));
    // The refusals: status of new, model left NULL, status of describe, the Rust message.
    let mut refusal = |what: &str, status: i32, change: &dyn Fn(&mut fe::Params)| {
        let mut p = fe::Params::default();
        change(&mut p);
        let message = fe::Model::new(&p).unwrap_err().to_string();
        want.push(format!("refused {what} {status} 1 {status} {message}"));
    };
    refusal("structural-zero", 4, &|p| p.modals[0].attach[0] = 0.1);
    refusal("negative-damping", 5, &|p| p.modals[0].damping = -1.0);

    run_checks(&dir, &input, &want);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Python wrapper of `fe-array.toml`, checked without building its wheel (which
/// `tests/export/python_check.py --modal` builds and runs): the keyword `modals` with its
/// validation, the signature and the docstrings; the FMU's description of the modal
/// parameters.
#[test]
fn the_python_and_fmu_exports_of_modal_data_declare_the_modal_parameters() {
    let spec = specs::fe_array();
    let wrapper = xtask::export::python::wrapper(&spec, true);
    for text in [
        "\"modals\" => {",
        "appendage_list(&value, \"modals\", \"modal appendage\", model::MODALS)?",
        "\"attach\" => q.attach = three(&v, \"attach\")?,",
        "\"damping\" => q.damping = v.extract()?,",
        "(expected attach, damping)",
        "(expected formulation, inertia, k, alpha, plates, modals)",
        "plates=None, modals=None)",
        "///     modals       a list with one dict per appendage from finite-element modal data,",
        "///         {\"attach\": (0.0, 0.0, 0.6), \"damping\": 1.0}",
        "///       mast: structural zeros (only 0): attach[0], attach[1]",
        "///     mast: 10 modes from fe-array.modal.toml",
    ] {
        assert!(wrapper.contains(text), "the Python wrapper lacks {text:?}");
    }
    let description = xtask::export::fmu::model_description(&spec, "{guid}", "test");
    for text in [
        "name=\"mast.attach.1\" valueReference=\"95\" description=\"interface point r1 of mast \
         (a structural zero of this model: only 0 is accepted)\"",
        "name=\"mast.attach.3\" valueReference=\"97\" description=\"interface point r3 of mast\"",
        "name=\"mast.damping\" valueReference=\"98\" description=\"damping of mast\"",
        "and 1 appendage(s) from finite-element modal data (14 modal coordinates)",
    ] {
        assert!(
            description.contains(text),
            "the FMU's description lacks {text:?}"
        );
    }
}
