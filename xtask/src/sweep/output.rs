//! What a design study writes: `sweep.csv` (one row per point), `sweep.json` (the study's
//! record, its failures and the best point per metric), the figures, and the summary on
//! stdout; and reading a shard's output back for `cargo xtask sweep merge`.
//!
//! Everything written is a function of the record and the rows alone, so the merge of the
//! shards writes the same bytes as the unsharded run.

use super::metrics::{axis_label, best_is_largest};
use crate::Failure;
use crate::workspace;
use dynamics::plot::study::{
    HeatMap, Histogram, Profile, write_heat_map, write_histogram, write_profile,
};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One grid axis as recorded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisRecord {
    pub name: String,
    pub from: f64,
    pub to: f64,
    pub count: usize,
    pub log: bool,
}

/// The study: what was asked, of which spec. Equal for every shard of one study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Study {
    /// The command line, without the options that do not change the result (`--out`,
    /// `--threads`, `--shard`).
    pub command: String,
    /// The spec's name.
    pub spec: String,
    /// FNV-1a (64 bit) of the spec file's bytes, hex.
    pub spec_hash: String,
    /// The column headers of the varied parameters, as given.
    pub columns: Vec<String>,
    /// The metric names.
    pub metrics: Vec<String>,
    /// The grid axes.
    pub axes: Vec<AxisRecord>,
    /// Monte Carlo samples per grid point (1 without).
    pub samples: usize,
    /// Number of points of the whole study.
    pub points: usize,
}

/// One evaluated point.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The point's number in the study.
    pub index: usize,
    /// The values of the columns.
    pub columns: Vec<f64>,
    /// The metrics (`None`: undefined or failed).
    pub metrics: Vec<Option<f64>>,
    /// Why the point failed, if it did.
    pub failure: Option<String>,
}

/// A point that could not be evaluated, as recorded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct FailureRecord {
    point: usize,
    reason: String,
}

/// The `sweep.json` document.
#[derive(Serialize, Deserialize)]
struct Document {
    study: Study,
    /// `I/N` for a shard's output.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    shard: Option<String>,
    /// The first point of the shard.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    first_point: Option<usize>,
    rows: usize,
    failed: Vec<FailureRecord>,
    best: serde_json::Map<String, serde_json::Value>,
}

/// A number that reads back exactly, short at any magnitude (`0.5`, `1e-7`, `1e300`).
fn number(v: f64) -> String {
    let text = format!("{v:?}");
    // `{:?}` writes integral values as `2.0`; the CSV keeps them as `2`.
    text.strip_suffix(".0").map_or(text.clone(), str::to_string)
}

