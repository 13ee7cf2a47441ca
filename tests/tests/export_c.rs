//! `cargo xtask export --to c` of the paper's spec: the shared and the static library and the
//! C99 header. A C program (`tests/export/paper_check.c`), compiled with
//! `gcc -std=c99 -Wall -Wextra -Werror` against the header and linked once statically and
//! once against the shared library, evaluates 50 random states per formulation through the C
//! interface; every number must equal the Rust model's (`generated::paper`) bit for bit. The
//! error paths (a rejected parameter with its message, an unknown formulation, a NULL model)
//! give their documented statuses.

use generated::paper as m;
use model_spec::Formulation;
use plate_tests::random::{self, Amplitudes, Attitude, ModalRates, Rng};
use plate_tests::{specs, to_generated};
use std::io::Write as _;
use std::path::Path;
use std::process::{Command, Stdio};

const STATES: usize = 50;

fn gcc(dir: &Path, out: &str, link: &[&str]) {
    let status = Command::new("gcc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I"])
        .arg(dir)
        .arg(specs::root().join("tests/export/paper_check.c"))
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
