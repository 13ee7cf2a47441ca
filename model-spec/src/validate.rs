//! The spec schema: checks a parsed document key by key and builds a [`Spec`].
//!
//! Rules (see the crate docs and the README's model section):
//! - top level: `name` (`[a-z][a-z0-9_]*`, at most 64 characters, not a Rust keyword),
//!   `formulation` (`paper` or `consistent`), tables `[body]`, `[control]`, zero or more
//!   `[[plate]]` and zero or more `[[beam]]`; nothing else;
//! - `body.inertia`: three finite numbers > 0;
//! - `control.k` and `control.alpha[i]`: finite and >= 0; 0 is a warning;
//! - each plate: a unique non-blank `name`; `size` two numbers > 0; `offset` three finite
//!   numbers; exactly one of `axes` (orthonormal within [`ORTHONORMAL_TOLERANCE`], det = -1
//!   allowed), `orientation` (a preset name) or `axis_angle = { axis, degrees }`;
//!   `density` > 0; either `stiffness` > 0 or all of `youngs_modulus` > 0, `thickness` > 0,
//!   `poisson_ratio` in (-1, 0.5); `modes` two integers in `1..=MAX_MODES_PER_AXIS`;
//!   optional `edges` (`"CFFF"` or a table of the four edges x0, y0, x1, y1; default all
//!   simply supported), which must hold the plate (a clamped edge or two simply supported
//!   ones) and then needs `poisson_ratio` (alone or with the material form); optional
//!   `damping`, one ratio >= 0 or one per retained mode;
//! - each beam: a `name` unique among all appendages (plates and beams share one namespace);
//!   `root` three finite numbers; one orientation form as for plates (`e'_1` along the beam);
//!   `length` > 0; either `mass_per_length` > 0 or both `density` > 0 and `area` > 0; either
//!   `bending_stiffness = [EI_2, EI_3]` > 0 or both `youngs_modulus` > 0 and
//!   `area_moments = [I_2, I_3]` > 0; `modes = [n2, n3]` in `0..=MAX_BEAM_MODES`, not both 0;
//!   optional `tip_mass`, `tip_inertia`, `tip_axial_inertia` >= 0 (default 0); optional
//!   `damping`, one ratio >= 0 or one per mode (`n2 + n3`, plane `e'_2` first).
//!
//! Integers are accepted wherever a number is expected.

use crate::check::{Ctx, Table, Value, index, show};
use crate::geometry::{self, AxesDefect, ORIENTATION_PRESETS, ORTHONORMAL_TOLERANCE};
use crate::location::LineIndex;
use crate::parse::{Diagnostic, Diagnostics, Severity};
use crate::{
    Beam, Body, Control, Damping, EDGE_NAMES, Edge, Formulation, MAX_BEAM_MODES,
    MAX_MODES_PER_AXIS, Modal, Plate, Spec, suggest,
};
use std::ops::Range;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

const TOP_KEYS: [&str; 7] = [
    "name",
    "formulation",
    "body",
    "control",
    "plate",
    "beam",
    "modal",
];
const MODAL_KEYS: [&str; 8] = [
    "name",
    "data",
    "attach",
    "axes",
    "orientation",
    "axis_angle",
    "modes",
    "damping",
];
const BODY_KEYS: [&str; 1] = ["inertia"];
const CONTROL_KEYS: [&str; 2] = ["k", "alpha"];
const PLATE_KEYS: [&str; 14] = [
    "name",
    "size",
    "offset",
    "axes",
    "orientation",
    "axis_angle",
    "density",
    "stiffness",
    "youngs_modulus",
    "thickness",
    "poisson_ratio",
    "modes",
    "edges",
    "damping",
];
const BEAM_KEYS: [&str; 17] = [
    "name",
    "root",
    "axes",
    "orientation",
    "axis_angle",
    "length",
    "mass_per_length",
    "density",
    "area",
    "bending_stiffness",
    "youngs_modulus",
    "area_moments",
    "modes",
    "tip_mass",
    "tip_inertia",
    "tip_axial_inertia",
    "damping",
];
const AXIS_ANGLE_KEYS: [&str; 2] = ["axis", "degrees"];
const ORIENTATION_FORMS: [&str; 3] = ["axes", "orientation", "axis_angle"];
const MATERIAL_KEYS: [&str; 3] = ["youngs_modulus", "thickness", "poisson_ratio"];
/// The largest ratio of the sides of a plate that is not simply supported all round.
pub const MAX_SLENDERNESS: f64 = 20.0;
/// The material keys that conflict with `stiffness` (`poisson_ratio` may accompany it).
const MODULUS_KEYS: [&str; 2] = ["youngs_modulus", "thickness"];

/// The longest model name accepted.
const MAX_NAME_LEN: usize = 64;

/// Words that cannot be Rust identifiers (strict and reserved keywords, lower case).
const RUST_KEYWORDS: [&str; 50] = [
    "abstract", "as", "async", "await", "become", "box", "break", "const", "continue", "crate",
    "do", "dyn", "else", "enum", "extern", "false", "final", "fn", "for", "gen", "if", "impl",
    "in", "let", "loop", "macro", "match", "mod", "move", "mut", "override", "priv", "pub", "ref",
    "return", "self", "static", "struct", "super", "trait", "true", "try", "type", "typeof",
    "unsafe", "unsized", "use", "virtual", "where", "while",
];

/// Where a key that is unknown in one table belongs, for the hint in the message.
fn home(name: &str) -> Option<&'static str> {
    match name {
        "inertia" => Some("`[body]`"),
        "k" | "alpha" => Some("`[control]`"),
        "formulation" => Some("the top level, before any table"),
        "axis" | "degrees" => Some("`axis_angle = { axis = [x, y, z], degrees = ... }`"),
        n if PLATE_KEYS.contains(&n) => Some("a `[[plate]]` table"),
        n if BEAM_KEYS.contains(&n) => Some("a `[[beam]]` table"),
        "data" | "attach" => Some("a `[[modal]]` table"),
        _ => None,
    }
}

/// Validates a parsed document. `lines` indexes the text the document was parsed from.
pub(crate) fn validate(
    file: &str,
    lines: LineIndex<'_>,
    doc: &Spanned<DeTable<'_>>,
    base: Option<&std::path::Path>,
) -> Result<(Spec, Vec<Diagnostic>), Diagnostics> {
    let mut cx = Ctx::new(file, lines);
    cx.base = base.map(std::path::Path::to_path_buf);
    let root = Table {
        map: doc.get_ref(),
        // The document's span may be empty; missing top-level keys point at 1:1.
        span: 0..0,
        path: String::new(),
    };
    let spec = spec(&mut cx, &root);
    let mut diagnostics = std::mem::take(&mut cx.diagnostics);
    diagnostics.sort_by_key(|d| (d.line, d.column));
    let has_errors = diagnostics.iter().any(|d| d.severity == Severity::Error);
    match spec {
        Some(spec) if !has_errors => Ok((spec, diagnostics)),
        _ if has_errors => Err(Diagnostics(diagnostics)),
        // Every `None` above comes with an error; this arm keeps that promise checkable.
        _ => Err(Diagnostics(vec![Diagnostic {
            severity: Severity::Error,
            file: file.to_string(),
            line: 1,
            column: 1,
            key: crate::parse::FILE_KEY.to_string(),
            message: "internal error: the spec was refused without a diagnostic".to_string(),
        }])),
    }
}

fn spec(cx: &mut Ctx<'_>, root: &Table<'_, '_>) -> Option<Spec> {
    cx.unknown_keys(root, &TOP_KEYS, home);
    let name = model_name(cx, root);
    let formulation = formulation(cx, root);
    let body = cx
        .required(
            root,
            "body",
            "a table `[body]` with `inertia = [I1, I2, I3]`",
        )
        .and_then(|v| body(cx, v));
    let control = cx
        .required(
            root,
            "control",
            "a table `[control]` with `k` and `alpha = [a1, a2, a3]`",
        )
        .and_then(|v| control(cx, v));
    // Plates and beams share one namespace; a name seen twice is reported at the later
    // appendage in state order (plates, then beams).
    let mut seen = Vec::new();
    let plates = plates(cx, root, &mut seen);
    let beams = beams(cx, root, &mut seen);
    let modals = modals(cx, root, &mut seen);
    Some(Spec {
        name: name?,
        formulation: formulation?,
        body: body?,
        control: control?,
        plates: plates?,
        beams: beams?,
        modals: modals?,
    })
}

