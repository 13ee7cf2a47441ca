//! What a new user meets on the command line, through the xtask binary: registering a copied
//! spec, unregistering a model, the `eval` input, a closed stdout, `simulate`'s defaults and
//! names, the one spelling of the formulation, and `view`'s page (refused for a bad spec,
//! deterministic for a good one). Commands that write run in scratch
//! checkouts (see `common`); the others in this repository, which they only read.

mod common;

use common::{checkout, repository, xtask};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn scratch(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("plates-cli-{name}-{}", std::process::id()))
}

/// A fresh `dir` holding `bad.toml`, a spec whose body inertia has two entries (line 4).
fn bad_spec(dir: &Path) -> PathBuf {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    let spec = dir.join("bad.toml");
    std::fs::write(
        &spec,
        "name = \"bad\"\nformulation = \"paper\"\n[body]\ninertia = [1, 1]\n",
    )
    .unwrap();
    spec
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Every file under `dir` with its content, for before/after comparisons.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                out.push((path.clone(), std::fs::read(&path).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// Item 1: a copy of paper.toml that keeps `name = "paper"` is refused with both files named
/// and the remedy, and nothing in `generated/` changes; `--replace` rebinds on purpose.
#[test]
fn gen_refuses_to_rebind_a_registered_name() {
    let dir = scratch("rebind");
    checkout(&dir);
    std::fs::copy(
        dir.join("model-spec/paper.toml"),
        dir.join("model-spec/samename.toml"),
    )
    .unwrap();
    let before = snapshot(&dir.join("generated"));
    let out = xtask(&dir, &["gen", "--spec", "model-spec/samename.toml"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for needle in [
        "model-spec/samename.toml:3:1: error: name:",
        "`paper` is already registered in generated/models.toml for `model-spec/paper.toml`",
        "generated/src/paper.rs",
        "--replace",
    ] {
        assert!(err.contains(needle), "{needle:?} not in {err}");
    }
    assert!(
        before == snapshot(&dir.join("generated")),
        "generated/ changed"
    );

    let out = xtask(
        &dir,
        &["gen", "--spec", "model-spec/samename.toml", "--replace"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let manifest = std::fs::read_to_string(dir.join("generated/models.toml")).unwrap();
    assert!(
        manifest.contains("name = \"paper\"\nspec = \"model-spec/samename.toml\""),
        "{manifest}"
    );
    // Regenerating a model from its own spec needs no --replace.
    let out = xtask(&dir, &["gen", "--spec", "model-spec/three-plates.toml"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Item 2: a model whose spec is gone is reported with the manifest named and the remedy;
/// `gen --remove` unregisters it (module, report, manifest entry, `lib.rs`), after which
/// `gen --check` passes; removing an unknown name is refused with the registered ones listed.
#[test]
fn gen_removes_a_model() {
    let dir = scratch("remove");
    checkout(&dir);
    std::fs::copy(
        dir.join("model-spec/paper.toml"),
        dir.join("model-spec/mine.toml"),
    )
    .unwrap();
    let text = std::fs::read_to_string(dir.join("model-spec/mine.toml"))
        .unwrap()
        .replace("name = \"paper\"", "name = \"mine\"");
    std::fs::write(dir.join("model-spec/mine.toml"), text).unwrap();
    let out = xtask(&dir, &["gen", "--spec", "model-spec/mine.toml"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(dir.join("generated/src/mine.rs").is_file());

    std::fs::rename(
        dir.join("model-spec/mine.toml"),
        dir.join("model-spec/mine.toml.moved"),
    )
    .unwrap();
    let out = xtask(&dir, &["gen", "--check"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for needle in [
        "generated/models.toml: model `mine` is registered with the spec `model-spec/mine.toml`",
        "cargo xtask gen --remove mine",
    ] {
        assert!(err.contains(needle), "{needle:?} not in {err}");
    }

    let out = xtask(&dir, &["gen", "--remove", "mine"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!dir.join("generated/src/mine.rs").exists());
    assert!(!dir.join("generated/reports/mine.md").exists());
    let manifest = std::fs::read_to_string(dir.join("generated/models.toml")).unwrap();
    let lib = std::fs::read_to_string(dir.join("generated/src/lib.rs")).unwrap();
    assert!(!manifest.contains("mine"), "{manifest}");
    assert!(!lib.contains("mine"), "{lib}");
    // Back to the repository's committed state.
    for file in ["generated/models.toml", "generated/src/lib.rs"] {
        assert_eq!(
            std::fs::read(dir.join(file)).unwrap(),
            std::fs::read(repository().join(file)).unwrap(),
            "{file}"
        );
    }
    let out = xtask(&dir, &["gen", "--check"]);
    assert!(out.status.success(), "{}", stderr(&out));

    let out = xtask(&dir, &["gen", "--remove", "nosuch"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("no model `nosuch`") && err.contains("paper_3x3"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs the binary in this repository with `input` on stdin.
fn with_stdin(args: &[&str], input: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .current_dir(repository())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("xtask runs");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

/// Item 4: `eval --state` takes a bare array as `simulate --x0` does (then f = 0), gives the
/// same answer as the object form, and `--help` documents both forms and the optional `f`.
#[test]
fn eval_accepts_a_bare_array() {
    let x = "[0,0,0, 0,-1,1, 0,-1,-1, 0.1,0.2,0.3, 0.01,0.02, 0,0]";
    let bare = with_stdin(&["eval", "--state", "-"], x);
    assert!(bare.status.success(), "{}", stderr(&bare));
    let object = with_stdin(
        &["eval", "--state", "-"],
        &format!(r#"{{"x": {x}, "f": [0, 0, 0]}}"#),
    );
    assert!(object.status.success(), "{}", stderr(&object));
    assert_eq!(stdout(&bare), stdout(&object));
    let parsed: serde_json::Value = serde_json::from_str(&stdout(&bare)).unwrap();
    assert_eq!(parsed["dim"], 16);

    let help = xtask(&repository(), &["eval", "--help"]);
    let text = stdout(&help);
    for needle in [
        "bare array",
        "may be left out: f = 0",
        "\"f\": [f1, f2, f3]",
    ] {
        assert!(text.contains(needle), "{needle:?} not in {text}");
    }
}

/// Item 5: a reader that goes away ends every command quietly, as it ends `cat`: killed by
/// SIGPIPE, no panic, nothing on stderr.
#[test]
fn closed_stdout_ends_quietly() {
    let plot = scratch("pipe").with_extension("png");
    let plot_arg = plot.display().to_string();
    let commands: [&[&str]; 4] = [
        &["spec", "model-spec/paper.toml"],
        &["analyze", "--plot", &plot_arg],
        &["analyze", "--json"],
        &["eval", "--state", "-"],
    ];
    for args in commands {
        // The reader is gone before the command starts (closing it after the spawn would race
        // with a fast command that has written everything by then).
        let (reader, writer) = std::io::pipe().expect("a pipe");
        drop(reader);
        let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(args)
            .current_dir(repository())
            .stdin(Stdio::piped())
            .stdout(writer)
            .stderr(Stdio::piped())
            .spawn()
            .expect("xtask runs");
        if let Some(mut input) = child.stdin.take() {
            let _ = input.write_all(b"[0,0,0, 0,-1,1, 0,-1,-1, 0,0,0, 0,0, 0,0]");
        }
        let out = child.wait_with_output().unwrap();
        let err = stderr(&out);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!err.contains("Broken pipe"), "{args:?}: {err}");
        #[cfg(unix)]
        {
            use std::os::unix::process::ExitStatusExt;
            assert_eq!(
                out.status.signal(),
                Some(13),
                "{args:?}: {:?} {err}",
                out.status
            );
        }
    }
    assert!(plot.is_file(), "the plot is written before the report");
    let _ = std::fs::remove_file(&plot);
}

/// Item 7: `simulate` without `--k` runs the spec's k; the CSV columns carry the state names;
/// the norm plot says "Fig. 2" for the paper's case only and names the spec.
#[test]
fn simulate_defaults_and_names() {
    let run = |spec: &str, out: &Path| {
        let out_arg = out.display().to_string();
        let o = xtask(
            &repository(),
            &[
                "simulate", "--spec", spec, "--engine", "interp", "--t-end", "0.5", "--out",
                &out_arg,
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
    };
    let paper = scratch("sim-paper");
    run("model-spec/paper.toml", &paper);
    let csvs: Vec<String> = std::fs::read_dir(&paper)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".csv"))
        .collect();
    assert_eq!(csvs, ["paper-k5.csv"], "the paper spec's k is 5");
    let csv = std::fs::read_to_string(paper.join("paper-k5.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("t,g11,g12,g13,g21,")
            && header.contains(",w3,q_1_1_1,q_2_1_1,qdot_1_1_1,"),
        "{header}"
    );
    let svg = std::fs::read_to_string(paper.join("norm.svg")).unwrap();
    assert!(
        svg.contains("Fig. 2") && svg.contains("paper"),
        "paper title"
    );

    let three = scratch("sim-three");
    run("model-spec/three-plates.toml", &three);
    let svg = std::fs::read_to_string(three.join("norm.svg")).unwrap();
    assert!(!svg.contains("Fig. 2"), "three_plates is not Fig. 2");
    assert!(svg.contains("three_plates"), "the title names the spec");
    for d in [paper, three] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Item 8: one spelling of the formulation everywhere; an unknown name is refused by every
/// command with exit status 2 and the valid names.
#[test]
fn unknown_formulations_are_refused_everywhere() {
    let commands: [&[&str]; 5] = [
        &["eval", "--formulation", "both", "--state", "-"],
        &["simulate", "--formulation", "paper,both"],
        &["analyze", "--formulation", "Paper"],
        &["bench", "--formulation", "exact", "--modes", "1x1"],
        &["gen", "--check", "--formulation", "paper"],
    ];
    for args in commands {
        let out = xtask(&repository(), args);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        if args[0] != "gen" {
            assert!(
                err.contains("possible values: paper, consistent"),
                "{args:?}: {err}"
            );
        }
    }
}

/// `--modes` is read the same way by every command (as a grid, by clap), and a bad grid is
/// refused with exit status 2 and the reason.
#[test]
fn every_command_reads_modes_alike() {
    let commands: [&[&str]; 5] = [
        &["eval", "--modes", "0x3", "--state", "-"],
        &["simulate", "--modes", "0x3"],
        &["analyze", "--modes", "0x3"],
        &["bench", "--modes", "0x3"],
        &["gen", "--modes", "0x3"],
    ];
    for args in commands {
        let out = xtask(&repository(), args);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("mode counts must be between 1 and 32"),
            "{args:?}: {err}"
        );
    }
}

/// `export` of a malformed spec: the usual located error, exit 2, nothing in `--out`.
#[test]
fn export_of_a_bad_spec_writes_nothing() {
    let dir = scratch("export-bad");
    let spec = bad_spec(&dir);
    let out = dir.join("out");
    let o = xtask(
        &repository(),
        &[
            "export",
            "--spec",
            spec.to_str().unwrap(),
            "--to",
            "c",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.toml:4:") && err.contains("inertia"),
        "{err}"
    );
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `spec` shows each plate's edges, Poisson ratio, damping and fixed-body frequencies, and
/// `--modes` cannot stretch a per-mode damping list.
#[test]
fn spec_shows_edges_damping_and_frequencies() {
    let o = xtask(&repository(), &["spec", "model-spec/mixed-spacecraft.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for line in [
        "edges      FCFF (x0 = free, y0 = clamped, x1 = free, y1 = free)",
        "edges      SFSF (x0 = simply-supported, y0 = free, x1 = simply-supported, y1 = free)",
        "poisson    nu = 0.3",
        "damping    zeta = 0.01 (every mode)",
        "damping    zeta_k = 0.02 0.02 0.03 0.03 0.04 0.05",
        "q          X[12..24]  q_1_1 .. q_1_12",
    ] {
        assert!(text.contains(line), "missing `{line}` in\n{text}");
    }
    // The antenna's first mode is sin(pi x1 / l1) times the rigid 1 along x2: a pi^2 / l1^2.
    let a = (70.0f64 * 0.001 / (12.0 * 0.5 * (1.0 - 0.33 * 0.33))).sqrt();
    let first = a * std::f64::consts::PI.powi(2) / 0.64;
    let omega = text
        .lines()
        .filter(|l| l.trim_start().starts_with("omega"))
        .nth(1)
        .expect("the antenna's frequencies");
    let value: f64 = omega.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!((value - first).abs() < 1e-9 * first, "{omega} vs {first}");

    let o = xtask(
        &repository(),
        &[
            "analyze",
            "--spec",
            "model-spec/mixed-spacecraft.toml",
            "--modes",
            "4x4",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains(
            "plate `antenna` has one damping ratio per mode (6 of them, for its 3x2 grid)"
        ),
        "{}",
        stderr(&o)
    );
}

/// `cargo xtask --help` lists every command with one line each, and describes `export` by all
/// three of its targets.
#[test]
fn help_lists_every_command() {
    let out = xtask(&repository(), &["--help"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    let commands: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    for command in [
        "spec", "gen", "eval", "simulate", "analyze", "sweep", "export", "view", "bench", "help",
    ] {
        assert!(
            commands.contains(&command),
            "{command:?} not listed in\n{text}"
        );
    }
    // One line each: every line of the list starts with a command name.
    let listed = text
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .count();
    assert_eq!(listed, commands.len(), "{text}");
    let export = text
        .lines()
        .find(|l| l.trim_start().starts_with("export "))
        .unwrap();
    for target in ["C library", "FMU", "Python"] {
        assert!(export.contains(target), "{export}");
    }
    assert!(
        !text.contains("spec, gen, eval, simulate, analyze, bench"),
        "{text}"
    );
}

/// `spec` takes the file positionally or as `--spec`, as the other commands do, and defaults
/// to the paper's spec.
#[test]
fn spec_takes_the_file_either_way_and_defaults_to_the_paper() {
    let positional = xtask(&repository(), &["spec", "model-spec/three-plates.toml"]);
    assert!(positional.status.success(), "{}", stderr(&positional));
    let flag = xtask(
        &repository(),
        &["spec", "--spec", "model-spec/three-plates.toml"],
    );
    assert!(flag.status.success(), "{}", stderr(&flag));
    assert_eq!(stdout(&positional), stdout(&flag));
    assert!(
        stdout(&flag).starts_with("spec `three_plates`"),
        "{}",
        stdout(&flag)
    );

    let default = xtask(&repository(), &["spec"]);
    assert!(default.status.success(), "{}", stderr(&default));
    let paper = xtask(&repository(), &["spec", "model-spec/paper.toml"]);
    assert_eq!(stdout(&default), stdout(&paper));

    let both = xtask(
        &repository(),
        &[
            "spec",
            "model-spec/paper.toml",
            "--spec",
            "model-spec/paper.toml",
        ],
    );
    assert_eq!(both.status.code(), Some(2), "{}", stderr(&both));
}

/// A spec file that is not there: no `line:column`, the system's reason, exit status 2.
#[test]
fn a_missing_spec_is_reported_without_a_position() {
    for args in [
        &["spec", "nothere.toml"][..],
        &["simulate", "--spec", "nothere.toml"],
    ] {
        let out = xtask(&repository(), args);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("nothere.toml: error: cannot read the file: No such file or directory"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("nothere.toml:1:1"), "{args:?}: {err}");
    }
}

/// `simulate` writes into `target/simulate/<model name>/` and says so, so that a second spec
/// does not leave its files beside the first one's; the summary of a short run shows `|X|` at
/// its end; `--alpha` sets the attitude weights as `eval --alpha` does.
#[test]
fn simulate_writes_per_model_shows_the_end_and_takes_alpha() {
    let dir = scratch("sim-dirs");
    checkout(&dir);
    let run = |spec: &str, extra: &[&str]| {
        let mut args = vec![
            "simulate", "--spec", spec, "--engine", "interp", "--t-end", "0.5",
        ];
        args.extend_from_slice(extra);
        let out = xtask(&dir, &args);
        assert!(out.status.success(), "{}", stderr(&out));
        stdout(&out)
    };
    let paper = run("model-spec/paper.toml", &[]);
    let three = run("model-spec/three-plates.toml", &[]);
    let files = |model: &str| -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir.join("target/simulate").join(model))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    assert_eq!(
        files("paper"),
        [
            "lyapunov.png",
            "lyapunov.svg",
            "norm.png",
            "norm.svg",
            "paper-k5.csv"
        ]
    );
    assert_eq!(
        files("three_plates"),
        [
            "consistent-k5.csv",
            "lyapunov.png",
            "lyapunov.svg",
            "norm.png",
            "norm.svg"
        ]
    );
    assert!(
        paper.contains("wrote target/simulate/paper/paper-k5.csv"),
        "{paper}"
    );
    assert!(
        three.contains("wrote target/simulate/three_plates/consistent-k5.csv"),
        "{three}"
    );

    // |X| at t_end = 0.5 in the summary, equal to the CSV's last norm.
    let header = paper
        .lines()
        .find(|l| l.starts_with("formulation"))
        .unwrap();
    assert!(header.contains("|X|(t=0.5)"), "{paper}");
    let row = paper.lines().find(|l| l.starts_with("paper ")).unwrap();
    let shown: f64 = row.split_whitespace().nth(2).unwrap().parse().unwrap();
    let csv = std::fs::read_to_string(dir.join("target/simulate/paper/paper-k5.csv")).unwrap();
    let columns: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let norm = columns.iter().position(|c| *c == "norm").unwrap();
    let lyapunov = columns.iter().position(|c| *c == "lyapunov").unwrap();
    let last: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .nth(norm)
        .unwrap()
        .parse()
        .unwrap();
    assert!((shown - last).abs() <= 5e-5 * last, "{shown} vs {last}");

    // --alpha reaches the closed loop: V(X(0)) of the run is eval's V at X(0) with the same
    // weights, and differs from the spec's weights.
    let out = dir.join("alpha");
    run(
        "model-spec/paper.toml",
        &["--alpha", "1,2,3", "--out", out.to_str().unwrap()],
    );
    let csv = std::fs::read_to_string(out.join("paper-k5.csv")).unwrap();
    let first = csv.lines().nth(1).unwrap();
    let v0: f64 = first.split(',').nth(lyapunov).unwrap().parse().unwrap();
    let x0: Vec<&str> = first.split(',').skip(1).take(16).collect();
    let eval = |alpha: &str| -> f64 {
        let o = with_stdin(
            &["eval", "--alpha", alpha, "--state", "-"],
            &format!("[{}]", x0.join(",")),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        v["lyapunov"].as_f64().unwrap()
    };
    assert_eq!(v0, eval("1,2,3"));
    assert_ne!(v0, eval("1,1,1"));
    let bad = xtask(
        &dir,
        &["simulate", "--engine", "interp", "--alpha", "1,-2,3"],
    );
    assert_eq!(bad.status.code(), Some(2), "{}", stderr(&bad));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `export --python` names the interpreter of a Python wheel: refused with the other targets,
/// and a path that is no Python is refused before anything is built (exit 2, nothing in
/// `--out`).
#[test]
fn export_python_option_is_checked_first() {
    let dir = scratch("export-python-option");
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let o = xtask(
        &repository(),
        &["export", "--to", "c", "--python", "python3", "--out", out],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--python applies only to --to python"),
        "{err}"
    );
    let o = xtask(
        &repository(),
        &[
            "export",
            "--to",
            "python",
            "--python",
            "/nonexistent/bin/python",
            "--out",
            out,
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("cannot build the wheel for /nonexistent/bin/python (--python)")
            && err.contains("cannot be run"),
        "{err}"
    );
    let o = xtask(
        &repository(),
        &[
            "export",
            "--to",
            "python",
            "--python",
            "no-such-python-here",
            "--out",
            out,
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--python no-such-python-here: no such command on the PATH"),
        "{err}"
    );
    assert!(!dir.join("out").exists());
}

/// A build that compiles anything says what it builds and why, and how long it took; a second
/// run of the same model finds it built and says nothing.
#[test]
fn scratch_builds_say_what_they_build() {
    let repo = common::repository();
    let dir = scratch("progress");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let name = format!("progress_{}", std::process::id());
    let text = std::fs::read_to_string(repo.join("model-spec/paper.toml"))
        .unwrap()
        .replace("name = \"paper\"", &format!("name = \"{name}\""));
    let spec = dir.join("spec.toml");
    std::fs::write(&spec, text).unwrap();
    let spec = spec.to_string_lossy().into_owned();
    let eval = || {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args([
                "eval",
                "--spec",
                &spec,
                "--engine",
                "generated",
                "--state",
                "-",
            ])
            .current_dir(&repo)
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        child
            .stdin
            .take()
            .unwrap()
            .write_all(b"[0,0,0, 0,-1,1, 0,-1,-1, 0,0,0, 0,0, 0,0]")
            .unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        stderr(&out)
    };
    let first = eval();
    let what = format!(
        "building `{name}` for eval and simulate (straight-line form, N = 2, without Jacobians) \
         (first build of this model"
    );
    assert!(first.contains(&what), "{first}");
    assert!(first.contains(&format!("built `{name}`")), "{first}");
    let second = eval();
    assert!(!second.contains("building"), "{second}");
    // The model's scratch crate is this test's own.
    for entry in std::fs::read_dir(repo.join("target/scratch")).unwrap() {
        let path = entry.unwrap().path();
        let file = path.file_name().unwrap().to_string_lossy().into_owned();
        if file.contains(&name.replace('_', "-")) {
            let _ = std::fs::remove_dir_all(path);
        }
    }
}

/// `analyze --alpha` sets the attitude weights as `eval` and `simulate` do: without attitude
/// stiffness every axis keeps the eigenvalue 0 (once, with k > 0).
#[test]
fn analyze_takes_alpha() {
    let out = xtask(
        &common::repository(),
        &["analyze", "--alpha", "0,0,0", "--json"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(json["alpha"], serde_json::json!([0.0, 0.0, 0.0]));
    let zeros = json["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["re"] == 0.0 && e["im"] == 0.0)
        .count();
    assert_eq!(zeros, 3);
    let bad = xtask(&common::repository(), &["analyze", "--alpha", "1,2"]);
    assert_eq!(bad.status.code(), Some(2));
}

/// `view` of a bad spec gives the located error, exits with 2 and writes nothing; a good
/// spec's page (with its motion, by the interpreting engine) is one self-contained file under
/// 2 MB that names no network address, and a second run writes the same bytes.
#[test]
fn view_writes_one_deterministic_page_and_nothing_for_a_bad_spec() {
    let dir = scratch("view");
    let spec = bad_spec(&dir);
    let out = dir.join("bad-out");
    let o = xtask(
        &repository(),
        &[
            "view",
            "--spec",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.toml:4:") && err.contains("inertia"),
        "{err}"
    );
    assert!(!out.exists(), "a bad spec wrote {}", out.display());

    let pages: Vec<Vec<u8>> = ["a", "b"]
        .iter()
        .map(|run| {
            let out = dir.join(run);
            let o = xtask(
                &repository(),
                &[
                    "view",
                    "--spec",
                    "model-spec/paper.toml",
                    "--simulate",
                    "--engine",
                    "interp",
                    "--t-end",
                    "5",
                    "--out",
                    out.to_str().unwrap(),
                ],
            );
            assert!(o.status.success(), "{}", stderr(&o));
            assert!(stdout(&o).contains("paper.html"), "{}", stdout(&o));
            std::fs::read(out.join("paper.html")).unwrap()
        })
        .collect();
    assert!(pages[0] == pages[1], "two runs wrote different pages");
    let page = String::from_utf8(pages[0].clone()).unwrap();
    assert!(page.len() < 2 << 20, "{} bytes", page.len());
    for needle in [
        "<script type=\"application/json\" id=\"data\">",
        "\"motion\":{",
        "\"engine\":\"interp\"",
        "plate-2",
    ] {
        assert!(page.contains(needle), "{needle:?} not in the page");
    }
    for network in ["http://", "https://", "<script src", "<link"] {
        assert!(!page.contains(network), "the page refers to {network:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `view --alpha` sets the attitude weights of the page's modes as `analyze --alpha` does.
#[test]
fn view_takes_alpha() {
    let dir = scratch("view-alpha");
    let _ = std::fs::remove_dir_all(&dir);
    let out_dir = dir.to_string_lossy().into_owned();
    let out = xtask(
        &common::repository(),
        &["view", "--alpha", "0.5,1,2", "--out", &out_dir],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let page = std::fs::read_to_string(dir.join("paper.html")).unwrap();
    assert!(page.contains("\"alpha\":[0.5,1.0,2.0]"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `bench` on a spec without plates: `--modes` (which sets the plates' grids) is refused with
/// the reason and exit status 2, instead of a panic.
#[test]
fn bench_refuses_mode_grids_without_plates() {
    let out = xtask(
        &repository(),
        &[
            "bench",
            "--spec",
            "model-spec/boom-array.toml",
            "--modes",
            "2x2",
        ],
    );
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("has no plate"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
