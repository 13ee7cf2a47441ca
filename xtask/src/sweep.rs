//! `cargo xtask sweep`: design studies over the runtime parameters of a spec. A grid
//! (`--vary NAME=FROM:TO:COUNT[:log]`, repeatable, the product of the axes), Monte Carlo
//! samples (`--samples N --seed S --perturb 'NAME=normal(1, 0.05)'`, relative factors, N per
//! grid point), or both; per point the metrics of the linearisation and, with `--simulate`,
//! of a closed-loop simulation ([`metrics`]). Every point sets the parameters at run time on the
//! generated model, compiled once into a sweep runner (`--engine generated`, the default), or
//! on the evaluator (`--engine interp`); nothing is regenerated per point.
//!
//! Points run on all cores (rayon) with a progress bar on stderr; the rows come out in the
//! points' order whatever the number of threads, and a point's random factors depend only on
//! the seed and its number ([`space`]). `--shard I/N` evaluates a contiguous slice of the
//! points, and `cargo xtask sweep merge DIR...` joins the shards' outputs into the files the
//! unsharded run writes, byte for byte ([`output`]).

pub mod metrics;
pub mod output;
pub mod space;

use crate::Failure;
use crate::engine::EngineKind;
use crate::options::ModelOptions;
use crate::workspace;
use dynamics::study::Simulation;
use metrics::Settings;
use model_spec::Formulation;
use output::{AxisRecord, Row, Study};
use rayon::prelude::*;
use space::Space;
use std::path::PathBuf;
use std::time::Instant;

/// Default output directory.
pub const DEFAULT_OUT: &str = "target/sweep";
/// The most points one run (or one shard) evaluates: every row is kept in memory until the
/// files are written. Larger studies are split with `--shard`.
pub const MAX_POINTS_PER_RUN: usize = 10_000_000;

/// Options of `cargo xtask sweep`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    /// `merge DIR... [--out DIR]`: join the outputs of the shards of one study.
    #[command(subcommand)]
    pub merge: Option<MergeCommand>,
    /// The study.
    #[command(flatten)]
    pub study: StudyArgs,
}

/// `cargo xtask sweep merge`.
#[derive(Debug, clap::Subcommand)]
pub enum MergeCommand {
    /// Join the outputs of the shards `--shard 1/N` .. `N/N` of one study into the files the
    /// unsharded run writes.
    Merge(MergeArgs),
}

/// Options of `cargo xtask sweep merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The shards' output directories, in any order.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the merged study goes.
    #[arg(long, default_value = DEFAULT_OUT)]
    pub out: PathBuf,
}

/// Options of a study.
#[derive(Clone, Debug, clap::Args)]
pub struct StudyArgs {
    /// `--spec` and `--modes`.
    #[command(flatten)]
    pub model: ModelOptions,
    /// `paper` or `consistent`; default: the spec's.
    #[arg(long, value_enum)]
    pub formulation: Option<Formulation>,
    /// A grid axis `NAME=FROM:TO:COUNT` or `NAME=FROM:TO:COUNT:log` (repeatable: the grid is
    /// the product). NAME: `k`, `alpha`, `alpha.2`, `inertia.1`, `plate-2.size.1`,
    /// `plate-1.offset.2`, `plate-1.density`, `plate-*.stiffness` (every plate), ...
    #[arg(long, value_name = "NAME=FROM:TO:COUNT[:log]")]
    pub vary: Vec<String>,
    /// A relative perturbation `NAME=normal(MEAN, SD)` or `NAME=uniform(LO, HI)`, one factor
    /// per point (repeatable; needs --samples).
    #[arg(long, value_name = "NAME=DIST")]
    pub perturb: Vec<String>,
    /// Monte Carlo samples per grid point.
    #[arg(long)]
    pub samples: Option<usize>,
    /// Seed of the perturbations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also simulate every point from the paper's X(0) (final_norm, settling_time,
    /// peak_lyapunov, peak_torque, peak_deflection).
    #[arg(long)]
    pub simulate: bool,
    /// Final time of --simulate.
    #[arg(long, default_value_t = crate::simulate::DEFAULT_T_END, requires = "simulate")]
    pub t_end: f64,
    /// The integrator of --simulate: `auto` (`condensed` when omega_max * t_end > 1e4 and the
    /// closed loop has the structure it needs, else `dop853`), `condensed`, `dop853`, `dopri5`,
    /// `imex` (experimental).
    #[arg(long, default_value = "auto", value_parser = crate::options::parse_method, requires = "simulate")]
    pub method: dynamics::integrate::Method,
    /// Evaluate only the slice I of N of the points (1 <= I <= N); join with `sweep merge`.
    #[arg(long, value_name = "I/N", value_parser = space::parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Which implementation evaluates the points: the generated model, compiled once into a
    /// sweep runner that sets each point's parameters at run time, or the evaluator.
    #[arg(long, value_enum, default_value_t = EngineKind::Generated)]
    pub engine: EngineKind,
    /// Worker threads (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = DEFAULT_OUT)]
    pub out: PathBuf,
}