fn modals(cx: &mut Ctx<'_>, root: &Table<'_, '_>, seen: &mut Seen) -> Option<Vec<Modal>> {
    let items = table_array(cx, root, "modal")?;
    let mut out = Vec::with_capacity(items.len().min(1024));
    let mut good = true;
    for (i, item) in items.iter().enumerate() {
        let key = index("modal", i);
        let Some(t) = cx.table(item, &key, "a modal-data table `[[modal]]`") else {
            good = false;
            continue;
        };
        match modal(cx, &t, seen) {
            Some(m) => out.push(m),
            None => good = false,
        }
    }
    good.then_some(out)
}

/// One `[[modal]]` appendage: its data file is read and validated here (its own diagnostics
/// name that file), relative to the spec's directory.
fn modal(cx: &mut Ctx<'_>, t: &Table<'_, '_>, seen: &mut Seen) -> Option<Modal> {
    cx.unknown_keys(t, &MODAL_KEYS, home);
    let name = appendage_name(cx, t, "modal", seen);
    let attach = cx
        .required(
            t,
            "attach",
            "the interface point `[x, y, z]` in body coordinates",
        )
        .and_then(|v| cx.numbers::<3>(v, &t.key("attach"), |_| true, "a finite number"));
    let axes = orientation(cx, t, "modal");
    let data_key = t.key("data");
    let data = cx
        .required(
            t,
            "data",
            "the modal-data file, e.g. `\"array.modal.toml\"`",
        )
        .and_then(|v| {
            let written = cx.string(v, &data_key, "a file name")?.to_string();
            let path = match &cx.base {
                Some(base) => base.join(&written),
                None => std::path::PathBuf::from(&written),
            };
            match crate::modal::load_modal(&path) {
                Ok((data, warnings)) => {
                    cx.diagnostics.extend(warnings);
                    Some((written, data, v.span()))
                }
                Err(e) => {
                    let first = e
                        .errors()
                        .next()
                        .map(|d| {
                            if d.line == 0 {
                                d.message.clone()
                            } else {
                                format!("`{}` (line {}): {}", d.key, d.line, d.message)
                            }
                        })
                        .unwrap_or_default();
                    cx.error(
                        &v.span(),
                        &data_key,
                        format!(
                            "the modal-data file `{}` is refused: {first}",
                            path.display()
                        ),
                    );
                    cx.diagnostics.extend(e.0);
                    None
                }
            }
        });
    let modes = match (t.get("modes"), &data) {
        (None, Some((_, d, _))) => Some(d.modes.len()),
        (None, None) => None,
        (Some(v), Some((_, d, _))) => cx
            .integer_in(
                v,
                &t.key("modes"),
                1,
                d.modes.len() as u32,
                "a mode count of the file",
            )
            .map(|n| n as usize),
        (Some(_), None) => None,
    };
    let damping = match (t.get("damping"), &data, modes) {
        (Some(v), _, _) => cx
            .number_where(v, &t.key("damping"), |x| x >= 0.0, "a damping ratio >= 0")
            .map(Damping::uniform),
        (None, Some((_, d, _)), Some(n)) => Some(Damping::per_mode(
            d.modes[..n]
                .iter()
                .map(|m| m.damping.unwrap_or(0.0))
                .collect(),
        )),
        _ => None,
    };
    let (data_file, data, span) = data?;
    let modes = modes?;
    let fractions = data.effective_mass_fractions(modes);
    let low: Vec<String> = fractions
        .iter()
        .zip(["T1", "T2", "T3", "R1", "R2", "R3"])
        .filter(|(f, _)| f.is_finite() && **f < 0.8)
        .map(|(f, d)| format!("{d} {:.1}%", 100.0 * f))
        .collect();
    if !low.is_empty() {
        cx.warning(
            &span,
            &data_key,
            format!(
                "the {modes} retained modes carry little of the elastic mass (effective-mass                  fractions {}): the coupling C of the model is that of all modes, the modal sum                  only of these",
                low.join(", ")
            ),
        );
    }
    Some(Modal {
        name: name?,
        data_file,
        attach: attach?,
        axes: axes?,
        modes,
        damping: damping?,
        data,
    })
}

fn model_name(cx: &mut Ctx<'_>, root: &Table<'_, '_>) -> Option<String> {
    const WHAT: &str = "a model name like `paper` or `three_plates`";
    let v = cx.required(root, "name", WHAT)?;
    let name = cx.string(v, "name", WHAT)?;
    let lit = cx.literal(v);
    let problem = if name.is_empty() {
        Some("a name must not be empty".to_string())
    } else if name.chars().count() > MAX_NAME_LEN {
        Some(format!("a name may have at most {MAX_NAME_LEN} characters"))
    } else if !name.starts_with(|c: char| c.is_ascii_lowercase()) {
        Some("a name must start with a lower-case letter `a`-`z`".to_string())
    } else if let Some(c) = name
        .chars()
        .find(|&c| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'))
    {
        Some(format!(
            "a name may contain only `a`-`z`, `0`-`9` and `_`, not {}",
            describe_char(c)
        ))
    } else if RUST_KEYWORDS.contains(&name) {
        Some(format!("`{name}` is a Rust keyword"))
    } else {
        None
    };
    match problem {
        Some(why) => {
            cx.error(
                &v.span(),
                "name",
                format!(
                    "expected a Rust-identifier-friendly model name ([a-z][a-z0-9_]*, not a \
                     Rust keyword), found `{lit}`: {why}"
                ),
            );
            None
        }
        None => Some(name.to_string()),
    }
}

fn describe_char(c: char) -> String {
    match c {
        ' ' => "a space".to_string(),
        '`' => "'`'".to_string(),
        c if c.is_control() => format!("the control character U+{:04X}", c as u32),
        c => format!("`{c}`"),
    }
}

fn formulation(cx: &mut Ctx<'_>, root: &Table<'_, '_>) -> Option<Formulation> {
    let names: Vec<&str> = Formulation::ALL.iter().map(|f| f.as_str()).collect();
    let list = names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(" or ");
    let what = format!("the formulation, {list}");
    let v = cx.required(root, "formulation", &what)?;
    let text = cx.string(v, "formulation", &what)?;
    if let Some(f) = Formulation::from_name(text) {
        return Some(f);
    }
    let lit = cx.literal(v);
    let hint = match suggest::closest(text, &names) {
        Some(best) => format!("; did you mean `{best}`?"),
        None => String::new(),
    };
    cx.error(
        &v.span(),
        "formulation",
        format!("unknown formulation `{lit}`: expected one of {list}{hint}"),
    );
    None
}

fn body(cx: &mut Ctx<'_>, v: &Value<'_>) -> Option<Body> {
    let t = cx.table(v, "body", "a table `[body]`")?;
    cx.unknown_keys(&t, &BODY_KEYS, home);
    let v = cx.required(&t, "inertia", "three moments of inertia `[I1, I2, I3]` > 0")?;
    let inertia = cx.numbers::<3>(
        v,
        &t.key("inertia"),
        |x| x > 0.0,
        "a moment of inertia greater than 0",
    )?;
    Some(Body { inertia })
}

fn control(cx: &mut Ctx<'_>, v: &Value<'_>) -> Option<Control> {
    let t = cx.table(v, "control", "a table `[control]`")?;
    cx.unknown_keys(&t, &CONTROL_KEYS, home);
    let k = cx
        .required(&t, "k", "the feedback gain `k` >= 0")
        .and_then(|v| {
            let k = cx.number_where(v, "control.k", |x| x >= 0.0, "a gain `k` >= 0")?;
            if k == 0.0 {
                cx.warning(
                    &v.span(),
                    "control.k",
                    "k = 0 switches the damping off; the paper's feedback needs k > 0",
                );
            }
            Some(k)
        });
    let alpha = cx
        .required(&t, "alpha", "three attitude gains `[a1, a2, a3]` >= 0")
        .and_then(|v| {
            let alpha = cx.numbers::<3>(v, "control.alpha", |x| x >= 0.0, "a gain >= 0")?;
            if let DeValue::Array(items) = v.get_ref() {
                for (i, (item, a)) in items.iter().zip(alpha).enumerate() {
                    if a == 0.0 {
                        cx.warning(
                            &item.span(),
                            &index("control.alpha", i),
                            format!(
                                "alpha_{} = 0 switches the attitude feedback about e{} off; \
                                 the paper needs alpha_i > 0",
                                i + 1,
                                i + 1
                            ),
                        );
                    }
                }
            }
            Some(alpha)
        });
    Some(Control {
        k: k?,
        alpha: alpha?,
    })
}

/// The names of the appendages seen so far: (name, span of its value, the appendage's key
/// such as `plate[1]`).
type Seen = Vec<(String, Range<usize>, String)>;

/// The items of the array of tables `[[kind]]` (none when the key is absent); `None` after an
/// error.
fn table_array<'t, 'i>(
    cx: &mut Ctx<'_>,
    root: &Table<'t, 'i>,
    kind: &str,
) -> Option<&'t [Value<'i>]> {
    let Some(v) = root.get(kind) else {
        return Some(&[]);
    };
    let DeValue::Array(items) = v.get_ref() else {
        let found = cx.found(v);
        cx.error(
            &v.span(),
            kind,
            format!(
                "expected an array of tables `[[{kind}]]` (note the double brackets), found {found}"
            ),
        );
        return None;
    };
    Some(items)
}

