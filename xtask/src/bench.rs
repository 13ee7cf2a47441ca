//! `cargo xtask bench`: median nanoseconds per call of `closed_loop` for the generated code
//! and for the runtime evaluator (`oracle::Evaluator`), over a list of mode grids.
//!
//! The generated engine runs in a scratch crate per grid ([`crate::scratch`]): the model is
//! emitted for that grid and wrapped in a small runner that times `closed_loop_into`. The
//! evaluator is timed here, in process (the `cargo xtask` alias builds xtask in release).
//! Both use the same timing routine ([`measure`], shared with the runner as source text)
//! on the same state, so their numbers are comparable; both outputs at that state are also
//! compared, so a benchmark of a wrong model does not go unnoticed.
//!
//! Method: calibrate a batch size so that one batch lasts at least [`MIN_BATCH_NS`], run
//! one discarded warm-up batch, then [`BATCHES`] timed batches; report the median of the
//! per-call times of the batches (robust against the other jobs of a busy machine).
//!
//! The evaluator runs at every requested grid, 20x20 included: its set-up (quadrature) takes
//! well under a second there and its timing about one second, far below the 10 s budget.
//! `--generated-only` skips it.

use crate::Failure;
use crate::scratch;
use crate::spec::load_spec;
use crate::workspace;
use derive::modal::Form;
use model_spec::{Formulation, Spec};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Instant;

/// Options of `cargo xtask bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The spec file (TOML); default `model-spec/paper.toml`.
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// `paper` or `consistent`; default the spec's own formulation.
    #[arg(long, value_enum)]
    pub formulation: Option<Formulation>,
    /// Comma-separated mode grids applied to every plate, e.g. `1x1,3x3,10x10`; default
    /// `1x1,3x3,10x10,20x20` for the paper's spec, and a spec given by `--spec` as it is written.
    #[arg(long, value_delimiter = ',', value_parser = model_spec::parse_modes)]
    pub modes: Option<Vec<[u32; 2]>>,
    /// Print `{"results": [...]}` instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Time only the generated code (skip the evaluator).
    #[arg(long)]
    pub generated_only: bool,
    /// Build the generated code with `-C target-cpu=native`, the counterpart of gcc's
    /// `-march=native` in the CasADi comparison (same as `--target-cpu native`).
    #[arg(long, conflicts_with = "target_cpu")]
    pub native: bool,
    /// Build the generated code with `-C target-cpu=CPU`, e.g. `x86-64-v3` (AVX2 and FMA;
    /// Rust does not contract `a * b + c` into FMAs, so results stay bit-identical).
    #[arg(long)]
    pub target_cpu: Option<String>,
    /// Which form of the emitted code to time: `straight`, `tables`, `both`, or `auto` (the
    /// one `cargo xtask gen` picks for the grid).
    #[arg(long, default_value = "both", value_parser = parse_forms)]
    pub form: Forms,
    /// Skip the compile-time measurement (`rustc -O` on the emitted module alone).
    #[arg(long)]
    pub no_compile_time: bool,
}

/// The forms to time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Forms {
    /// The form the generator picks for the grid.
    Auto,
    /// One form.
    One(Form),
    /// Both forms.
    Both,
}

impl Forms {
    fn for_spec(self, spec: &Spec) -> Vec<Form> {
        match self {
            Forms::Auto => vec![Form::for_modes(spec.modal_count())],
            Forms::One(f) => vec![f],
            Forms::Both => vec![Form::StraightLine, Form::Tables],
        }
    }
}

fn parse_forms(text: &str) -> Result<Forms, String> {
    match text {
        "auto" => Ok(Forms::Auto),
        "both" => Ok(Forms::Both),
        other => Form::parse(other).map(Forms::One).map_err(|_| {
            format!("expected `auto`, `both`, `straight` or `tables`, found `{other}`")
        }),
    }
}

/// Timed batches per engine and grid (odd, so the median is one batch).
const BATCHES: usize = 31;
/// Minimum duration of one batch: well above timer resolution and scheduler noise.
const MIN_BATCH_NS: f64 = 20e6;