/// The CSV: the columns, then the metrics; an undefined metric is an empty cell.
pub fn csv(study: &Study, rows: &[Row]) -> String {
    let mut out = study
        .columns
        .iter()
        .chain(&study.metrics)
        .cloned()
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for r in rows {
        let cells: Vec<String> = r
            .columns
            .iter()
            .map(|&v| number(v))
            .chain(r.metrics.iter().map(|m| m.map(number).unwrap_or_default()))
            .collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// The best row per metric that has a best (first of equal ones).
pub fn best(study: &Study, rows: &[Row]) -> Vec<(String, Option<usize>)> {
    study
        .metrics
        .iter()
        .enumerate()
        .filter_map(|(m, name)| {
            let largest = best_is_largest(name)?;
            let mut winner: Option<(usize, f64)> = None;
            for (i, r) in rows.iter().enumerate() {
                let Some(v) = r.metrics[m].filter(|v| v.is_finite()) else {
                    continue;
                };
                let better = match winner {
                    None => true,
                    Some((_, w)) => {
                        if largest {
                            v > w
                        } else {
                            v < w
                        }
                    }
                };
                if better {
                    winner = Some((i, v));
                }
            }
            Some((name.clone(), winner.map(|w| w.0)))
        })
        .collect()
}

fn json(study: &Study, rows: &[Row], shard: Option<((usize, usize), usize)>) -> String {
    let mut best_map = serde_json::Map::new();
    for (metric, row) in best(study, rows) {
        let m = study.metrics.iter().position(|x| *x == metric).unwrap_or(0);
        let value = match row {
            Some(i) => {
                let point: serde_json::Map<String, serde_json::Value> = study
                    .columns
                    .iter()
                    .zip(&rows[i].columns)
                    .map(|(c, &v)| (c.clone(), serde_json::json!(v)))
                    .collect();
                serde_json::json!({"value": rows[i].metrics[m], "point": point, "index": rows[i].index})
            }
            None => serde_json::Value::Null,
        };
        best_map.insert(metric, value);
    }
    let doc = Document {
        study: study.clone(),
        shard: shard.map(|((i, n), _)| format!("{i}/{n}")),
        first_point: shard.map(|(_, first)| first),
        rows: rows.len(),
        failed: rows
            .iter()
            .filter_map(|r| {
                r.failure.as_ref().map(|reason| FailureRecord {
                    point: r.index,
                    reason: reason.clone(),
                })
            })
            .collect(),
        best: best_map,
    };
    let mut text = serde_json::to_string_pretty(&doc).unwrap_or_default();
    text.push('\n');
    text
}

/// Writes `sweep.csv`, `sweep.json` and the figures into `dir`; returns the paths. A shard
/// writes no figures (the merge draws them).
pub fn write(
    dir: &Path,
    study: &Study,
    rows: &[Row],
    shard: Option<((usize, usize), usize)>,
) -> Result<Vec<PathBuf>, Failure> {
    let mut written = Vec::new();
    for (name, text) in [
        ("sweep.csv", csv(study, rows)),
        ("sweep.json", json(study, rows, shard)),
    ] {
        let path = dir.join(name);
        workspace::write_atomically(&path, &text)?;
        written.push(path);
    }
    if shard.is_none() {
        written.extend(figures(dir, study, rows)?);
    }
    Ok(written)
}

/// The one value of a metric that is the same at every point where it is defined (`None` when
/// it varies or is defined nowhere): such a metric is reported as `constant: VALUE` in the
/// summary instead of being plotted, since its figure would show nothing but a flat line or a
/// single colour.
pub fn constant_value(rows: &[Row], m: usize) -> Option<f64> {
    let mut values = rows
        .iter()
        .filter_map(|r| r.metrics[m])
        .filter(|v| v.is_finite());
    let first = values.next()?;
    values.all(|v| v == first).then_some(first)
}

/// The figures: a metric against the one varied parameter (optimum marked), a heat map over
/// two, histograms for Monte Carlo samples; none for a metric that is constant over the study
/// (see [`constant_value`]). Titles name the spec; value axes carry the metric's unit.
fn figures(dir: &Path, study: &Study, rows: &[Row]) -> Result<Vec<PathBuf>, Failure> {
    let plot_err = |e: dynamics::plot::PlotError| Failure::other(e.to_string());
    let mut written = Vec::new();
    let best = best(study, rows);
    let best_row = |metric: &str| best.iter().find(|(m, _)| m == metric).and_then(|b| b.1);
    for (m, metric) in study.metrics.iter().enumerate() {
        let value = |r: &Row| r.metrics[m].unwrap_or(f64::NAN);
        let mut files: Vec<PathBuf> = Vec::new();
        if constant_value(rows, m).is_some() {
            continue;
        }
        if study.samples > 1 {
            let h = Histogram {
                title: format!("{metric}, spec {}", study.spec),
                x_label: axis_label(metric),
                values: rows.iter().map(value).collect(),
                bins: 30,
            };
            for ext in ["svg", "png"] {
                let path = dir.join(format!("{metric}-histogram.{ext}"));
                write_histogram(&h, &path).map_err(plot_err)?;
                files.push(path);
            }
        } else if study.axes.len() == 1 {
            let axis = &study.axes[0];
            let p = Profile {
                title: format!("{metric} against {}, spec {}", axis.name, study.spec),
                x_label: axis.name.clone(),
                y_label: axis_label(metric),
                log_x: axis.log,
                points: rows.iter().map(|r| (r.columns[0], value(r))).collect(),
                best: best_row(metric).map(|i| (rows[i].columns[0], value(&rows[i]))),
            };
            for ext in ["svg", "png"] {
                let path = dir.join(format!("{metric}.{ext}"));
                write_profile(&p, &path).map_err(plot_err)?;
                files.push(path);
            }
        } else if study.axes.len() == 2 && rows.len() == study.points {
            let (a, b) = (&study.axes[0], &study.axes[1]);
            let axis_values = |col: usize, count: usize, stride: usize| -> Vec<f64> {
                (0..count).map(|i| rows[i * stride].columns[col]).collect()
            };
            let h = HeatMap {
                title: format!(
                    "{metric} over {} and {}, spec {}",
                    a.name, b.name, study.spec
                ),
                x_label: a.name.clone(),
                y_label: b.name.clone(),
                value_label: axis_label(metric),
                log_x: a.log,
                log_y: b.log,
                xs: axis_values(0, a.count, b.count),
                ys: axis_values(1, b.count, 1),
                values: rows.iter().map(|r| r.metrics[m]).collect(),
                best: best_row(metric).map(|i| (rows[i].columns[0], rows[i].columns[1])),
            };
            for ext in ["svg", "png"] {
                let path = dir.join(format!("{metric}-heatmap.{ext}"));
                write_heat_map(&h, &path).map_err(plot_err)?;
                files.push(path);
            }
        }
        written.extend(files);
    }
    Ok(written)
}

/// `0.35`, `1.2e-5`: 4 significant digits for the summary table.
fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let rounded: f64 = format!("{v:.3e}").parse().unwrap_or(v);
    if (1e-3..1e5).contains(&rounded.abs()) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

/// The summary printed on stdout: per metric its range and median over the points, and the
/// best point.
pub fn summary(study: &Study, rows: &[Row]) -> String {
    let mut out = String::new();
    let failed = rows.iter().filter(|r| r.failure.is_some()).count();
    let _ = writeln!(
        out,
        "sweep of spec `{}`: {} points ({} failed)",
        study.spec,
        rows.len(),
        failed
    );
    let _ = writeln!(
        out,
        "  {:<18} {:>11} {:>11} {:>11}   best",
        "metric", "min", "median", "max"
    );
    let best = best(study, rows);
    for (m, metric) in study.metrics.iter().enumerate() {
        let mut v: Vec<f64> = rows
            .iter()
            .filter_map(|r| r.metrics[m])
            .filter(|v| v.is_finite())
            .collect();
        v.sort_by(f64::total_cmp);
        let cell = |x: Option<&f64>| x.map_or("-".to_string(), |&x| short(x));
        // A metric that does not vary has no best point, and no figure.
        let best_text = if let Some(c) = constant_value(rows, m) {
            format!("constant: {} (not plotted)", short(c))
        } else {
            match best.iter().find(|(b, _)| b == metric) {
                Some((_, Some(i))) => {
                    let at: Vec<String> = study
                        .columns
                        .iter()
                        .zip(&rows[*i].columns)
                        .map(|(c, &x)| format!("{c} = {}", short(x)))
                        .collect();
                    let value = rows[*i].metrics[m].map_or("-".into(), short);
                    format!(
                        "{value} at {}",
                        if at.is_empty() {
                            "the spec's values".into()
                        } else {
                            at.join(", ")
                        }
                    )
                }
                Some((_, None)) => "none".to_string(),
                None => String::new(),
            }
        };
        let _ = writeln!(
            out,
            "  {:<18} {:>11} {:>11} {:>11}   {best_text}",
            metric,
            cell(v.first()),
            cell(v.get(v.len() / 2)),
            cell(v.last())
        );
    }
    out
}

/// One shard's output as read back: its study, its `(I, N)`, its rows.
pub type Shard = (Study, (usize, usize), Vec<Row>);

/// Reads one shard's output.
pub fn read_shard(dir: &Path) -> Result<Shard, Failure> {
    let json_path = dir.join("sweep.json");
    let text = std::fs::read_to_string(&json_path)
        .map_err(|e| Failure::input(format!("{}: {e}", json_path.display())))?;
    let doc: Document = serde_json::from_str(&text)
        .map_err(|e| Failure::input(format!("{}: not a sweep record: {e}", json_path.display())))?;
    let shard = doc
        .shard
        .as_deref()
        .and_then(|s| super::space::parse_shard(s).ok())
        .ok_or_else(|| {
            Failure::input(format!(
                "{}: not the output of a shard (no \"shard\"; run with --shard I/N)",
                json_path.display()
            ))
        })?;
    let first = doc.first_point.unwrap_or(0);
    let csv_path = dir.join("sweep.csv");
    let csv = std::fs::read_to_string(&csv_path)
        .map_err(|e| Failure::input(format!("{}: {e}", csv_path.display())))?;
    let study = doc.study;
    let width = study.columns.len() + study.metrics.len();
    let mut rows = Vec::new();
    for (line_no, line) in csv.lines().enumerate().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let bad = || {
            Failure::input(format!(
                "{}:{}: malformed row",
                csv_path.display(),
                line_no + 1
            ))
        };
        if cells.len() != width {
            return Err(bad());
        }
        let parse = |c: &str| c.parse::<f64>().map_err(|_| bad());
        let columns: Vec<f64> = cells[..study.columns.len()]
            .iter()
            .map(|c| parse(c))
            .collect::<Result<_, _>>()?;
        let metrics: Vec<Option<f64>> = cells[study.columns.len()..]
            .iter()
            .map(|c| {
                if c.is_empty() {
                    Ok(None)
                } else {
                    parse(c).map(Some)
                }
            })
            .collect::<Result<_, _>>()?;
        let index = first + rows.len();
        let failure = doc
            .failed
            .iter()
            .find(|f| f.point == index)
            .map(|f| f.reason.clone());
        rows.push(Row {
            index,
            columns,
            metrics,
            failure,
        });
    }
    if rows.len() != doc.rows {
        return Err(Failure::input(format!(
            "{}: {} rows, the record says {}",
            csv_path.display(),
            rows.len(),
            doc.rows
        )));
    }
    Ok((study, shard, rows))
}