fn plates(cx: &mut Ctx<'_>, root: &Table<'_, '_>, seen: &mut Seen) -> Option<Vec<Plate>> {
    let items = table_array(cx, root, "plate")?;
    let mut plates = Vec::with_capacity(items.len().min(1024));
    let mut good = true;
    for (i, item) in items.iter().enumerate() {
        let key = index("plate", i);
        let Some(t) = cx.table(item, &key, "a plate table `[[plate]]`") else {
            good = false;
            continue;
        };
        match plate(cx, &t, seen) {
            Some(p) => plates.push(p),
            None => good = false,
        }
    }
    good.then_some(plates)
}

fn plate(cx: &mut Ctx<'_>, t: &Table<'_, '_>, seen: &mut Seen) -> Option<Plate> {
    cx.unknown_keys(t, &PLATE_KEYS, home);
    let name = appendage_name(cx, t, "plate", seen);
    let size = cx
        .required(t, "size", "the side lengths `[l1, l2]` > 0")
        .and_then(|v| {
            cx.numbers::<2>(
                v,
                &t.key("size"),
                |x| x > 0.0,
                "a side length greater than 0",
            )
        });
    let offset = cx
        .required(t, "offset", "the offset `[d1, d2, d3]` in the plate frame")
        .and_then(|v| cx.numbers::<3>(v, &t.key("offset"), |_| true, "a finite number"));
    let axes = orientation(cx, t, "plate");
    let density = cx
        .required(t, "density", "the area density `rho` > 0")
        .and_then(|v| {
            cx.number_where(
                v,
                &t.key("density"),
                |x| x > 0.0,
                "a density greater than 0",
            )
        });
    let poisson_ratio = t.get("poisson_ratio").map(|v| {
        cx.number_where(
            v,
            &t.key("poisson_ratio"),
            |x| x > -1.0 && x < 0.5,
            "a Poisson ratio with -1 < nu < 0.5",
        )
    });
    let stiffness = stiffness(cx, t, density, poisson_ratio.flatten());
    let modes = cx
        .required(t, "modes", "the mode grid `[m1, m2]`")
        .and_then(|v| modes(cx, t, v));
    // With the material form a missing Poisson ratio is reported there already, and a
    // misspelt one as an unknown key.
    let material_form = MODULUS_KEYS.iter().any(|k| t.get(k).is_some());
    let has_nu = poisson_ratio.is_some() || material_form || cx.was_suggested(t, "poisson_ratio");
    let edges = edges(cx, t, has_nu, size);
    let damping = match (t.get("damping"), modes) {
        (None, _) => Some(Damping::none()),
        (Some(v), modes) => damping(
            cx,
            &t.key("damping"),
            v,
            modes.map(|m| (m[0] as usize * m[1] as usize, "the mode grid".to_string())),
        ),
    };
    let poisson_ratio = match poisson_ratio {
        None => None,
        Some(nu) => Some(nu?),
    };
    Some(Plate {
        name: name?,
        size: size?,
        offset: offset?,
        axes: axes?,
        density: density?,
        stiffness: stiffness?,
        modes: modes?,
        edges: edges?,
        poisson_ratio,
        damping: damping?,
    })
}

/// The edge conditions: `"CFFF"` (x0, y0, x1, y1) or a table with the four edge names. A
/// plate that is not held (no clamped edge and fewer than two simply supported ones) has a
/// rigid motion without stiffness and is refused; so is a plate with an edge that is not
/// simply supported and no `poisson_ratio` (`has_nu`), since nu enters its strain energy.
fn edges(
    cx: &mut Ctx<'_>,
    t: &Table<'_, '_>,
    has_nu: bool,
    size: Option<[f64; 2]>,
) -> Option<[Edge; 4]> {
    let key = t.key("edges");
    let Some(v) = t.get("edges") else {
        return Some([Edge::SimplySupported; 4]);
    };
    const WHAT: &str = "the edge conditions, four letters C, S or F for the edges x0, y0, x1, \
                        y1 (e.g. `\"CFFF\"`), or a table `{ x0 = \"clamped\", y0 = \"free\", \
                        x1 = \"free\", y1 = \"free\" }` of `clamped`, `simply-supported` or `free`";
    // One entry per edge, `None` where an error was reported.
    let parsed: Vec<Option<Edge>> = match v.get_ref() {
        DeValue::String(letters) => {
            let parsed: Vec<Option<Edge>> = letters.chars().map(Edge::from_letter).collect();
            if parsed.len() != 4 || parsed.iter().any(Option::is_none) {
                let lit = cx.literal(v);
                cx.error(&v.span(), &key, format!("expected {WHAT}, found `{lit}`"));
                return None;
            }
            parsed
        }
        DeValue::Table(_) => {
            let table = cx.table(v, &key, WHAT)?;
            cx.unknown_keys(&table, &EDGE_NAMES, |_| None);
            let names: Vec<&str> = [Edge::Clamped, Edge::SimplySupported, Edge::Free]
                .iter()
                .map(|e| e.as_str())
                .collect();
            let expected = "an edge condition, `\"clamped\"`, `\"simply-supported\"` or \
                            `\"free\"`";
            let mut parsed = Vec::with_capacity(4);
            for edge in EDGE_NAMES {
                let e = cx
                    .required(&table, edge, expected)
                    .and_then(|v| cx.string(v, &table.key(edge), expected).map(|s| (v, s)))
                    .and_then(|(v, s)| {
                        Edge::from_name(s).or_else(|| {
                            let lit = cx.literal(v);
                            let letter = (s.chars().count() == 1)
                                .then(|| s.chars().next().and_then(Edge::from_letter))
                                .flatten();
                            let hint = match (letter, suggest::closest(s, &names)) {
                                // The letters belong to the four-letter form.
                                (Some(e), _) => format!("; did you mean `\"{}\"`?", e.as_str()),
                                (None, Some(best)) => format!("; did you mean `\"{best}\"`?"),
                                (None, None) => String::new(),
                            };
                            cx.error(
                                &v.span(),
                                &table.key(edge),
                                format!(
                                    "unknown edge condition `{lit}`: expected {expected}{hint}"
                                ),
                            );
                            None
                        })
                    });
                parsed.push(e);
            }
            parsed
        }
        _ => {
            let found = cx.found(v);
            cx.error(&v.span(), &key, format!("expected {WHAT}, found {found}"));
            return None;
        }
    };
    let edges: [Edge; 4] = parsed
        .into_iter()
        .collect::<Option<Vec<Edge>>>()?
        .try_into()
        .ok()?;
    let letters: String = edges.iter().map(|e| e.letter()).collect();
    let clamped = edges.iter().filter(|e| **e == Edge::Clamped).count();
    let supported = edges
        .iter()
        .filter(|e| **e == Edge::SimplySupported)
        .count();
    if clamped == 0 && supported < 2 {
        cx.error(
            &v.span(),
            &key,
            format!(
                "expected a plate that is held (at least one clamped edge, or at least two simply \
                 supported edges), found edges `{letters}`: such a plate has a rigid-body motion \
                 with zero stiffness"
            ),
        );
        return None;
    }
    // Beyond this the beam functions of the long side are far stiffer than those of the short
    // one, and the plate's slowest modes drown in the rounding of the fastest.
    if let Some([l1, l2]) = size.filter(|_| supported < 4) {
        let slenderness = l1.max(l2) / l1.min(l2);
        if slenderness > MAX_SLENDERNESS {
            let span = t.get("size").map_or(t.span.clone(), |v| v.span());
            cx.error(
                &span,
                &t.key("size"),
                format!(
                    "expected sides within {MAX_SLENDERNESS}:1 of each other for a plate with \
                     edges `{letters}`, found {}:1 (l1 = {}, l2 = {}); its modes come from a \
                     Ritz basis whose slowest modes lose their accuracy to rounding beyond \
                     that: model a slenderer panel as several plates, or as simply supported",
                    show(slenderness),
                    show(l1),
                    show(l2)
                ),
            );
            return None;
        }
    }
    if supported < 4 && !has_nu {
        cx.error(
            &v.span(),
            &t.key("poisson_ratio"),
            format!(
                "missing key `poisson_ratio` in `{}`: the edges `{letters}` are not all simply \
                 supported, and the Poisson ratio nu (-1 < nu < 0.5) enters the strain energy \
                 there",
                t.path
            ),
        );
        return None;
    }
    Some(edges)
}