/// Defines the timing routine and keeps its source text, so that the scratch runner compiles
/// exactly the code that times the evaluator here.
macro_rules! shared {
    ($($item:item)*) => {
        $($item)*
        /// The source text of [`measure`], pasted into the runner's `main.rs`.
        const MEASURE_SOURCE: &str = stringify!($($item)*);
    };
}

shared! {
    /// Calls `call` in batches: doubles the batch size until one batch lasts `min_batch_ns`,
    /// runs one more batch as warm-up, then `batches` timed ones. Returns the batch size and
    /// the nanoseconds per call of each timed batch.
    pub fn measure<F: FnMut()>(mut call: F, batches: usize, min_batch_ns: f64) -> (u64, Vec<f64>) {
        let mut size: u64 = 1;
        loop {
            let start = std::time::Instant::now();
            for _ in 0..size {
                call();
            }
            let elapsed = start.elapsed().as_nanos() as f64;
            if elapsed >= min_batch_ns {
                break;
            }
            // Aim 20 % past the target from the measured rate, but at most 100x per step.
            let aim = if elapsed > 0.0 { size as f64 * 1.2 * min_batch_ns / elapsed } else { 0.0 };
            size = (aim as u64).clamp(size * 2, size * 100);
        }
        for _ in 0..size {
            call();
        }
        let mut per_call = Vec::with_capacity(batches);
        for _ in 0..batches {
            let start = std::time::Instant::now();
            for _ in 0..size {
                call();
            }
            per_call.push(start.elapsed().as_nanos() as f64 / size as f64);
        }
        (size, per_call)
    }
}

/// The median of a non-empty list.
fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `main.rs` of the scratch runner: reads the state (whitespace-separated numbers) from
/// stdin, the formulation and the batch settings from its arguments, prints one JSON object.
fn runner_main(with_baked: bool) -> String {
    // `Baked` exists in the straight-line form only.
    let (baked_branch, baked_end) = if with_baked {
        (
            r#"if std::env::args().nth(4).as_deref() == Some("baked") {
        measure(
            || {
                model::Baked.closed_loop_into(black_box(&x), &mut dx);
                black_box(&mut dx);
            },
            batches,
            min_batch_ns,
        )
    } else {
        "#,
            "}",
        )
    } else {
        ("", "")
    };
    format!(
        r#"//! Benchmark runner written by `cargo xtask bench`: times `closed_loop_into` of the
//! generated model in `model.rs`. Arguments: formulation, batches, minimum batch length (ns);
//! the state comes on stdin.
// The model module has more API than the runner uses.
#![allow(dead_code, clippy::all)]
mod model;

use core::hint::black_box;
use std::io::Read;

{MEASURE_SOURCE}

fn main() {{
    let args: Vec<String> = std::env::args().collect();
    let mut params = model::Params::default();
    params.formulation = match args[1].parse() {{
        Ok(f) => f,
        Err(e) => {{
            eprintln!("{{e}}, found `{{}}`", args[1]);
            std::process::exit(2);
        }}
    }};
    let batches: usize = args[2].parse().expect("batches");
    let min_batch_ns: f64 = args[3].parse().expect("minimum batch length");
    let mut text = String::new();
    std::io::stdin().read_to_string(&mut text).expect("state on stdin");
    let values: Vec<f64> = text.split_whitespace().map(|s| s.parse().expect("number")).collect();
    let x: [f64; model::DIM] = values.try_into().expect("state of length DIM");
    let m = model::Model::new(&params).expect("model parameters");
    let mut dx = [0.0; model::DIM];
    // black_box on the input and the output: the call cannot be hoisted out of the loop
    // nor its result discarded.
    // `baked`: the same functions with the spec's default constants as literals.
    let (size, per_call) = {baked_branch}measure(
            || {{
                m.closed_loop_into(black_box(&x), &mut dx);
                black_box(&mut dx);
            }},
            batches,
            min_batch_ns,
        )
    {baked_end};
    let out = m.closed_loop(&x);
    let list = |v: &[f64]| v.iter().map(|a| format!("{{a:e}}")).collect::<Vec<_>>().join(",");
    println!(
        "{{{{\"calls_per_batch\":{{size}},\"per_call_ns\":[{{}}],\"output\":[{{}}]}}}}",
        list(&per_call),
        list(&out)
    );
}}
"#
    )
}

