//! The points of a design study: parameter names, grid axes (`--vary`), Monte Carlo
//! perturbations (`--perturb` with `--samples` and `--seed`), and the slice of one shard.
//!
//! A NAME stands for one or more runtime parameters: a single one (`k`, `alpha.2`,
//! `plate-1.density`), a group (`alpha`, `inertia`, `plate-1.size`, `plate-1.offset`), or a
//! pattern with `*` in the plate's name (`plate-*.stiffness`: every plate). `--vary` sets each
//! parameter of the NAME to the axis value; `--perturb` multiplies each by one factor drawn per
//! point (a relative perturbation). Points are numbered grid point by grid point, the samples
//! of one grid point together, and each point draws its factors from a generator seeded with
//! the seed and the point's number, so a point's values do not depend on threads or shards.

use crate::Failure;
use derive::params::{Param, Requirement};
use model_spec::Spec;

/// One grid axis: `NAME=FROM:TO:COUNT[:log]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The NAME as given.
    pub name: String,
    /// The parameters it sets.
    pub params: Vec<Param>,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values (at least 1).
    pub count: usize,
    /// Logarithmic spacing.
    pub log: bool,
}

impl Axis {
    /// Value `i` of the axis (`from` and `to` exactly as given at the ends).
    pub fn value(&self, i: usize) -> f64 {
        if i == 0 || self.count == 1 {
            return self.from;
        }
        if i == self.count - 1 {
            return self.to;
        }
        let t = i as f64 / (self.count - 1) as f64;
        if self.log {
            (self.from.ln() + t * (self.to.ln() - self.from.ln())).exp()
        } else {
            self.from + t * (self.to - self.from)
        }
    }

    /// The axis' values.
    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|i| self.value(i)).collect()
    }
}

/// A distribution of relative factors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution {
    /// `normal(mean, sd)`.
    Normal { mean: f64, sd: f64 },
    /// `uniform(lo, hi)`.
    Uniform { lo: f64, hi: f64 },
}

impl Distribution {
    fn draw(self, rng: &mut seeded::Rng) -> f64 {
        match self {
            Distribution::Normal { mean, sd } => mean + sd * rng.normal(),
            Distribution::Uniform { lo, hi } => rng.uniform(lo, hi),
        }
    }

    /// The spelling of the command line, for the record of the study.
    pub fn spelling(self) -> String {
        match self {
            Distribution::Normal { mean, sd } => format!("normal({mean}, {sd})"),
            Distribution::Uniform { lo, hi } => format!("uniform({lo}, {hi})"),
        }
    }
}

/// One perturbation: `NAME=normal(1, 0.05)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Perturbation {
    /// The NAME as given.
    pub name: String,
    /// The parameters it scales.
    pub params: Vec<Param>,
    /// The factors' distribution.
    pub distribution: Distribution,
}

/// Every point of a study, before sharding.
#[derive(Clone, Debug)]
pub struct Space {
    /// The grid axes, in the order given (the first varies slowest).
    pub axes: Vec<Axis>,
    /// The perturbations, in the order given.
    pub perturbations: Vec<Perturbation>,
    /// Samples per grid point (1 without Monte Carlo).
    pub samples: usize,
    /// Seed of the perturbations.
    pub seed: u64,
}

/// One point: the value of each column (axes, then perturbation factors) and the parameters
/// those values give.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Its number in the whole study.
    pub index: usize,
    /// One value per column.
    pub columns: Vec<f64>,
    /// The parameters changed from the spec's values, in the order applied.
    pub settings: Vec<(Param, f64)>,
}

impl Space {
    /// The column headers: the NAMEs as given, axes first; a perturbation's column holds its
    /// factor, headed `NAME factor` when an axis has the same NAME.
    pub fn columns(&self) -> Vec<String> {
        self.axes
            .iter()
            .map(|a| a.name.clone())
            .chain(self.perturbations.iter().map(|p| {
                if self.axes.iter().any(|a| a.name == p.name) {
                    format!("{} factor", p.name)
                } else {
                    p.name.clone()
                }
            }))
            .collect()
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.checked_len().unwrap_or(usize::MAX)
    }

    /// Number of points, `None` if it overflows.
    pub fn checked_len(&self) -> Option<usize> {
        self.axes
            .iter()
            .try_fold(self.samples, |acc, a| acc.checked_mul(a.count))
    }