/// The modal damping ratio: one number >= 0 for every mode of the appendage, or a list with
/// one per retained mode (`modes`, when known, gives the expected length and what it is
/// counted from, e.g. `the mode grid`).
fn damping(
    cx: &mut Ctx<'_>,
    key: &str,
    v: &Value<'_>,
    modes: Option<(usize, String)>,
) -> Option<Damping> {
    const EXPECTED: &str = "a damping ratio >= 0";
    match v.get_ref() {
        DeValue::Array(items) => {
            if let Some((count, of)) = modes.filter(|(c, _)| *c != items.len()) {
                let found = cx.found(v);
                cx.error(
                    &v.span(),
                    key,
                    format!(
                        "expected one damping ratio per retained mode ({count} for {of}), \
                         found {found}"
                    ),
                );
                return None;
            }
            let mut ratios = Vec::with_capacity(items.len());
            for (i, item) in items.iter().enumerate() {
                ratios.push(cx.number_where(item, &index(key, i), |x| x >= 0.0, EXPECTED));
            }
            let ratios: Option<Vec<f64>> = ratios.into_iter().collect();
            Some(Damping::per_mode(ratios?))
        }
        _ => cx
            .number_where(v, key, |x| x >= 0.0, EXPECTED)
            .map(Damping::uniform),
    }
}

/// The name of an appendage (`kind` is `plate` or `beam`), checked against the names of the
/// appendages in `seen` (plates and beams share one namespace), to which it is added.
fn appendage_name(
    cx: &mut Ctx<'_>,
    t: &Table<'_, '_>,
    kind: &str,
    seen: &mut Seen,
) -> Option<String> {
    let what = match kind {
        "beam" => "a beam name like `boom-1`".to_string(),
        _ => format!("a {kind} name like `{kind}-1`"),
    };
    let key = t.key("name");
    let v = cx.required(t, "name", &what)?;
    let name = cx.string(v, &key, &what)?;
    if name.trim().is_empty() {
        let lit = cx.literal(v);
        cx.error(
            &v.span(),
            &key,
            format!("expected a non-empty {kind} name, found `{lit}`"),
        );
        return None;
    }
    if let Some((_, first, other)) = seen.iter().find(|(s, _, _)| s == name) {
        let line = cx.line_of(first.start);
        let lit = cx.literal(v);
        let among = if other.starts_with(&format!("{kind}[")) {
            String::new()
        } else {
            " (plates and beams share one namespace)".to_string()
        };
        cx.error(
            &v.span(),
            &key,
            format!(
                "expected a unique {kind} name{among}, found `{lit}` again: {other} on line \
                 {line} already has this name"
            ),
        );
        return None;
    }
    seen.push((name.to_string(), v.span(), t.path.clone()));
    Some(name.to_string())
}

fn orientation(cx: &mut Ctx<'_>, t: &Table<'_, '_>, kind: &str) -> Option<[[f64; 3]; 3]> {
    let mut given: Vec<(&str, Range<usize>)> = ORIENTATION_FORMS
        .iter()
        .filter_map(|&k| t.key_span(k).map(|s| (k, s)))
        .collect();
    given.sort_by_key(|(_, s)| s.start);
    match given.as_slice() {
        // A misspelt form was reported as an unknown key already.
        [] if ORIENTATION_FORMS.iter().any(|f| cx.was_suggested(t, f)) => None,
        [] => {
            cx.error(
                &t.span,
                &t.path,
                format!(
                    "missing the {kind} orientation: give exactly one of \
                     `axes = [e'1, e'2, e'3]`, `orientation = \"identity\"` / `\"inverted\"`, \
                     or `axis_angle = {{ axis = [x, y, z], degrees = ... }}`"
                ),
            );
            None
        }
        [(form, _)] => {
            let v = t.get(form)?;
            match *form {
                "axes" => axes(cx, &t.key("axes"), v),
                "orientation" => preset(cx, &t.key("orientation"), v),
                _ => axis_angle(cx, &t.key("axis_angle"), v),
            }
        }
        [(first, first_span), rest @ ..] => {
            let line = cx.line_of(first_span.start);
            for (form, span) in rest {
                cx.error(
                    span,
                    &t.key(form),
                    format!(
                        "expected exactly one orientation form (`axes`, `orientation` or \
                         `axis_angle`), found `{form}` as well as `{first}` (line {line})"
                    ),
                );
            }
            None
        }
    }
}

/// What to do about axes that miss the tolerance because they were rounded (`0.7071` for
/// `1/sqrt(2)`): given only when rounding the nearest orthonormal frame to the digits written
/// gives back the axes as written (see [`rounded_from`]).
const AXES_HINT: &str = "; write the axes to full precision (about 16 digits), or give the \
                         rotation as `axis_angle = { axis = [x, y, z], degrees = ... }` instead";

/// The decimals written after the point of a number literal, shifted by its exponent
/// (`0.7071` has 4, `7.071e-1` too, `1.0` has 1, `2` and `1e3` have none); `None` for a
/// literal that is not decimal (`0x1`).
fn written_decimals(literal: &str) -> Option<i32> {
    let text: String = literal.chars().filter(|&c| c != '_').collect();
    let text = text.trim_start_matches(['+', '-']);
    if text.starts_with("0x") || text.starts_with("0o") || text.starts_with("0b") {
        return None;
    }
    let (mantissa, exponent) = match text.split_once(['e', 'E']) {
        Some((m, e)) => (m, e.parse::<i32>().ok()?),
        None => (text, 0),
    };
    let decimals = mantissa.split_once('.').map_or(0, |(_, f)| f.len() as i32);
    Some((decimals - exponent).max(0))
}

/// Whether the axes as written are `frame` rounded to the decimals each entry shows
/// (`decimals`), i.e. the defect is the rounding of an orthonormal frame. Axes written as
/// integers only are meant exactly, so their defect is never rounding.
fn rounded_from(
    axes: &[[f64; 3]; 3],
    decimals: &[[Option<i32>; 3]; 3],
    frame: &[[f64; 3]; 3],
) -> bool {
    let written = decimals.iter().flatten();
    if !written.clone().any(|d| d.is_some_and(|d| d >= 1)) {
        return false;
    }
    axes.iter()
        .flatten()
        .zip(frame.iter().flatten())
        .zip(written)
        .all(|((a, q), d)| match d {
            // Half a unit in the last digit written, and a few roundings of the arithmetic.
            Some(d) => (a - q).abs() <= 0.5 * 10f64.powi(-d) * (1.0 + 1e-9) + 1e-15,
            None => false,
        })
}