/// A realistic state of dimension `12 + 2 n`: `g~ = R - Id` for a rotation `R` (from a
/// random unit quaternion), `|w| = 1`, deflections of order 1e-2 and their rates of order
/// 1e-1, so no term is zero and none dominates artificially. The same on every run.
pub fn bench_state(n: usize) -> Vec<f64> {
    let mut rng = seeded::Rng::spread(0x5eed_0f91_a7e5);
    let quaternion = [rng.signed(), rng.signed(), rng.signed(), rng.signed()];
    let mut x = Vec::with_capacity(model_spec::StateLayout::with_modal(n).dim);
    x.extend(seeded::attitude_of(seeded::rotation_of_quaternion(
        quaternion,
    )));
    let w = [rng.signed(), rng.signed(), rng.signed()];
    let w_norm = w.iter().map(|v| v * v).sum::<f64>().sqrt();
    x.extend(w.map(|v| v / w_norm));
    x.extend((0..n).map(|_| 1e-2 * rng.signed()));
    x.extend((0..n).map(|_| 1e-1 * rng.signed()));
    x
}

/// The grids of `cargo xtask bench` without `--modes` and `--spec`.
pub const DEFAULT_GRIDS: [[u32; 2]; 4] = [[1, 1], [3, 3], [10, 10], [20, 20]];

/// One measurement.
struct Record {
    /// The size measured: the grid applied to every plate (`3x3`), or `spec` for the spec as
    /// written.
    size: String,
    /// The form of the generated code (`None` for the evaluator).
    form: Option<Form>,
    /// Seconds of `rustc -O` on the emitted module alone (generated engine only).
    compile_s: Option<f64>,
    engine: &'static str,
    modal: usize,
    ns_per_call: f64,
    calls_per_batch: u64,
    /// Additions + multiplications of the emitted `closed_loop` (generated engine only).
    flops: Option<u64>,
}

/// Seconds that `rustc -O --edition 2024 --crate-type=lib` takes for the emitted module alone,
/// from scratch (a fresh output directory each time).
fn compile_seconds(spec: &Spec, form: Form) -> Result<f64, Failure> {
    let files = derive::generate_as(spec, form, "cargo xtask bench")
        .map_err(|e| Failure::other(format!("emission of `{}` failed: {e}", spec.name)))?;
    let dir = workspace::root()
        .join("target/scratch/compile-time")
        .join(format!("{}-{}", spec.name, form.as_str()));
    let _ = std::fs::remove_dir_all(&dir);
    let source = dir.join("model.rs");
    workspace::write_atomically(&source, &files.module)?;
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let started = Instant::now();
    let status = Command::new(&rustc)
        .args([
            "-O",
            "--edition",
            "2024",
            "--crate-type=lib",
            "--crate-name",
            "model",
        ])
        .arg(&source)
        .arg("--out-dir")
        .arg(&dir)
        .stderr(Stdio::null())
        .status()
        .map_err(|e| Failure::other(format!("cannot run {rustc}: {e}")))?;
    let seconds = started.elapsed().as_secs_f64();
    if !status.success() {
        return Err(Failure::other(format!(
            "rustc failed on the emitted module {}",
            source.display()
        )));
    }
    Ok(seconds)
}

fn grid(modes: [u32; 2]) -> String {
    format!("{}x{}", modes[0], modes[1])
}