/// Runs the task.
pub fn run(args: &Args) -> Result<(), Failure> {
    match &args.merge {
        Some(MergeCommand::Merge(m)) => merge(m),
        None => study(&args.study),
    }
}

/// A study, checked: its points, how they are evaluated, and its record.
pub struct Plan {
    /// The spec with `--modes` applied.
    pub spec: model_spec::Spec,
    /// The points.
    pub space: Space,
    /// How each point is evaluated.
    pub settings: Settings,
    /// The record written with the results.
    pub study: Study,
    /// Which implementation evaluates the points.
    pub engine: EngineKind,
}

/// Checks every option and builds the plan; bad input is exit 2 before anything runs.
pub fn plan(args: &StudyArgs) -> Result<Plan, Failure> {
    let spec = args.model.load()?;
    // On the generated model a structural zero cannot vary: such names are not offered.
    let structural_zeros_fixed = args.engine == EngineKind::Generated;
    let axes = args
        .vary
        .iter()
        .map(|t| space::parse_axis(&spec, t, structural_zeros_fixed))
        .collect::<Result<Vec<_>, _>>()?;
    let perturbations = args
        .perturb
        .iter()
        .map(|t| space::parse_perturbation(&spec, t, structural_zeros_fixed))
        .collect::<Result<Vec<_>, _>>()?;
    let samples = match (args.samples, perturbations.is_empty()) {
        (Some(0), _) => return Err(Failure::input("--samples must be at least 1")),
        (Some(n), false) => n,
        (None, true) => 1,
        (Some(_), true) => return Err(Failure::input("--samples needs at least one --perturb")),
        (None, false) => return Err(Failure::input("--perturb needs --samples N")),
    };
    if axes.is_empty() && perturbations.is_empty() {
        return Err(Failure::input(
            "nothing to vary: give --vary NAME=FROM:TO:COUNT and/or --perturb with --samples",
        ));
    }
    let space = Space {
        axes,
        perturbations,
        samples,
        seed: args.seed,
    };
    let Some(points) = space.checked_len() else {
        return Err(Failure::input(
            "the study has more points than can be counted; use fewer or smaller axes",
        ));
    };
    let per_run = match args.shard {
        Some(shard) => space::shard_range(points, shard).len(),
        None => points,
    };
    if per_run > MAX_POINTS_PER_RUN {
        return Err(Failure::input(format!(
            "the study has {points} points{}, more than the {MAX_POINTS_PER_RUN} one run \
             evaluates: split it with --shard I/N (N >= {}) and join the shards with \
             `cargo xtask sweep merge`",
            if args.shard.is_some() {
                format!(", {per_run} in this shard")
            } else {
                String::new()
            },
            points.div_ceil(MAX_POINTS_PER_RUN)
        )));
    }
    // Two axes, or two perturbations, must not set one parameter: the second would silently
    // override (or compound) the first, and its column would not say so. An axis and a
    // perturbation may: the perturbation scales the grid's value.
    let overlap = |names: Vec<(&String, &Vec<derive::params::Param>)>, option: &str| {
        for (i, (a, pa)) in names.iter().enumerate() {
            for (b, pb) in &names[..i] {
                if let Some(p) = pa.iter().find(|p| pb.contains(p)) {
                    return Err(Failure::input(format!(
                        "{option} `{b}` and {option} `{a}` both set {} (`{}`); give each \
                         parameter once",
                        p.describe(&spec),
                        p.path(&spec)
                    )));
                }
            }
        }
        Ok(())
    };
    overlap(
        space.axes.iter().map(|a| (&a.name, &a.params)).collect(),
        "--vary",
    )?;
    overlap(
        space
            .perturbations
            .iter()
            .map(|p| (&p.name, &p.params))
            .collect(),
        "--perturb",
    )?;
    let columns = space.columns();
    if args.engine == EngineKind::Generated {
        let structural = |params: &[derive::params::Param]| {
            params
                .iter()
                .find(|p| p.zero_is_structural() && p.value(&spec) == 0.0)
                .copied()
        };
        let all = space
            .axes
            .iter()
            .map(|a| &a.params)
            .chain(space.perturbations.iter().map(|p| &p.params));
        for params in all {
            if let Some(p) = structural(params) {
                return Err(Failure::input(format!(
                    "`{}` is zero in the spec, a structural zero of the generated model: it \
                     cannot vary there; use --engine interp, or regenerate from a spec with a \
                     nonzero value",
                    p.path(&spec)
                )));
            }
        }
    }
    if !(args.t_end.is_finite() && args.t_end > 0.0) {
        return Err(Failure::input(format!(
            "--t-end must be positive, found {}",
            args.t_end
        )));
    }
    if args.threads == Some(0) {
        return Err(Failure::input("--threads must be at least 1"));
    }
    let settings = Settings {
        formulation: args.formulation.unwrap_or(spec.formulation),
        simulation: args.simulate.then_some(Simulation {
            t_end: args.t_end,
            dt: crate::simulate::DEFAULT_DT,
            rtol: crate::simulate::DEFAULT_RTOL,
            method: args.method,
        }),
    };
    let spec_path = crate::options::spec_path(args.model.spec.as_deref());
    let bytes = std::fs::read(&spec_path).unwrap_or_default();
    let study = Study {
        command: command_line(args, &spec_path),
        spec: spec.name.clone(),
        spec_hash: workspace::fingerprint(&bytes),
        columns,
        metrics: settings.metrics().iter().map(|m| m.to_string()).collect(),
        axes: space
            .axes
            .iter()
            .map(|a| AxisRecord {
                name: a.name.clone(),
                from: a.from,
                to: a.to,
                count: a.count,
                log: a.log,
            })
            .collect(),
        samples,
        points: space.len(),
    };
    Ok(Plan {
        spec,
        space,
        settings,
        study,
        engine: args.engine,
    })
}