/// Axes for a message, each entry in its shortest exact form, so that they can be copied
/// into the spec.
fn show_axes(axes: &[[f64; 3]; 3]) -> String {
    let rows: Vec<String> = axes
        .iter()
        .map(|row| {
            let entries: Vec<String> = row
                .iter()
                .map(|&x| {
                    if x == 0.0 {
                        "0.0".to_string()
                    } else {
                        format!("{x:?}")
                    }
                })
                .collect();
            format!("[{}]", entries.join(", "))
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

fn axes(cx: &mut Ctx<'_>, key: &str, v: &Value<'_>) -> Option<[[f64; 3]; 3]> {
    let rows = cx.array(v, key, 3, "axes `[e'1, e'2, e'3]` (each `[x, y, z]`)")?;
    let mut axes = [[0.0; 3]; 3];
    let mut decimals = [[None; 3]; 3];
    let mut good = true;
    for (i, ((row, slot), places)) in rows
        .iter()
        .zip(axes.iter_mut())
        .zip(decimals.iter_mut())
        .enumerate()
    {
        match cx.numbers::<3>(row, &index(key, i), |_| true, "a finite number") {
            Some(a) => *slot = a,
            None => good = false,
        }
        if let DeValue::Array(items) = row.get_ref() {
            for (item, place) in items.iter().zip(places.iter_mut()) {
                *place = written_decimals(&cx.literal(item));
            }
        }
    }
    if !good {
        return None;
    }
    let defects = geometry::orthonormality_defects(&axes, ORTHONORMAL_TOLERANCE);
    // Rounded axes get the hint to write them in full; axes that are off by more than their
    // digits explain get the frame nearest to them instead (on the first defect's line), or
    // nothing beyond the offending norms and dot products when no frame is near.
    let nearest = geometry::nearest_orthonormal(&axes);
    let rounded = nearest.is_some_and(|q| rounded_from(&axes, &decimals, &q));
    for (n, defect) in defects.iter().enumerate() {
        let frame = match nearest {
            Some(q) if n == 0 => format!(
                "; the orthonormal axes nearest to those written are {}",
                show_axes(&q)
            ),
            _ => String::new(),
        };
        let hint = if rounded { AXES_HINT } else { "" };
        match *defect {
            AxesDefect::Norm { axis, norm } => cx.error(
                &rows[axis].span(),
                &index(key, axis),
                format!(
                    "expected a unit vector (the axes must be orthonormal within \
                     {ORTHONORMAL_TOLERANCE:e}), found |e'{}| = {}, off by {:.3e}{hint}{frame}",
                    axis + 1,
                    show(norm),
                    (norm - 1.0).abs()
                ),
            ),
            AxesDefect::Pair { first, second, dot } => cx.error(
                &rows[second].span(),
                &index(key, second),
                format!(
                    "expected e'{} and e'{} to be orthogonal (within {ORTHONORMAL_TOLERANCE:e}), \
                     found e'{} . e'{} = {dot:.3e}{hint}{frame}",
                    first + 1,
                    second + 1,
                    first + 1,
                    second + 1
                ),
            ),
        }
    }
    defects.is_empty().then_some(axes)
}

fn preset(cx: &mut Ctx<'_>, key: &str, v: &Value<'_>) -> Option<[[f64; 3]; 3]> {
    let names: Vec<&str> = ORIENTATION_PRESETS.iter().map(|(n, _)| *n).collect();
    let list = names
        .iter()
        .map(|n| format!("`\"{n}\"`"))
        .collect::<Vec<_>>()
        .join(" or ");
    let name = cx.string(v, key, &format!("an orientation preset, {list}"))?;
    if let Some(axes) = geometry::preset(name) {
        return Some(axes);
    }
    let lit = cx.literal(v);
    let hint = match suggest::closest(name, &names) {
        Some(best) => format!("; did you mean `\"{best}\"`?"),
        None => String::new(),
    };
    cx.error(
        &v.span(),
        key,
        format!(
            "unknown orientation preset `{lit}`: expected {list} (or give `axes` or \
             `axis_angle`){hint}"
        ),
    );
    None
}

fn axis_angle(cx: &mut Ctx<'_>, key: &str, v: &Value<'_>) -> Option<[[f64; 3]; 3]> {
    let t = cx.table(v, key, "a table `{ axis = [x, y, z], degrees = ... }`")?;
    cx.unknown_keys(&t, &AXIS_ANGLE_KEYS, home);
    let axis = cx
        .required(&t, "axis", "the rotation axis `[x, y, z]`, non-zero")
        .and_then(|v| {
            let axis = cx.numbers::<3>(v, &t.key("axis"), |_| true, "a finite number")?;
            if axis.iter().all(|&x| x == 0.0) {
                let lit = cx.literal(v);
                cx.error(
                    &v.span(),
                    &t.key("axis"),
                    format!("expected a non-zero rotation axis, found `{lit}`"),
                );
                return None;
            }
            Some(axis)
        });
    let degrees = cx
        .required(&t, "degrees", "the rotation angle in degrees")
        .and_then(|v| cx.number(v, &t.key("degrees")));
    let (axis, degrees) = (axis?, degrees?);
    let axes = geometry::axis_angle(axis, degrees);
    if axes.is_none() {
        // Unreachable for finite, non-zero input; kept so that a `None` always has an error.
        cx.error(
            &t.span,
            key,
            "cannot build a rotation from this axis and angle",
        );
    }
    axes
}

fn stiffness(
    cx: &mut Ctx<'_>,
    t: &Table<'_, '_>,
    density: Option<f64>,
    poisson_ratio: Option<f64>,
) -> Option<f64> {
    // The material keys given, in file order.
    let mut material: Vec<&str> = MATERIAL_KEYS
        .iter()
        .copied()
        .filter(|k| t.get(k).is_some())
        .collect();
    material.sort_by_key(|k| t.key_span(k).map_or(0, |s| s.start));
    if let Some(v) = t.get("stiffness") {
        let a = cx.number_where(
            v,
            &t.key("stiffness"),
            |x| x > 0.0,
            "a stiffness greater than 0",
        );
        // `poisson_ratio` alone may accompany `stiffness` (edges other than simply supported):
        // the conflict is with the keys that compute `a`.
        let moduli: Vec<&str> = material
            .iter()
            .copied()
            .filter(|k| MODULUS_KEYS.contains(k))
            .collect();
        if let Some(first) = moduli.first() {
            let line = cx.line_of(v.span().start);
            let span = t.key_span(first).unwrap_or(t.span.clone());
            let given = moduli
                .iter()
                .map(|m| format!("`{m}`"))
                .collect::<Vec<_>>()
                .join(", ");
            cx.error(
                &span,
                &t.key(first),
                format!(
                    "expected either `stiffness` or `youngs_modulus`, `thickness` and \
                     `poisson_ratio`, found both forms: `stiffness` (line {line}) and {given}"
                ),
            );
            return None;
        }
        return a;
    }
    // A misspelt `stiffness` was reported as an unknown key already; the material keys that
    // are given (a `poisson_ratio` for edges other than simply supported) do not mean that the
    // material form was meant, so nothing is derived from the absence of the others.
    if cx.was_suggested(t, "stiffness") && !material.iter().any(|k| MODULUS_KEYS.contains(k)) {
        return None;
    }
    if material.is_empty() {
        cx.error(
            &t.span,
            &t.key("stiffness"),
            format!(
                "missing key `stiffness` in `{}` (expected the stiffness `a` > 0, or \
                 `youngs_modulus`, `thickness` and `poisson_ratio` to compute it)",
                t.path
            ),
        );
        return None;
    }
    let missing: Vec<&str> = MATERIAL_KEYS
        .iter()
        .copied()
        .filter(|k| !material.contains(k))
        .collect();
    // A misspelt material key was reported as an unknown key already.
    let unreported: Vec<&str> = missing
        .iter()
        .copied()
        .filter(|k| !cx.was_suggested(t, k))
        .collect();
    for k in &unreported {
        let given = material
            .iter()
            .map(|m| format!("`{m}`"))
            .collect::<Vec<_>>()
            .join(" and ");
        cx.error(
            &t.span,
            &t.key(k),
            format!(
                "missing key `{k}` in `{}`: {given} given, and computing the stiffness needs all \
                 of `youngs_modulus`, `thickness` and `poisson_ratio` (or give `stiffness`)",
                t.path
            ),
        );
    }
    let e = t.get("youngs_modulus").and_then(|v| {
        cx.number_where(
            v,
            &t.key("youngs_modulus"),
            |x| x > 0.0,
            "a Young's modulus greater than 0",
        )
    });
    let h = t.get("thickness").and_then(|v| {
        cx.number_where(
            v,
            &t.key("thickness"),
            |x| x > 0.0,
            "a thickness greater than 0",
        )
    });
    let nu = poisson_ratio;
    if !missing.is_empty() {
        return None;
    }
    let (e, h, nu, rho) = (e?, h?, nu?, density?);
    let a = crate::stiffness_from_material(e, h, nu, rho);
    if a.is_finite() && a > 0.0 {
        Some(a)
    } else {
        let span = t.key_span("youngs_modulus").unwrap_or(t.span.clone());
        cx.error(
            &span,
            &t.key("youngs_modulus"),
            format!(
                "expected material constants giving a finite stiffness > 0, found \
                 a = sqrt(E h^3 / (12 rho (1 - nu^2))) = {} (E = {}, h = {}, nu = {}, \
                 rho = {})",
                show(a),
                show(e),
                show(h),
                show(nu),
                show(rho)
            ),
        );
        None
    }
}

fn modes(cx: &mut Ctx<'_>, t: &Table<'_, '_>, v: &Value<'_>) -> Option<[u32; 2]> {
    let key = t.key("modes");
    let items = cx.array(v, &key, 2, "mode counts `[m1, m2]`")?;
    let mut out = [0u32; 2];
    let mut good = true;
    for (i, (item, slot)) in items.iter().zip(out.iter_mut()).enumerate() {
        match cx.integer_in(item, &index(&key, i), 1, MAX_MODES_PER_AXIS, "a mode count") {
            Some(n) => *slot = n,
            None => good = false,
        }
    }
    good.then_some(out)
}

fn beams(cx: &mut Ctx<'_>, root: &Table<'_, '_>, seen: &mut Seen) -> Option<Vec<Beam>> {
    let items = table_array(cx, root, "beam")?;
    let mut beams = Vec::with_capacity(items.len().min(1024));
    let mut good = true;
    for (i, item) in items.iter().enumerate() {
        let key = index("beam", i);
        let Some(t) = cx.table(item, &key, "a beam table `[[beam]]`") else {
            good = false;
            continue;
        };
        match beam(cx, &t, seen) {
            Some(b) => beams.push(b),
            None => good = false,
        }
    }
    good.then_some(beams)
}

fn beam(cx: &mut Ctx<'_>, t: &Table<'_, '_>, seen: &mut Seen) -> Option<Beam> {
    cx.unknown_keys(t, &BEAM_KEYS, home);
    let name = appendage_name(cx, t, "beam", seen);
    let root = cx
        .required(
            t,
            "root",
            "the root point `[r1, r2, r3]` in body coordinates",
        )
        .and_then(|v| cx.numbers::<3>(v, &t.key("root"), |_| true, "a finite number"));
    let axes = orientation(cx, t, "beam");
    let length = cx
        .required(t, "length", "the beam length `l` > 0")
        .and_then(|v| cx.number_where(v, &t.key("length"), |x| x > 0.0, "a length greater than 0"));
    let mass_per_length = beam_mass(cx, t);
    let bending_stiffness = beam_stiffness(cx, t);
    let modes = cx
        .required(t, "modes", "the modes per bending plane `[n2, n3]`")
        .and_then(|v| beam_modes(cx, t, v));
    let mut optional = |key: &str, what: &str| match t.get(key) {
        None => Some(0.0),
        Some(v) => cx.number_where(v, &t.key(key), |x| x >= 0.0, what),
    };
    let tip_mass = optional("tip_mass", "a tip mass >= 0");
    let tip_inertia = optional("tip_inertia", "a tip rotary inertia >= 0");
    let tip_axial_inertia = optional("tip_axial_inertia", "a tip axial inertia >= 0");
    let damping = match t.get("damping") {
        None => Some(Damping::none()),
        Some(v) => damping(
            cx,
            &t.key("damping"),
            v,
            modes.map(|[n2, n3]| {
                (
                    n2 as usize + n3 as usize,
                    format!("the modes of both bending planes, {n2} + {n3}, plane e'2 first"),
                )
            }),
        ),
    };
    Some(Beam {
        name: name?,
        root: root?,
        axes: axes?,
        length: length?,
        mass_per_length: mass_per_length?,
        bending_stiffness: bending_stiffness?,
        modes: modes?,
        tip_mass: tip_mass?,
        tip_inertia: tip_inertia?,
        tip_axial_inertia: tip_axial_inertia?,
        damping: damping?,
    })
}

/// Which of two forms of a beam quantity the table `t` gives: the key `direct` (`true`), or
/// both keys of `parts`, whose product it is (`false`). Both forms, neither, or one of the
/// parts alone is an error (`None`); a misspelt key reported as an unknown key is not reported
/// again as missing.
fn product_form(
    cx: &mut Ctx<'_>,
    t: &Table<'_, '_>,
    direct: &str,
    parts: [&str; 2],
    what: &str,
) -> Option<bool> {
    let [p, q] = parts;
    let mut given: Vec<&str> = parts.into_iter().filter(|k| t.get(k).is_some()).collect();
    given.sort_by_key(|k| t.key_span(k).map_or(0, |s| s.start));
    let list = |keys: &[&str], sep: &str| {
        keys.iter()
            .map(|k| format!("`{k}`"))
            .collect::<Vec<_>>()
            .join(sep)
    };
    if let Some(v) = t.get(direct) {
        if let Some(first) = given.first() {
            let line = cx.line_of(v.span().start);
            let span = t.key_span(first).unwrap_or(t.span.clone());
            cx.error(
                &span,
                &t.key(first),
                format!(
                    "expected either `{direct}` or `{p}` and `{q}`, found both forms: \
                     `{direct}` (line {line}) and {}",
                    list(&given, ", ")
                ),
            );
            return None;
        }
        return Some(true);
    }
    // A misspelt `direct` was reported as an unknown key already: whatever else is given,
    // nothing is derived from its absence.
    if cx.was_suggested(t, direct) {
        return None;
    }
    if given.is_empty() {
        if !parts.iter().any(|k| cx.was_suggested(t, k)) {
            cx.error(
                &t.span,
                &t.key(direct),
                format!(
                    "missing key `{direct}` in `{}` (expected {what}, or `{p}` and `{q}` to \
                     compute it)",
                    t.path
                ),
            );
        }
        return None;
    }
    let missing: Vec<&str> = parts.into_iter().filter(|k| !given.contains(k)).collect();
    let unreported: Vec<&str> = missing
        .iter()
        .copied()
        .filter(|k| !cx.was_suggested(t, k))
        .collect();
    for k in unreported {
        cx.error(
            &t.span,
            &t.key(k),
            format!(
                "missing key `{k}` in `{}`: {} given, and computing `{direct}` needs both `{p}` \
                 and `{q}` (or give `{direct}`)",
                t.path,
                list(&given, " and ")
            ),
        );
    }
    missing.is_empty().then_some(false)
}

/// The mass per unit length: `mass_per_length`, or `density * area`.
fn beam_mass(cx: &mut Ctx<'_>, t: &Table<'_, '_>) -> Option<f64> {
    let form = product_form(
        cx,
        t,
        "mass_per_length",
        ["density", "area"],
        "the mass per unit length `m'` > 0",
    );
    // Every value given is checked, whatever the form.
    let mut positive = |key: &str, what: &str| {
        t.get(key)
            .and_then(|v| cx.number_where(v, &t.key(key), |x| x > 0.0, what))
    };
    let direct = positive("mass_per_length", "a mass per length greater than 0");
    let density = positive("density", "a density greater than 0");
    let area = positive("area", "a cross-section area greater than 0");
    if form? {
        return direct;
    }
    let (rho, a) = (density?, area?);
    let m = rho * a;
    if m.is_finite() && m > 0.0 {
        return Some(m);
    }
    let span = t.key_span("density").unwrap_or(t.span.clone());
    cx.error(
        &span,
        &t.key("density"),
        format!(
            "expected a density and an area giving a finite mass per length > 0, found \
             m' = density * area = {} (density = {}, area = {})",
            show(m),
            show(rho),
            show(a)
        ),
    );
    None
}

/// The bending stiffness `[EI_2, EI_3]`: `bending_stiffness`, or `youngs_modulus` times
/// `area_moments = [I_2, I_3]`.
fn beam_stiffness(cx: &mut Ctx<'_>, t: &Table<'_, '_>) -> Option<[f64; 2]> {
    let form = product_form(
        cx,
        t,
        "bending_stiffness",
        ["youngs_modulus", "area_moments"],
        "the bending stiffness `[EI_2, EI_3]` > 0",
    );
    let direct = t.get("bending_stiffness").and_then(|v| {
        cx.numbers::<2>(
            v,
            &t.key("bending_stiffness"),
            |x| x > 0.0,
            "a bending stiffness greater than 0",
        )
    });
    let e = t.get("youngs_modulus").and_then(|v| {
        cx.number_where(
            v,
            &t.key("youngs_modulus"),
            |x| x > 0.0,
            "a Young's modulus greater than 0",
        )
    });
    let moments = t.get("area_moments").and_then(|v| {
        cx.numbers::<2>(
            v,
            &t.key("area_moments"),
            |x| x > 0.0,
            "an area moment greater than 0",
        )
    });
    if form? {
        return direct;
    }
    let (e, [i2, i3]) = (e?, moments?);
    let ei = [e * i2, e * i3];
    if ei.iter().all(|x| x.is_finite() && *x > 0.0) {
        return Some(ei);
    }
    let span = t.key_span("youngs_modulus").unwrap_or(t.span.clone());
    cx.error(
        &span,
        &t.key("youngs_modulus"),
        format!(
            "expected a Young's modulus and area moments giving a finite bending stiffness > 0, \
             found EI = [{}, {}] (E = {}, I = [{}, {}])",
            show(ei[0]),
            show(ei[1]),
            show(e),
            show(i2),
            show(i3)
        ),
    );
    None
}

/// The modes per bending plane `[n2, n3]`, each in `0..=MAX_BEAM_MODES`, not both 0.
fn beam_modes(cx: &mut Ctx<'_>, t: &Table<'_, '_>, v: &Value<'_>) -> Option<[u32; 2]> {
    let key = t.key("modes");
    let items = cx.array(v, &key, 2, "mode counts `[n2, n3]`")?;
    let mut out = [0u32; 2];
    let mut good = true;
    for (i, (item, slot)) in items.iter().zip(out.iter_mut()).enumerate() {
        match cx.integer_in(item, &index(&key, i), 0, MAX_BEAM_MODES, "a mode count") {
            Some(n) => *slot = n,
            None => good = false,
        }
    }
    if good && out == [0, 0] {
        let lit = cx.literal(v);
        cx.error(
            &v.span(),
            &key,
            format!(
                "expected at least one mode in one of the bending planes, found `{lit}`: a beam \
                 needs at least one mode"
            ),
        );
        return None;
    }
    good.then_some(out)
}

#[cfg(test)]
mod tests {
    use crate::parse_str;

    const PAPER: &str = include_str!("../paper.toml");

    #[test]
    fn paper_parses() {
        let (spec, warnings) = parse_str("paper.toml", PAPER).unwrap();
        assert!(warnings.is_empty());
        assert_eq!(spec.name, "paper");
        assert_eq!(spec.plates.len(), 2);
        assert_eq!(spec.dim(), 16);
    }

    #[test]
    fn keyword_and_bad_names() {
        for name in ["fn", "Paper", "1x", "a-b", "", "a b"] {
            let text = PAPER.replacen("name = \"paper\"", &format!("name = \"{name}\""), 1);
            let e = parse_str("t.toml", &text).unwrap_err();
            assert_eq!(e.0.len(), 1, "{name}: {e}");
            assert_eq!(e.0[0].key, "name");
        }
        let text = PAPER.replacen("name = \"paper\"", "name = \"model_2\"", 1);
        assert!(parse_str("t.toml", &text).is_ok());
    }

    fn errors(text: &str) -> Vec<(String, String)> {
        match parse_str("t.toml", text) {
            Ok(_) => Vec::new(),
            Err(e) => e.0.into_iter().map(|d| (d.key, d.message)).collect(),
        }
    }

    #[test]
    fn a_typo_is_not_also_reported_as_missing() {
        for (good, bad, key) in [
            ("density = 1.0", "densty = 1.0", "plate[1].densty"),
            ("stiffness = 0.5", "stifness = 0.5", "plate[1].stifness"),
            ("modes = [1, 1]", "mode = [1, 1]", "plate[1].mode"),
            ("k = 5.0", "K = 5.0", "control.K"),
        ] {
            let text = PAPER.replacen(good, bad, 1);
            let e = errors(&text);
            assert_eq!(e.len(), 1, "{bad}: {e:?}");
            assert_eq!(e[0].0, key);
            assert!(e[0].1.contains("did you mean"), "{e:?}");
        }
        let text = PAPER.replacen("axes = [[1.0", "axess = [[1.0", 1);
        assert_eq!(errors(&text).len(), 1, "{:?}", errors(&text));
    }

    /// A near miss of a key beside the keys that accompany it (`poisson_ratio` with clamped
    /// or free edges) is the only error: none is derived from the absence of the known key.
    #[test]
    fn a_typo_beside_its_companions_is_the_only_error() {
        const CANTILEVER: &str = include_str!("../cantilever-pair.toml");
        for (good, bad, key) in [
            ("stiffness = 0.5", "stifness = 0.7", "plate[1].stifness"),
            (
                "poisson_ratio = 0.3",
                "poison_ratio = 0.3",
                "plate[1].poison_ratio",
            ),
        ] {
            let text = CANTILEVER.replacen(good, bad, 1);
            let e = errors(&text);
            assert_eq!(e.len(), 1, "{bad}: {e:?}");
            assert_eq!(e[0].0, key);
            assert!(e[0].1.contains("did you mean"), "{e:?}");
        }
    }

    /// The hint to write the axes in full only for axes that are an orthonormal frame rounded
    /// to the digits written; axes that are off by more show the nearest frame instead.
    #[test]
    fn the_precision_hint_only_for_rounded_axes() {
        let identity = "axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]";
        let with = |axes: &str| errors(&PAPER.replacen(identity, axes, 1));
        let rounded =
            with("axes = [[0.7071, 0.7071, 0.0], [-0.7071, 0.7071, 0.0], [0.0, 0.0, 1.0]]");
        assert!(!rounded.is_empty());
        assert!(
            rounded.iter().all(|(_, m)| m.contains("full precision")),
            "{rounded:?}"
        );
        assert!(rounded[0].1.contains("[[0.707106781186547"), "{rounded:?}");
        // Off by 5e-3 with three decimals written: no rounding of those digits explains it.
        let skewed = with("axes = [[1.0, 0.0, 0.0], [0.005, 1.0, 0.0], [0.0, 0.0, 1.0]]");
        assert_eq!(skewed.len(), 2, "{skewed:?}");
        assert!(
            skewed.iter().all(|(_, m)| !m.contains("full precision")),
            "{skewed:?}"
        );
        assert!(skewed[1].1.contains("e'1 . e'2 = 5.000e-3"), "{skewed:?}");
        assert!(
            skewed[0]
                .1
                .contains("the orthonormal axes nearest to those written are [["),
            "{skewed:?}"
        );
        // An axis of length 1.001: the nearest frame is the identity, whose rounding to three
        // decimals is 1.000, not 1.001.
        let long = with("axes = [[1.0, 0.0, 0.0], [0.0, 1.001, 0.0], [0.0, 0.0, 1.0]]");
        assert!(!long[0].1.contains("full precision"), "{long:?}");
        // Integers are meant exactly.
        let integers = with("axes = [[1, 1, 0], [-1, 1, 0], [0, 0, 1]]");
        assert!(
            integers.iter().all(|(_, m)| !m.contains("full precision")),
            "{integers:?}"
        );
        // Linearly dependent axes have no nearest frame; their dot products are shown.
        let dependent = with("axes = [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]");
        assert!(
            dependent.iter().all(|(_, m)| !m.contains("nearest")),
            "{dependent:?}"
        );
    }

    #[test]
    fn written_decimals_of_literals() {
        assert_eq!(super::written_decimals("0.7071"), Some(4));
        assert_eq!(super::written_decimals("-7.071e-1"), Some(4));
        assert_eq!(super::written_decimals("1.0"), Some(1));
        assert_eq!(super::written_decimals("2"), Some(0));
        assert_eq!(super::written_decimals("1_000.25"), Some(2));
        assert_eq!(super::written_decimals("0x1"), None);
    }

    #[test]
    fn material_typo_is_reported_once() {
        let text = PAPER.replacen(
            "stiffness = 0.5",
            "youngs_modulus = 2.0\nthicknes = 0.1\npoisson_ratio = 0.3",
            1,
        );
        let e = errors(&text);
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].0, "plate[1].thicknes");
    }

    #[test]
    fn integers_and_presets_are_accepted() {
        let text = PAPER
            .replacen("inertia = [1.0, 1.0, 1.0]", "inertia = [1, 2, 0x3]", 1)
            .replacen(
                "axes = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]",
                "orientation = \"inverted\"",
                1,
            );
        let (spec, _) = parse_str("t.toml", &text).unwrap();
        assert_eq!(spec.body.inertia, [1.0, 2.0, 3.0]);
        assert_eq!(
            spec.plates[1].axes,
            crate::geometry::preset("inverted").unwrap()
        );
        assert_eq!(spec.plates[1].determinant(), -1.0);
    }

    #[test]
    fn no_plates_is_valid() {
        let end = PAPER.find("[[plate]]").unwrap();
        let (spec, _) = parse_str("t.toml", &PAPER[..end]).unwrap();
        assert!(spec.plates.is_empty());
        assert_eq!(spec.dim(), 12);
    }

    #[test]
    fn det_minus_one_axes_are_kept_as_written() {
        // A reflection that is not -Id: e'_3 = -e3.
        let text = PAPER.replacen(
            "axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
            "axes = [[0.6, 0.8, 0.0], [0.8, -0.6, 0.0], [0.0, 0.0, 1.0]]",
            1,
        );
        let (spec, _) = parse_str("t.toml", &text).unwrap();
        assert_eq!(spec.plates[0].axes[1], [0.8, -0.6, 0.0]);
        assert!((spec.plates[0].determinant() + 1.0).abs() < 1e-15);
    }

    /// The paper's spec with one beam after its plates.
    const BEAM: &str = r#"
[[beam]]
name = "boom-1"
root = [2.0, 0.0, 0.0]
axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
length = 10.0
mass_per_length = 1.2
bending_stiffness = [14000.0, 15000.0]
modes = [8, 7]
tip_mass = 6.0
tip_inertia = 12.0
tip_axial_inertia = 0.5
damping = 0.005
"#;

    fn with_beam(replace: &[(&str, &str)]) -> String {
        let mut beam = BEAM.to_string();
        for (from, to) in replace {
            assert!(beam.contains(from), "{from}");
            beam = beam.replacen(from, to, 1);
        }
        format!("{PAPER}{beam}")
    }

    #[test]
    fn a_beam_parses() {
        let (spec, warnings) = parse_str("t.toml", &with_beam(&[])).unwrap();
        assert!(warnings.is_empty());
        assert_eq!(spec.plates.len(), 2);
        assert_eq!(
            spec.beams,
            vec![crate::Beam {
                name: "boom-1".to_string(),
                root: [2.0, 0.0, 0.0],
                axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                length: 10.0,
                mass_per_length: 1.2,
                bending_stiffness: [14000.0, 15000.0],
                modes: [8, 7],
                tip_mass: 6.0,
                tip_inertia: 12.0,
                tip_axial_inertia: 0.5,
                damping: crate::Damping::uniform(0.005),
            }]
        );
        assert_eq!(spec.modal_count(), 2 + 15);
        assert_eq!(spec.beam_number(0), 2);
        let names = spec.state_names();
        assert_eq!(names[14], "q_3_e2_1");
        assert_eq!(names[22], "q_3_e3_1");
    }

    #[test]
    fn beam_defaults_presets_and_one_plane() {
        let text = with_beam(&[
            ("tip_mass = 6.0\n", ""),
            ("tip_inertia = 12.0\n", ""),
            ("tip_axial_inertia = 0.5\n", ""),
            ("damping = 0.005\n", ""),
            ("modes = [8, 7]", "modes = [0, 3]"),
            (
                "axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
                "orientation = \"inverted\"",
            ),
        ]);
        let (spec, _) = parse_str("t.toml", &text).unwrap();
        let b = &spec.beams[0];
        assert_eq!(
            (b.tip_mass, b.tip_inertia, b.tip_axial_inertia),
            (0.0, 0.0, 0.0)
        );
        assert!(!b.has_tip_body());
        assert!(b.damping.is_zero());
        assert_eq!(b.modes, [0, 3]);
        assert_eq!(b.axes, crate::geometry::preset("inverted").unwrap());
        // Beams alone, without plates.
        let end = PAPER.find("[[plate]]").unwrap();
        let (spec, _) = parse_str("t.toml", &format!("{}{BEAM}", &PAPER[..end])).unwrap();
        assert!(spec.plates.is_empty());
        assert_eq!(spec.beams.len(), 1);
        assert_eq!(spec.beam_number(0), 0);
    }

    #[test]
    fn beam_material_forms() {
        let text = with_beam(&[
            ("mass_per_length = 1.2", "density = 2700.0\narea = 4.0e-4"),
            (
                "bending_stiffness = [14000.0, 15000.0]",
                "youngs_modulus = 7.0e10\narea_moments = [2.0e-7, 3.0e-7]",
            ),
        ]);
        let (spec, _) = parse_str("t.toml", &text).unwrap();
        let b = &spec.beams[0];
        assert_eq!(b.mass_per_length, 2700.0 * 4.0e-4);
        assert_eq!(b.bending_stiffness, [7.0e10 * 2.0e-7, 7.0e10 * 3.0e-7]);
    }

    #[test]
    fn beam_damping_per_mode() {
        let list = format!("damping = [{}]", vec!["0.01"; 15].join(", "));
        let (spec, _) = parse_str("t.toml", &with_beam(&[("damping = 0.005", &list)])).unwrap();
        assert_eq!(
            spec.beams[0].damping,
            crate::Damping::per_mode(vec![0.01; 15])
        );
        let e = errors(&with_beam(&[("damping = 0.005", "damping = [0.01, 0.02]")]));
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].0, "beam[1].damping");
        assert!(
            e[0].1
                .contains("(15 for the modes of both bending planes, 8 + 7, plane e'2 first)"),
            "{e:?}"
        );
    }

    /// One bad value per case: exactly one error, naming the key.
    #[test]
    fn beam_errors() {
        for (from, to, key, fragment) in [
            (
                "length = 10.0",
                "length = -1.0",
                "beam[1].length",
                "expected a length greater than 0, found `-1.0`",
            ),
            (
                "mass_per_length = 1.2",
                "mass_per_length = 0",
                "beam[1].mass_per_length",
                "greater than 0",
            ),
            (
                "modes = [8, 7]",
                "modes = [0, 0]",
                "beam[1].modes",
                "a beam needs at least one mode",
            ),
            (
                "modes = [8, 7]",
                "modes = [8, 65]",
                "beam[1].modes[2]",
                "expected a mode count between 0 and 64, found `65`",
            ),
            (
                "modes = [8, 7]",
                "modes = [8]",
                "beam[1].modes",
                "expected an array of 2 mode counts",
            ),
            (
                "[0.0, 0.0, 1.0]]",
                "[0.0, 0.6, 0.8]]",
                "beam[1].axes[3]",
                "expected e'2 and e'3 to be orthogonal",
            ),
            (
                "length = 10.0",
                "lenght = 10.0",
                "beam[1].lenght",
                "did you mean `length`?",
            ),
            (
                "bending_stiffness = [14000.0, 15000.0]",
                "bending_stiffness = [14000.0, 15000.0]\nyoungs_modulus = 7e10\narea_moments = [1e-7, 1e-7]",
                "beam[1].youngs_modulus",
                "found both forms: `bending_stiffness` (line",
            ),
            (
                "bending_stiffness = [14000.0, 15000.0]",
                "",
                "beam[1].bending_stiffness",
                "missing key `bending_stiffness` in `beam[1]`",
            ),
            (
                "bending_stiffness = [14000.0, 15000.0]",
                "youngs_modulus = 7e10",
                "beam[1].area_moments",
                "missing key `area_moments` in `beam[1]`: `youngs_modulus` given",
            ),
            (
                "mass_per_length = 1.2",
                "mass_per_length = 1.2\narea = 1.0",
                "beam[1].area",
                "found both forms: `mass_per_length`",
            ),
            (
                "mass_per_length = 1.2",
                "density = 1e200\narea = 1e200",
                "beam[1].density",
                "giving a finite mass per length > 0",
            ),
            (
                "tip_mass = 6.0",
                "tip_mass = -6.0",
                "beam[1].tip_mass",
                "expected a tip mass >= 0",
            ),
            (
                "tip_axial_inertia = 0.5",
                "tip_axial_inertia = nan",
                "beam[1].tip_axial_inertia",
                "expected a finite number",
            ),
            (
                "root = [2.0, 0.0, 0.0]",
                "root = [2.0, 0.0]",
                "beam[1].root",
                "expected an array of 3 numbers, found an array of 2 elements",
            ),
            (
                "root = [2.0, 0.0, 0.0]",
                "root = [2.0, inf, 0.0]",
                "beam[1].root[2]",
                "expected a finite number",
            ),
            (
                "name = \"boom-1\"",
                "name = \"plate-2\"",
                "beam[1].name",
                "expected a unique beam name (plates and beams share one namespace), found \
                 `\"plate-2\"` again: plate[2] on line",
            ),
            (
                "length = 10.0",
                "length = 10.0\nsize = [1.0, 2.0]",
                "beam[1].size",
                "`size` belongs in a `[[plate]]` table",
            ),
        ] {
            let e = errors(&with_beam(&[(from, to)]));
            assert_eq!(e.len(), 1, "{to}: {e:?}");
            assert_eq!(e[0].0, key, "{to}: {e:?}");
            assert!(e[0].1.contains(fragment), "{to}: {e:?}");
        }
    }

    #[test]
    fn beam_errors_are_reported_together() {
        let text = with_beam(&[
            ("length = 10.0", "length = 0.0"),
            ("modes = [8, 7]", "modes = [0, 0]"),
            ("tip_inertia = 12.0", "tip_inertia = -1"),
            ("[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]", "[0.0, 1.0, 0.0]]"),
        ]);
        let keys: Vec<String> = errors(&text).into_iter().map(|(k, _)| k).collect();
        assert_eq!(
            keys,
            [
                "beam[1].axes",
                "beam[1].length",
                "beam[1].modes",
                "beam[1].tip_inertia"
            ]
        );
        // A missing required key points at the table; a missing orientation names the beam.
        let text = with_beam(&[
            ("length = 10.0\n", ""),
            (
                "axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n",
                "",
            ),
        ]);
        let e = errors(&text);
        assert_eq!(e.len(), 2, "{e:?}");
        assert_eq!(e[0].0, "beam[1]");
        assert!(e[0].1.contains("missing the beam orientation"), "{e:?}");
        assert_eq!(e[1].0, "beam[1].length");
        assert!(
            e[1].1.contains("missing key `length` in `beam[1]`"),
            "{e:?}"
        );
        // Two beams with one name; `beam` must be an array of tables.
        let e = errors(&format!("{}{BEAM}", with_beam(&[])));
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].0, "beam[2].name");
        assert!(
            e[0].1.contains("expected a unique beam name, found"),
            "{e:?}"
        );
        let e = errors(&PAPER.replacen("[body]", "beam = 1\n[body]", 1));
        assert_eq!(e[0].0, "beam", "{e:?}");
        assert!(e[0].1.contains("`[[beam]]`"), "{e:?}");
    }

    #[test]
    fn a_beam_key_in_a_plate_points_at_the_beam() {
        let text = PAPER.replacen("density = 1.0", "density = 1.0\nmass_per_length = 1.0", 1);
        let e = errors(&text);
        assert_eq!(e.len(), 1, "{e:?}");
        assert!(e[0].1.contains("belongs in a `[[beam]]` table"), "{e:?}");
    }
}