    /// Whether the study has no points (never: every axis has a value).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Point `index` of the study, with the spec's values as the base.
    pub fn point(&self, spec: &Spec, index: usize) -> Point {
        let mut grid = index / self.samples;
        let mut at = vec![0; self.axes.len()];
        for (slot, axis) in at.iter_mut().zip(&self.axes).rev() {
            *slot = grid % axis.count;
            grid /= axis.count;
        }
        let mut columns = Vec::new();
        let mut settings = Vec::new();
        for (axis, &i) in self.axes.iter().zip(&at) {
            let v = axis.value(i);
            columns.push(v);
            settings.extend(axis.params.iter().map(|&p| (p, v)));
        }
        let mut rng =
            seeded::Rng::spread(self.seed ^ (index as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
        for p in &self.perturbations {
            let factor = p.distribution.draw(&mut rng);
            columns.push(factor);
            for &param in &p.params {
                // The grid's value if an axis set it, else the spec's.
                let base = settings
                    .iter()
                    .rev()
                    .find(|(q, _)| *q == param)
                    .map_or_else(|| param.value(spec), |&(_, v)| v);
                settings.push((param, base * factor));
            }
        }
        Point {
            index,
            columns,
            settings,
        }
    }
}

/// The runtime parameters a NAME stands for, or an error with the names that can vary
/// (`structural_zeros_fixed`: the study runs on the generated model, where a parameter that is
/// a structural zero cannot vary; see [`offered_names`]).
pub fn resolve(
    spec: &Spec,
    name: &str,
    option: &str,
    structural_zeros_fixed: bool,
) -> Result<Vec<Param>, Failure> {
    let all = Param::all(spec);
    let paths: Vec<(Param, String)> = all.iter().map(|&p| (p, p.path(spec))).collect();
    // A single parameter, or a group: every parameter whose path is NAME followed by `.i`.
    let matching = |pattern: &dyn Fn(&str) -> bool| -> Vec<Param> {
        paths
            .iter()
            .filter(|(_, path)| pattern(path))
            .map(|&(p, _)| p)
            .collect()
    };
    let group = |path: &str, name: &str| {
        path == name
            || path
                .strip_prefix(name)
                .and_then(|rest| rest.strip_prefix('.'))
                .is_some_and(|i| i.parse::<usize>().is_ok())
    };
    let found = if let Some((head, tail)) = name.split_once('*') {
        // `*` stands for the rest of an appendage's name: `plate-*.stiffness` is the stiffness
        // of every plate whose name starts with `plate-`, `boom-*.damping` every boom's damping.
        match tail.strip_prefix('.') {
            Some(param_part) => spec
                .appendages()
                .filter(|a| a.name().starts_with(head))
                .flat_map(|a| {
                    let concrete = format!("{}.{param_part}", a.name());
                    matching(&|path: &str| group(path, &concrete))
                })
                .collect(),
            None => Vec::new(),
        }
    } else {
        matching(&|path: &str| group(path, name))
    };
    if !found.is_empty() {
        return Ok(found);
    }
    let (names, fixed) = offered_names(spec, structural_zeros_fixed);
    let candidates: Vec<&str> = names.iter().map(String::as_str).collect();
    let hint = match model_spec::suggest::closest(name, &candidates) {
        Some(best) => format!("did you mean `{best}`? "),
        None => String::new(),
    };
    let fixed = if fixed.is_empty() {
        String::new()
    } else {
        format!(
            "; fixed in this model, so not offered: {} (the sides of a plate with clamped or \
             free edges are fixed at their spec values{})",
            fixed.join(", "),
            if structural_zeros_fixed {
                ", and a zero offset or damping of the spec is a structural zero of the \
                 generated model"
            } else {
                ""
            }
        )
    };
    Err(Failure::input(format!(
        "{option} {name}: no runtime parameter of spec `{}` is called `{name}`; {hint}\
         the parameters are: {} (a `*` in a plate's name stands for every plate, e.g. \
         `plate-*.stiffness`){fixed}",
        spec.name,
        names.join(", ")
    )))
}

/// The names a study can vary, and those of the parameters it cannot: the sides of plates with
/// clamped or free edges (fixed at their spec values) and, when `structural_zeros_fixed` (the
/// generated engine), the parameters that are structural zeros of the model. A group name
/// (`plate-1.size` for `plate-1.size.1` and `.2`) is offered when every member is.
pub fn offered_names(spec: &Spec, structural_zeros_fixed: bool) -> (Vec<String>, Vec<String>) {
    let variable = |p: Param| {
        let fixed_size = matches!(p.requirement(spec, false), Requirement::SpecValue(_));
        let structural = structural_zeros_fixed && p.zero_is_structural() && p.value(spec) == 0.0;
        !fixed_size && !structural
    };
    let mut names: Vec<String> = Vec::new();
    let mut fixed: Vec<String> = Vec::new();
    let mut groups: Vec<(String, bool)> = Vec::new();
    for p in Param::all(spec) {
        let path = p.path(spec);
        let free = variable(p);
        if free {
            names.push(path.clone());
        } else {
            fixed.push(path.clone());
        }
        if let Some((head, tail)) = path.rsplit_once('.')
            && tail.parse::<usize>().is_ok()
        {
            match groups.iter_mut().find(|(g, _)| g == head) {
                Some((_, all_free)) => *all_free &= free,
                None => groups.push((head.to_string(), free)),
            }
        }
    }
    names.extend(groups.into_iter().filter(|(_, free)| *free).map(|(g, _)| g));
    (names, fixed)
}

/// What a parameter's values must be, for the range checks of `--vary`.
fn check_value(
    spec: &Spec,
    option: &str,
    name: &str,
    params: &[Param],
    v: f64,
) -> Result<(), Failure> {
    for &p in params {
        if !p.requirement(spec, false).admits(v) {
            return Err(Failure::input(format!(
                "{option} {name}: the {} must be {}, and the range reaches {v}",
                p.describe(spec),
                p.requirement(spec, false).phrase()
            )));
        }
    }
    Ok(())
}

/// Parses `NAME=FROM:TO:COUNT[:log]` (`structural_zeros_fixed` as for [`resolve`]).
pub fn parse_axis(spec: &Spec, text: &str, structural_zeros_fixed: bool) -> Result<Axis, Failure> {
    let option = "--vary";
    let bad = |why: &str| {
        Failure::input(format!(
            "{option} {text}: {why} (expected NAME=FROM:TO:COUNT or NAME=FROM:TO:COUNT:log, \
             e.g. k=0.1:20:200:log)"
        ))
    };
    let (name, range) = text.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let name = name.trim();
    let parts: Vec<&str> = range.split(':').map(str::trim).collect();
    let (from, to, count, log) = match parts.as_slice() {
        [f, t, c] => (f, t, c, false),
        [f, t, c, "log"] => (f, t, c, true),
        [_, _, _, other] => return Err(bad(&format!("unknown spacing `{other}`"))),
        _ => return Err(bad("wrong number of fields")),
    };
    let number = |s: &str| -> Result<f64, Failure> {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(&format!("`{s}` is not a finite number")))
    };
    let (from, to) = (number(from)?, number(to)?);
    let count: usize = match count.parse::<i64>() {
        Ok(c) if c >= 1 => c as usize,
        Ok(c) => return Err(bad(&format!("the count must be at least 1, found {c}"))),
        Err(_) => return Err(bad(&format!("the count `{count}` is not a whole number"))),
    };
    if count > 1 && from == to {
        return Err(bad(
            "the range is empty (FROM = TO with more than one value)",
        ));
    }
    if log && !(from > 0.0 && to > 0.0) {
        return Err(bad("a log axis needs FROM and TO > 0"));
    }
    let params = resolve(spec, name, option, structural_zeros_fixed)?;
    for v in [from, to] {
        check_value(spec, option, name, &params, v)?;
    }
    Ok(Axis {
        name: name.to_string(),
        params,
        from,
        to,
        count,
        log,
    })
}

/// Parses `NAME=normal(MEAN, SD)` or `NAME=uniform(LO, HI)` (`structural_zeros_fixed` as
/// for [`resolve`]).
pub fn parse_perturbation(
    spec: &Spec,
    text: &str,
    structural_zeros_fixed: bool,
) -> Result<Perturbation, Failure> {
    let option = "--perturb";
    let bad = |why: &str| {
        Failure::input(format!(
            "{option} {text}: {why} (expected NAME=normal(MEAN, SD) or NAME=uniform(LO, HI), \
             relative factors, e.g. 'plate-*.stiffness=normal(1, 0.05)')"
        ))
    };
    let (name, dist) = text.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let name = name.trim();
    let dist = dist.trim();
    let (kind, args) = dist
        .strip_suffix(')')
        .and_then(|d| d.split_once('('))
        .ok_or_else(|| bad("not a distribution"))?;
    let numbers: Vec<f64> = args
        .split(',')
        .map(|a| a.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| bad("the arguments must be finite numbers"))?;
    let distribution = match (kind.trim(), numbers.as_slice()) {
        ("normal", &[mean, sd]) if sd >= 0.0 => Distribution::Normal { mean, sd },
        ("normal", &[_, _]) => return Err(bad("the standard deviation must be >= 0")),
        ("uniform", &[lo, hi]) if lo < hi => Distribution::Uniform { lo, hi },
        ("uniform", &[_, _]) => return Err(bad("uniform(LO, HI) needs LO < HI")),
        ("normal" | "uniform", _) => return Err(bad("expected two arguments")),
        (other, _) => return Err(bad(&format!("unknown distribution `{other}`"))),
    };
    let params = resolve(spec, name, option, structural_zeros_fixed)?;
    Ok(Perturbation {
        name: name.to_string(),
        params,
        distribution,
    })
}

/// Parses `--shard I/N` (1 <= I <= N).
pub fn parse_shard(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("expected I/N with 1 <= I <= N, e.g. 2/4, found `{text}`");
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if i == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

/// The points of shard `i` of `n`: a contiguous slice, so that the shards in order are the
/// whole study in order.
pub fn shard_range(points: usize, (i, n): (usize, usize)) -> std::ops::Range<usize> {
    // In 128 bits: `i * points` may not fit in 64.
    let at = |i: usize| (i as u128 * points as u128 / n as u128) as usize;
    at(i - 1)..at(i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Spec {
        let root = crate::workspace::root();
        crate::spec::load_spec(&root.join(crate::workspace::DEFAULT_SPEC)).unwrap()
    }

    #[test]
    fn names_resolve_to_parameters() {
        let s = paper();
        assert_eq!(resolve(&s, "k", "--vary", true).unwrap(), [Param::Gain]);
        assert_eq!(resolve(&s, "alpha", "--vary", true).unwrap().len(), 3);
        assert_eq!(
            resolve(&s, "alpha.2", "--vary", true).unwrap(),
            [Param::Alpha(1)]
        );
        assert_eq!(
            resolve(&s, "plate-*.stiffness", "--vary", true).unwrap(),
            [Param::Stiffness { plate: 0 }, Param::Stiffness { plate: 1 }]
        );
        assert_eq!(
            resolve(&s, "plate-2.size.1", "--vary", true).unwrap(),
            [Param::Size { plate: 1, axis: 0 }]
        );
        let err = resolve(&s, "plate-1.densty", "--vary", true).unwrap_err();
        assert_eq!(err.status, 2);
        assert!(
            err.message.contains("did you mean `plate-1.density`?"),
            "{}",
            err.message
        );
    }

    #[test]
    fn axes_include_their_ends() {
        let s = paper();
        let a = parse_axis(&s, "k=0.1:20:200:log", true).unwrap();
        let v = a.values();
        assert_eq!((v.len(), v[0], v[199]), (200, 0.1, 20.0));
        assert!(v.windows(2).all(|w| w[1] > w[0]));
        for bad in [
            "k=1:1:3",
            "k=1:2:-3",
            "k=-1:2:3",
            "k=0:2:3:log",
            "kk=1:2:3",
            "k=1:2",
        ] {
            assert_eq!(parse_axis(&s, bad, true).unwrap_err().status, 2, "{bad}");
        }
    }

    #[test]
    fn points_do_not_depend_on_the_order_of_evaluation() {
        let s = paper();
        let space = Space {
            axes: vec![parse_axis(&s, "k=1:5:3", true).unwrap()],
            perturbations: vec![parse_perturbation(&s, "inertia=normal(1, 0.1)", true).unwrap()],
            samples: 4,
            seed: 7,
        };
        assert_eq!(space.len(), 12);
        let forward: Vec<Point> = (0..12).map(|i| space.point(&s, i)).collect();
        let backward: Vec<Point> = (0..12).rev().map(|i| space.point(&s, i)).collect();
        assert!(forward.iter().eq(backward.iter().rev()));
        assert_eq!(forward[5].columns[0], 3.0);
        assert_ne!(forward[4].columns[1], forward[5].columns[1]);
        for bad in [
            "inertia=normal(1, -1)",
            "inertia=uniform(2, 1)",
            "inertia=gauss(1, 1)",
        ] {
            assert_eq!(
                parse_perturbation(&s, bad, true).unwrap_err().status,
                2,
                "{bad}"
            );
        }
        assert_eq!(shard_range(10, (1, 3)), 0..3);
        assert_eq!(shard_range(10, (3, 3)), 6..10);
    }
}