/// The study's command line in a canonical form (the options that change the result, in a
/// fixed order), the same for every shard and for any `--out` or `--threads`.
fn command_line(args: &StudyArgs, spec_path: &std::path::Path) -> String {
    let root = workspace::root();
    let mut parts = vec![
        "cargo xtask sweep".to_string(),
        format!("--spec {}", workspace::relative(&root, spec_path)),
    ];
    if let Some([m, n]) = args.model.modes {
        parts.push(format!("--modes {m}x{n}"));
    }
    if let Some(f) = args.formulation {
        parts.push(format!("--formulation {f}"));
    }
    // The engines agree to rounding, not to the bit: shards must use the same.
    parts.push(format!("--engine {}", args.engine.as_str()));
    parts.extend(args.vary.iter().map(|v| format!("--vary {v}")));
    parts.extend(args.perturb.iter().map(|p| format!("--perturb '{p}'")));
    if let Some(n) = args.samples {
        parts.push(format!("--samples {n} --seed {}", args.seed));
    }
    if args.simulate {
        parts.push(format!("--simulate --t-end {}", args.t_end));
        if args.method != dynamics::integrate::Method::Dop853 {
            parts.push(format!("--method {}", args.method.as_str()));
        }
    }
    parts.join(" ")
}

/// Evaluates the points `range` of the plan on `threads` threads (all cores when `None`), in
/// order; `progress(n)` is told of every `n` finished points. With the generated engine,
/// `runner` is the sweep runner ([`crate::engine::sweep_runner`], built before the timing).
pub fn evaluate(
    plan: &Plan,
    range: std::ops::Range<usize>,
    threads: Option<usize>,
    runner: Option<&std::path::Path>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Row>, Failure> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| Failure::other(format!("cannot start the worker threads: {e}")))?;
    let width = plan.study.metrics.len();
    let row = |index: usize, point: space::Point, result: Result<Vec<Option<f64>>, String>| {
        let (metrics, failure) = match result {
            Ok(m) => (m, None),
            Err(reason) => (vec![None; width], Some(reason)),
        };
        Row {
            index,
            columns: point.columns,
            metrics,
            failure,
        }
    };
    match plan.engine {
        EngineKind::Interp => Ok(pool.install(|| {
            range
                .into_par_iter()
                .map(|index| {
                    let point = plan.space.point(&plan.spec, index);
                    let result = metrics::evaluate(&plan.spec, &point, &plan.settings);
                    progress(1);
                    row(index, point, result)
                })
                .collect()
        })),
        EngineKind::Generated => {
            let built;
            let binary = match runner {
                Some(b) => b,
                None => {
                    built = crate::engine::sweep_runner(&plan.spec)?;
                    built.as_path()
                }
            };
            let all = derive::params::Param::all(&plan.spec);
            // Batches of points, one runner process each: large enough that starting the
            // process does not count, small enough to keep every thread busy to the end.
            let threads = threads.unwrap_or_else(|| pool.current_num_threads()).max(1);
            let batch = (range.len() / (8 * threads)).clamp(1, 256);
            let starts: Vec<usize> = range.clone().step_by(batch).collect();
            let batches: Vec<Result<Vec<Row>, Failure>> = pool.install(|| {
                starts
                    .into_par_iter()
                    .map(|start| {
                        let indices = start..(start + batch).min(range.end);
                        let points: Vec<space::Point> = indices
                            .clone()
                            .map(|i| plan.space.point(&plan.spec, i))
                            .collect();
                        let request = dynamics::study::SweepRequest {
                            formulation: plan.settings.formulation,
                            simulation: plan.settings.simulation,
                            plate_modes: metrics::plate_modes(&plan.spec),
                            points: points
                                .iter()
                                .map(|p| {
                                    p.settings
                                        .iter()
                                        .map(|(param, v)| {
                                            let i = all.iter().position(|q| q == param);
                                            (i.unwrap_or(usize::MAX), *v)
                                        })
                                        .collect()
                                })
                                .collect(),
                        };
                        // The checks the evaluator path makes, with its messages.
                        let checked: Vec<Option<String>> = points
                            .iter()
                            .map(|p| metrics::with_point(&plan.spec, p).err())
                            .collect();
                        let answers = crate::engine::sweep_batch(binary, &request)?;
                        progress(points.len());
                        Ok(indices
                            .zip(points)
                            .zip(answers.into_iter().zip(checked))
                            .map(|((index, point), (answer, check))| {
                                row(index, point, check.map_or(answer, Err))
                            })
                            .collect())
                    })
                    .collect()
            });
            let mut rows = Vec::with_capacity(range.len());
            for b in batches {
                rows.extend(b?);
            }
            Ok(rows)
        }
    }
}