/// Largest difference between two outputs, relative to the largest entry.
fn relative_difference(a: &[f64], b: &[f64]) -> f64 {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// Builds and runs the scratch runner of one grid; returns the record and its output.
fn time_generated(
    spec: &Spec,
    form: Form,
    formulation: Formulation,
    state: &[f64],
    rustflags: Option<&str>,
    baked: bool,
    size: &str,
) -> Result<(Record, Vec<f64>), Failure> {
    let started = Instant::now();
    let flops = Some(derive::compile::compile_as(spec, form).closed_loop_flops() as u64);
    let main = runner_main(form == Form::StraightLine);
    let binary = scratch::build(
        spec,
        &scratch::Runner {
            purpose: "bench",
            main: &main,
            dependencies: &[],
            rustflags,
            form: Some(form),
            jacobians: false,
        },
    )?;
    eprintln!(
        "  {size} ({}): generated and built in {:.1} s; timing",
        form.as_str(),
        started.elapsed().as_secs_f64()
    );
    let args = [
        formulation.as_str().to_string(),
        BATCHES.to_string(),
        MIN_BATCH_NS.to_string(),
        if baked { "baked" } else { "model" }.to_string(),
    ];
    let text: String = state.iter().map(|v| format!("{v:e}\n")).collect();
    let child = crate::engine::spawn_with_input(&binary, &args, &text)?;
    let output = child
        .wait_with_output()
        .map_err(|e| Failure::other(format!("runner failed: {e}")))?;
    if !output.status.success() {
        return Err(Failure::other(format!(
            "the benchmark runner {} failed ({}): {}",
            binary.display(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    let parsed: serde_json::Value = serde_json::from_slice(&output.stdout)
        .map_err(|e| Failure::other(format!("unreadable runner output: {e}")))?;
    let numbers = |key: &str| -> Vec<f64> {
        parsed[key]
            .as_array()
            .map(|a| a.iter().filter_map(serde_json::Value::as_f64).collect())
            .unwrap_or_default()
    };
    let per_call = numbers("per_call_ns");
    if per_call.is_empty() {
        return Err(Failure::other("the runner reported no batches"));
    }
    let record = Record {
        size: size.to_string(),
        form: Some(form),
        compile_s: None,
        engine: if baked { "baked" } else { "generated" },
        modal: spec.modal_count(),
        ns_per_call: median(&per_call),
        calls_per_batch: parsed["calls_per_batch"].as_u64().unwrap_or(0),
        flops,
    };
    Ok((record, numbers("output")))
}

/// Times the evaluator in process; returns the record and its output.
fn time_evaluator(
    spec: &Spec,
    formulation: Formulation,
    state: &[f64],
    size: &str,
) -> Result<(Record, Vec<f64>), Failure> {
    use std::hint::black_box;
    let started = Instant::now();
    let evaluator =
        oracle::Evaluator::new(spec, formulation, spec.control.k, spec.control.alpha)
            .map_err(|e| Failure::input(format!("the evaluator refuses `{}`: {e:?}", spec.name)))?;
    let mut out = vec![0.0; state.len()];
    evaluator
        .closed_loop_into(state, &mut out)
        .map_err(|e| Failure::other(format!("evaluator: {e:?}")))?;
    eprintln!(
        "  {size}: evaluator set up in {:.1} s; timing",
        started.elapsed().as_secs_f64()
    );
    let (size, per_call) = measure(
        || {
            // The length was checked above; the result is discarded through black_box.
            let _ = evaluator.closed_loop_into(black_box(state), &mut out);
            black_box(&mut out);
        },
        BATCHES,
        MIN_BATCH_NS,
    );
    let record = Record {
        size: size.to_string(),
        form: None,
        compile_s: None,
        engine: "evaluator",
        modal: spec.modal_count(),
        ns_per_call: median(&per_call),
        calls_per_batch: size,
        flops: None,
    };
    let output = evaluator
        .closed_loop(state)
        .map_err(|e| Failure::other(format!("evaluator: {e:?}")))?;
    Ok((record, output))
}

/// Runs the task.
pub fn run(args: &Args) -> Result<(), Failure> {
    let base = load_spec(&crate::options::spec_path(args.spec.as_deref()))?;
    let formulation = args.formulation.unwrap_or(base.formulation);
    // The sizes to measure: grids applied to every plate, or the spec as written.
    let sizes: Vec<(String, Spec)> = match (&args.modes, &args.spec) {
        (Some(grids), _) => {
            if grids.is_empty() {
                return Err(Failure::input("--modes needs at least one grid"));
            }
            if base.plates.is_empty() {
                return Err(Failure::input(format!(
                    "--modes sets the plates' mode grids, and `{}` has no plate: leave it out to \
                     bench the spec as written",
                    base.name
                )));
            }
            let mut out = Vec::new();
            for &modes in grids {
                out.push((grid(modes), base.with_modes(modes).map_err(Failure::input)?));
            }
            out
        }
        (None, None) => {
            let mut out = Vec::new();
            for modes in DEFAULT_GRIDS {
                out.push((grid(modes), base.with_modes(modes).map_err(Failure::input)?));
            }
            out
        }
        (None, Some(_)) => vec![("spec".to_string(), base.clone())],
    };
    let mut records = Vec::new();
    for (size, spec) in &sizes {
        let (size, spec) = (size.as_str(), spec);
        let state = bench_state(spec.modal_count());
        eprintln!(
            "bench {size} ({} formulation, N = {}, DIM = {})",
            formulation.as_str(),
            spec.modal_count(),
            spec.dim()
        );
        let cpu = if args.native {
            Some("native".to_string())
        } else {
            args.target_cpu.clone()
        };
        let rustflags = cpu.map(|c| format!("-C target-cpu={c}"));
        let rustflags = rustflags.as_deref();
        let mut outputs = Vec::new();
        for form in args.form.for_spec(spec) {
            let compile_s = if args.no_compile_time {
                None
            } else {
                eprintln!("  {size} ({}): rustc -O on the module alone", form.as_str());
                Some(compile_seconds(spec, form)?)
            };
            let (mut generated, gen_out) =
                time_generated(spec, form, formulation, &state, rustflags, false, size)?;
            generated.compile_s = compile_s;
            records.push(generated);
            if form == Form::StraightLine && formulation == spec.formulation {
                // `Baked` holds the spec's default formulation only, in the straight-line form.
                let (baked, baked_out) =
                    time_generated(spec, form, formulation, &state, rustflags, true, size)?;
                if baked_out != gen_out {
                    return Err(Failure::other(format!(
                        "Baked and Model disagree at {size}: not benchmarking a wrong model"
                    )));
                }
                records.push(baked);
            }
            outputs.push((form, gen_out));
        }
        if !args.generated_only {
            let (evaluated, eval_out) = time_evaluator(spec, formulation, &state, size)?;
            for (form, gen_out) in &outputs {
                let diff = relative_difference(&eval_out, gen_out);
                eprintln!(
                    "  {size} ({}): outputs agree to {diff:.1e} (relative)",
                    form.as_str()
                );
                if diff.is_nan() || diff >= 1e-9 {
                    return Err(Failure::other(format!(
                        "generated ({}) and evaluator disagree at {size} by {diff:e}: not benchmarking a wrong model",
                        form.as_str()
                    )));
                }
            }
            records.push(evaluated);
        }
    }
    if args.json {
        crate::terminal::print(&format!("{}\n", json(&records)))?;
    } else {
        crate::terminal::print(&table(&records, formulation, &base.name))?;
    }
    Ok(())
}

fn json(records: &[Record]) -> String {
    let results: Vec<serde_json::Value> = records
        .iter()
        .map(|r| {
            let mut v = serde_json::json!({
                "modes": r.size,
                "engine": r.engine,
                "ns_per_call": r.ns_per_call,
                "modal_coordinates": r.modal,
                "calls_per_batch": r.calls_per_batch,
            });
            if let Some(f) = r.flops {
                v["adds_plus_muls"] = f.into();
            }
            if let Some(f) = r.form {
                v["form"] = f.as_str().into();
            }
            if let Some(c) = r.compile_s {
                v["compile_s"] = c.into();
            }
            v
        })
        .collect();
    serde_json::json!({ "results": results }).to_string()
}

fn table(records: &[Record], formulation: Formulation, name: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "closed_loop of `{name}` ({} formulation), median of {BATCHES} batches of >= {} ms",
        formulation.as_str(),
        MIN_BATCH_NS / 1e6
    );
    let _ = writeln!(
        s,
        "{:>7} {:>5} {:>9} {:>10} {:>14} {:>10} {:>14} {:>9} {:>10} {:>9} {:>9}",
        "modes",
        "N",
        "form",
        "compile s",
        "generated ns",
        "baked ns",
        "evaluator ns",
        "eval/gen",
        "gen ns/N",
        "flops",
        "flops/ns"
    );
    let cell = |v: Option<String>| v.unwrap_or_else(|| "-".into());
    for generated in records.iter().filter(|r| r.engine == "generated") {
        let g = &generated.size;
        let find = |engine: &str| {
            records.iter().find(|r| {
                r.size == *g
                    && r.engine == engine
                    && (engine == "evaluator" || r.form == generated.form)
            })
        };
        let eval_ns = find("evaluator").map(|e| e.ns_per_call);
        let baked_ns = find("baked").map(|b| b.ns_per_call);
        let _ = writeln!(
            s,
            "{:>7} {:>5} {:>9} {:>10} {:>14.1} {:>10} {:>14} {:>9} {:>10.2} {:>9} {:>9}",
            g,
            generated.modal,
            generated.form.map_or("-", Form::as_str),
            cell(generated.compile_s.map(|c| format!("{c:.2}"))),
            generated.ns_per_call,
            cell(baked_ns.map(|b| format!("{b:.1}"))),
            cell(eval_ns.map(|e| format!("{e:.1}"))),
            cell(eval_ns.map(|e| format!("{:.1}", e / generated.ns_per_call))),
            generated.ns_per_call / generated.modal as f64,
            cell(generated.flops.map(|f| f.to_string())),
            cell(
                generated
                    .flops
                    .map(|f| format!("{:.2}", f as f64 / generated.ns_per_call))
            ),
        );
    }
    s.push_str(
        "compile s = rustc -O --edition 2024 --crate-type=lib on the emitted module alone\n\
         flops = additions + multiplications of one closed_loop call (lowered core + loops)\n\
         baked = `Baked::closed_loop_into`, the spec's default constants as literals\n",
    );
    // Growth between consecutive grids, per form: linear cost in N shows as a time ratio <= N's.
    for form in [Form::StraightLine, Form::Tables] {
        let generated: Vec<&Record> = records
            .iter()
            .filter(|r| r.engine == "generated" && r.form == Some(form))
            .collect();
        for pair in generated.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let _ = writeln!(
                s,
                "{} -> {} ({}): N x{:.1}, generated time x{:.1}",
                a.size,
                b.size,
                form.as_str(),
                b.modal as f64 / a.modal as f64,
                b.ns_per_call / a.ns_per_call
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_is_a_rotation_with_unit_rate() {
        let x = bench_state(3);
        assert_eq!(x.len(), 18);
        // G = g~ + Id is orthogonal: G G^T = Id.
        for i in 0..3 {
            for j in 0..3 {
                let dot: f64 = (0..3)
                    .map(|k| {
                        let g = |r: usize, c: usize| x[3 * r + c] + if r == c { 1.0 } else { 0.0 };
                        g(i, k) * g(j, k)
                    })
                    .sum();
                let expected = if i == j { 1.0 } else { 0.0 };
                assert!((dot - expected).abs() < 1e-14);
            }
        }
        let rate = &x[model_spec::StateLayout::with_modal(3).rate_range()];
        let w = rate.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!((w - 1.0).abs() < 1e-14);
    }

    #[test]
    fn median_and_forms() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(parse_forms("both"), Ok(Forms::Both));
        assert_eq!(parse_forms("tables"), Ok(Forms::One(Form::Tables)));
        assert!(parse_forms("loops").is_err());
    }

    #[test]
    fn runner_source_contains_the_timing_routine() {
        assert!(runner_main(true).contains("fn measure"));
        assert!(runner_main(true).contains("model::Baked"));
        assert!(!runner_main(false).contains("model::Baked"));
    }
}
