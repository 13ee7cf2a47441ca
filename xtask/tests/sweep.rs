//! `cargo xtask sweep` through the binary: the gain study of the paper's spec, the same files
//! for any thread count and for sharded-then-merged runs, and bad arguments refused before
//! anything is written.

mod common;

use common::{repository, xtask};
use std::path::{Path, PathBuf};
use std::process::Output;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("plates-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn run(args: &[&str], out: &Path) -> Output {
    let mut all: Vec<&str> = vec!["sweep"];
    all.extend(args);
    let out_arg = out.display().to_string();
    all.extend(["--out", &out_arg]);
    let o = xtask(&repository(), &all);
    assert!(
        o.status.success(),
        "{all:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// The rows of a sweep.csv: header and cells.
fn table(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// The acceptance case: 200 gains from 0.1 to 20 (log), the slowest decay rate per gain. The
/// best k is the row with the largest decay rate, the record and the summary name it, the
/// plot marks it, and its decay rate is what `analyze` finds at that k.
#[test]
fn the_gain_that_damps_fastest() {
    let dir = scratch("gain");
    let o = run(&["--vary", "k=0.1:20:200:log", "--engine", "interp"], &dir);
    let (header, rows) = table(&dir);
    assert_eq!(header, ["k", "decay_rate", "undamped", "slowest_frequency"]);
    assert_eq!(rows.len(), 200);
    let num = |s: &str| s.parse::<f64>().unwrap();
    let (best_row, best_rate) = rows
        .iter()
        .map(|r| (r, num(&r[1])))
        .fold(None, |acc: Option<(&Vec<String>, f64)>, (r, v)| match acc {
            Some((_, w)) if w >= v => acc,
            _ => Some((r, v)),
        })
        .unwrap();
    let k = num(&best_row[0]);
    assert!(k > 0.1 && k < 20.0, "an interior optimum, found k = {k}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(json["best"]["decay_rate"]["point"]["k"].as_f64(), Some(k));
    assert_eq!(
        json["best"]["decay_rate"]["value"].as_f64(),
        Some(best_rate)
    );
    assert!(
        json["study"]["command"]
            .as_str()
            .unwrap()
            .contains("--vary k=0.1:20:200:log")
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("at k = "), "{stdout}");
    let svg = std::fs::read_to_string(dir.join("decay_rate.svg")).unwrap();
    assert!(svg.contains("optimum"), "the optimum is marked");
    // Plain text with the spec's name, and the metric's unit on its axis.
    assert!(
        svg.contains("decay_rate against k, spec paper"),
        "the title"
    );
    assert!(svg.contains("decay_rate [1/s]"), "the unit");
    assert!(!svg.contains('`'), "no Markdown in figures");
    // A metric that is the same at every point is reported, not plotted.
    let undamped: Vec<&str> = rows.iter().map(|r| r[2].as_str()).collect();
    if undamped.iter().all(|u| *u == undamped[0]) {
        let value = num(undamped[0]);
        assert!(
            stdout.contains(&format!("constant: {value} (not plotted)")),
            "{stdout}"
        );
        assert!(!dir.join("undamped.svg").exists() && !dir.join("undamped.png").exists());
    } else {
        panic!("the paper's spec has its antisymmetric pair undamped at every gain");
    }
    assert!(
        dir.join("slowest_frequency.svg").exists(),
        "a metric that varies is plotted"
    );
    let svg = std::fs::read_to_string(dir.join("slowest_frequency.svg")).unwrap();
    assert!(svg.contains("slowest_frequency [rad/s]"), "the unit");

    let spec = xtask::spec::load_spec(&repository().join("model-spec/paper.toml")).unwrap();
    let a = xtask::analyze::analyze(&spec, spec.formulation, k).unwrap();
    let expected = a.slowest_damped().unwrap().decay_rate();
    assert!(
        (expected - best_rate).abs() <= 1e-12 * expected,
        "{expected} vs {best_rate}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every file a study writes, by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

/// A grid with Monte Carlo samples and simulations: one thread and two give the same files,
/// and three shards (run with different thread counts) merged give the same files as the
/// unsharded run, byte for byte: CSV, JSON and every figure.
#[test]
fn threads_and_shards_change_nothing() {
    let study = [
        "--engine",
        "interp",
        "--vary",
        "k=1:5:3",
        "--samples",
        "4",
        "--seed",
        "11",
        "--perturb",
        "inertia=normal(1, 0.1)",
        "--perturb",
        "plate-*.stiffness=uniform(0.9, 1.1)",
        "--simulate",
        "--t-end",
        "5",
    ];
    fn with<'a>(study: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        study.iter().chain(extra).copied().collect()
    }
    let one = scratch("threads-1");
    let two = scratch("threads-2");
    run(&with(&study, &["--threads", "1"]), &one);
    run(&with(&study, &["--threads", "2"]), &two);
    let reference = files(&one);
    assert!(
        reference
            .iter()
            .any(|(n, _)| n == "settling_time-histogram.png")
    );
    assert_eq!(reference, files(&two), "thread count changed the output");

    let mut shard_dirs = Vec::new();
    for (i, threads) in [(1, "2"), (2, "1"), (3, "2")] {
        let dir = scratch(&format!("shard-{i}"));
        let shard = format!("{i}/3");
        run(
            &with(&study, &["--shard", &shard, "--threads", threads]),
            &dir,
        );
        shard_dirs.push(dir);
    }
    let merged = scratch("merged");
    let mut args: Vec<String> = vec!["sweep".into(), "merge".into()];
    // Given in another order than their numbers.
    for d in shard_dirs.iter().rev() {
        args.push(d.display().to_string());
    }
    args.extend(["--out".into(), merged.display().to_string()]);
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = xtask(&repository(), &refs);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let merged_files = files(&merged);
    assert_eq!(
        reference.iter().map(|f| &f.0).collect::<Vec<_>>(),
        merged_files.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((name, a), (_, b)) in reference.iter().zip(&merged_files) {
        assert!(
            a == b,
            "{name} differs between the unsharded run and the merge"
        );
    }
    // A shard missing is refused.
    let partial = scratch("partial");
    let o = xtask(
        &repository(),
        &[
            "sweep",
            "merge",
            &shard_dirs[0].display().to_string(),
            &shard_dirs[2].display().to_string(),
            "--out",
            &partial.display().to_string(),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(!partial.exists());
    for d in shard_dirs.iter().chain([&one, &two, &merged]) {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Bad arguments: exit status 2, a message that says what is wrong, nothing written.
#[test]
fn bad_arguments_write_nothing() {
    let cases: [(&[&str], &str); 12] = [
        (
            &["--vary", "alpha=1:2:2", "--vary", "alpha.2=5:6:2"],
            "--vary `alpha` and --vary `alpha.2` both set",
        ),
        (
            &[
                "--samples",
                "2",
                "--perturb",
                "plate-*.stiffness=uniform(2, 3)",
                "--perturb",
                "plate-1.stiffness=uniform(3, 4)",
            ],
            "both set stiffness a of plate-1",
        ),
        (
            &["--vary", "k=1:2:100000", "--vary", "alpha=1:2:100000"],
            "split it with --shard I/N (N >= 1000)",
        ),
        (&["--vary", "kk=1:2:3"], "did you mean `k`?"),
        (
            &["--vary", "plate-1.densty=1:2:3"],
            "did you mean `plate-1.density`?",
        ),
        (&["--vary", "k=1:1:5"], "the range is empty"),
        (
            &["--vary", "k=1:2:-3"],
            "the count must be at least 1, found -3",
        ),
        (&["--vary", "k=-1:2:3"], "must be finite and >= 0"),
        (
            &["--samples", "3", "--perturb", "k=gauss(1, 1)"],
            "unknown distribution `gauss`",
        ),
        (
            &["--perturb", "k=normal(1, 0.1)"],
            "--perturb needs --samples N",
        ),
        (&["--vary", "k=1:2:3", "--shard", "0/2"], "1 <= I <= N"),
        (&[], "nothing to vary"),
    ];
    for (args, needle) in cases {
        let dir = scratch("bad");
        let mut all = vec!["sweep"];
        all.extend(args);
        let dir_arg = dir.display().to_string();
        all.extend(["--out", &dir_arg]);
        let o = xtask(&repository(), &all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {needle:?} not in {err}");
        assert!(!dir.exists(), "{args:?} wrote {}", dir.display());
    }
}

/// The generated model (one sweep runner, the parameters set at run time on `Params`) and the
/// evaluator give the same metrics to rounding: the linearisation from the emitted Jacobian
/// and from the evaluator's constants, the simulations from the two right-hand sides. A
/// parameter that is a structural zero of the generated model is refused with that engine.
#[test]
fn generated_and_interpreted_agree() {
    let study = [
        "--vary",
        "k=0.5:8:4:log",
        "--vary",
        "plate-2.size.2=1.5:2.5:3",
        "--simulate",
        "--t-end",
        "10",
    ];
    let (g, i) = (scratch("generated"), scratch("interp"));
    let with = |engine: &'static str| -> Vec<&str> {
        let mut v = study.to_vec();
        v.extend(["--engine", engine]);
        v
    };
    run(&with("generated"), &g);
    run(&with("interp"), &i);
    let ((hg, rg), (hi, ri)) = (table(&g), table(&i));
    assert_eq!(hg, hi);
    assert_eq!(rg.len(), 12);
    for (a, b) in rg.iter().zip(&ri) {
        for (x, y) in a.iter().zip(b) {
            // An undefined metric (no settling by T) is empty in both.
            assert_eq!(x.is_empty(), y.is_empty(), "{a:?} vs {b:?}");
            if x.is_empty() {
                continue;
            }
            let (x, y) = (x.parse::<f64>().unwrap(), y.parse::<f64>().unwrap());
            assert!(
                (x - y).abs() <= 1e-8 * x.abs().max(y.abs()).max(1e-12),
                "{a:?} vs {b:?}"
            );
        }
    }
    // The paper's d1 is 0 in the spec: a structural zero of the generated model, refused
    // before anything runs (the evaluator takes it).
    let refused = scratch("structural");
    let refused_arg = refused.display().to_string();
    let o = xtask(
        &repository(),
        &[
            "sweep",
            "--vary",
            "plate-1.offset.1=0.1:0.2:2",
            "--out",
            &refused_arg,
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("structural zero") && err.contains("--engine interp"),
        "{err}"
    );
    assert!(!refused.exists());
    run(
        &["--vary", "plate-1.offset.1=0.1:0.2:2", "--engine", "interp"],
        &i,
    );
    for d in [g, i] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// A heat map over two parameters: the title names the spec, a colour bar labelled with the
/// metric and its unit stands beside it, and the optimum's ring is drawn.
#[test]
fn the_heat_map_has_a_colour_bar_and_names_the_spec() {
    let dir = scratch("heat");
    run(
        &[
            "--vary",
            "k=0.5:12:6",
            "--vary",
            "alpha=0.5:3:5",
            "--engine",
            "interp",
        ],
        &dir,
    );
    let svg = std::fs::read_to_string(dir.join("decay_rate-heatmap.svg")).unwrap();
    assert!(
        svg.contains("decay_rate over k and alpha, spec paper"),
        "the title"
    );
    assert!(
        !svg.contains("dark "),
        "the range is on the colour bar, not in the title"
    );
    assert!(svg.contains("decay_rate [1/s]"), "the colour bar's label");
    assert!(svg.contains("optimum at ("), "the optimum's legend");
    assert!(svg.contains("r=\"9\""), "the optimum's ring");
    assert!(!svg.contains('`'));
    let _ = std::fs::remove_dir_all(&dir);
}