/// A progress bar with ETA on stderr (drawn only on a terminal).
fn progress_bar(len: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{msg} [{bar:40}] {pos}/{len} points, {elapsed} elapsed, ETA {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message("sweep");
    bar
}

fn study(args: &StudyArgs) -> Result<(), Failure> {
    let plan = plan(args)?;
    let range = match args.shard {
        Some(shard) => space::shard_range(plan.space.len(), shard),
        None => 0..plan.space.len(),
    };
    let runner = match plan.engine {
        // The build says what it builds when it compiles anything (crate::build).
        EngineKind::Generated => Some(crate::engine::sweep_runner(&plan.spec)?),
        EngineKind::Interp => None,
    };
    let start = Instant::now();
    let bar = progress_bar(range.len());
    let rows = evaluate(
        &plan,
        range.clone(),
        args.threads,
        runner.as_deref(),
        &|n| bar.inc(n as u64),
    )?;
    bar.finish_and_clear();
    let seconds = start.elapsed().as_secs_f64();
    let written = output::write(
        &args.out,
        &plan.study,
        &rows,
        args.shard.map(|s| (s, range.start)),
    )?;
    let mut text = output::summary(&plan.study, &rows);
    let threads = args.threads.unwrap_or_else(rayon::current_num_threads);
    text.push_str(&format!(
        "\n{} points in {seconds:.3} s on {threads} thread(s){}\n",
        rows.len(),
        match args.shard {
            Some((i, n)) => format!(", shard {i}/{n} (points {}..{})", range.start, range.end),
            None => String::new(),
        }
    ));
    let root = workspace::root();
    for path in written {
        text.push_str(&format!("wrote {}\n", workspace::relative(&root, &path)));
    }
    crate::terminal::print(&text)
}

fn merge(args: &MergeArgs) -> Result<(), Failure> {
    let mut shards = Vec::new();
    for dir in &args.dirs {
        shards.push(output::read_shard(dir)?);
    }
    shards.sort_by_key(|(_, (i, _), _)| *i);
    let (study, (_, n), _) = &shards[0];
    let (study, n) = (study.clone(), *n);
    for (other, (i, m), _) in &shards {
        if *other != study || *m != n {
            return Err(Failure::input(format!(
                "shard {i}/{m} belongs to another study than shard 1/{n} (different command, \
                 spec or shard count)"
            )));
        }
    }
    let numbers: Vec<usize> = shards.iter().map(|(_, (i, _), _)| *i).collect();
    if numbers != (1..=n).collect::<Vec<_>>() {
        return Err(Failure::input(format!(
            "the shards given are {numbers:?}; a study of {n} shards needs each of 1..={n} once"
        )));
    }
    let rows: Vec<Row> = shards.into_iter().flat_map(|(_, _, r)| r).collect();
    if rows.len() != study.points {
        return Err(Failure::input(format!(
            "the shards hold {} points, the study has {}",
            rows.len(),
            study.points
        )));
    }
    let written = output::write(&args.out, &study, &rows, None)?;
    let mut text = output::summary(&study, &rows);
    text.push('\n');
    let root = workspace::root();
    for path in written {
        text.push_str(&format!("wrote {}\n", workspace::relative(&root, &path)));
    }
    crate::terminal::print(&text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    /// The study options on a command line of their own.
    #[derive(Parser)]
    struct Line {
        #[command(flatten)]
        study: StudyArgs,
    }

    fn planned(words: &[&str]) -> Result<Plan, Failure> {
        let line = Line::try_parse_from(std::iter::once("sweep").chain(words.iter().copied()))
            .expect("the options parse");
        plan(&line.study)
    }

    /// Every name the refusal of an unknown name offers is accepted by the plan of a study
    /// on either engine, and the parameters it leaves out are refused: the fixed sides of
    /// plates with clamped or free edges, and on the generated model the structural zeros.
    #[test]
    fn every_offered_name_is_accepted() {
        let root = crate::workspace::root();
        for spec in ["model-spec/mixed-spacecraft.toml", "model-spec/paper.toml"] {
            let spec = root.join(spec);
            let spec_arg = spec.to_str().unwrap();
            let loaded = crate::spec::load_spec(&spec).unwrap();
            for engine in ["generated", "interp"] {
                let refusal = planned(&[
                    "--spec",
                    spec_arg,
                    "--engine",
                    engine,
                    "--vary",
                    "nosuch=1:2:2",
                ])
                .err()
                .expect("an unknown name is refused");
                let (offered, fixed) = space::offered_names(&loaded, engine == "generated");
                assert!(!offered.is_empty());
                for name in &offered {
                    assert!(
                        refusal.message.contains(&format!(" {name},"))
                            || refusal.message.contains(&format!(" {name} (")),
                        "{name} not in {}",
                        refusal.message
                    );
                    let vary = format!("{name}=0.5:1.5:2");
                    if let Err(f) =
                        planned(&["--spec", spec_arg, "--engine", engine, "--vary", &vary])
                    {
                        panic!("{engine}: offered {name} is refused: {}", f.message);
                    }
                }
                for name in &fixed {
                    let value = derive::params::Param::all(&loaded)
                        .into_iter()
                        .find(|p| p.path(&loaded) == *name)
                        .unwrap()
                        .value(&loaded);
                    let vary = format!("{name}={value}:{}:2", value + 0.5);
                    assert!(
                        planned(&["--spec", spec_arg, "--engine", engine, "--vary", &vary])
                            .is_err(),
                        "{engine}: {name} is not offered but accepted"
                    );
                }
            }
        }
        // The clamped array's sides are fixed, the hinged antenna's too, whatever the engine.
        let mixed = crate::spec::load_spec(&root.join("model-spec/mixed-spacecraft.toml")).unwrap();
        let (offered, fixed) = space::offered_names(&mixed, false);
        for name in ["array.size.1", "array.size", "antenna.size.2"] {
            assert!(!offered.iter().any(|n| n == name), "{name} offered");
        }
        assert!(fixed.iter().any(|n| n == "array.size.1"), "{fixed:?}");
        assert!(offered.iter().any(|n| n == "array.offset.3"), "{offered:?}");
        let (offered, _) = space::offered_names(&mixed, true);
        assert!(
            !offered.iter().any(|n| n == "array.offset.3"),
            "{offered:?}"
        );
        assert!(!offered.iter().any(|n| n == "array.offset"), "{offered:?}");
        assert!(offered.iter().any(|n| n == "array.offset.1"), "{offered:?}");
    }
}
