//! The C export: a wrapper crate around the emitted module (`cdylib` and `staticlib`) whose
//! functions have C linkage, and the self-contained C99 header that declares them.
//!
//! The interface, for a model `NAME` (`PREFIX` = `NAME` in capitals):
//! - `NAME_params` mirrors `Params` (`#[repr(C)]`, the formulation as an `int`), and
//!   `NAME_params_default` fills the spec's values. A model with beams adds
//!   `NAME_beam_params` (as `model::BeamParams`), the field `beams[PREFIX_BEAMS]` after
//!   `plates`, `PREFIX_BEAMS`, and a comment naming the beam fields the model fixes; a
//!   plate-only model's files are as they were before beams. A model with appendages from
//!   finite-element modal data adds likewise `NAME_modal_params` (as `model::ModalParams`:
//!   the interface point `attach` and the damping scale), the field `modals[PREFIX_MODALS]`
//!   after `beams` (or `plates`), `PREFIX_MODALS` and the comment on the modal fields the
//!   model fixes (structural zeros); a model without them is unchanged.
//! - `NAME_new` / `NAME_free`: the one allocation, the model with its constants.
//! - `NAME_rhs`, `NAME_control`, `NAME_closed_loop`, `NAME_lyapunov`, and the three Jacobians
//!   where the model emits them (`PREFIX_JACOBIANS`), on caller-owned arrays: nothing else
//!   allocates.
//! - Every function returns a status (`PREFIX_OK` = 0); `NAME_error_message` gives the text
//!   of a status, `NAME_describe_params` the full message of `Model::new` for rejected
//!   parameters (into a caller buffer). A panic is caught at the boundary and becomes
//!   `PREFIX_PANIC`.
//! - `PREFIX_DIM`, `PREFIX_MODES`, `PREFIX_PLATES`, the group offsets of the state layout and
//!   one index constant per state coordinate (`PREFIX_X_G11`, ..., `PREFIX_X_QDOT_2_1_1`).

use derive::params::{Param, Requirement};
use model_spec::Spec;
use std::fmt::Write as _;

/// The status codes, in order (the value is the index).
const STATUSES: [(&str, &str); 8] = [
    ("OK", "success"),
    ("NULL_POINTER", "a pointer argument is NULL"),
    (
        "UNKNOWN_FORMULATION",
        "the formulation is neither 0 (paper) nor 1 (consistent)",
    ),
    (
        "NOT_POSITIVE_DEFINITE",
        "the matrix A of the formulation is not positive definite",
    ),
    (
        "FIXED_PARAMETER",
        "a parameter fixed by this model was changed (a structural zero, or a side of a plate \
         whose modes were computed for it)",
    ),
    (
        "NON_PHYSICAL",
        "a parameter is outside its range (see NAME_describe_params)",
    ),
    ("PANIC", "the model panicked (a bug: please report it)"),
    (
        "BUFFER_TOO_SMALL",
        "the message did not fit the buffer (it is truncated)",
    ),
];

/// The text of status `id` for `spec`: `message` with the model's name for `NAME`; a model
/// with beams also names the beam parameters that a tip body fixes.
fn status_text(spec: &Spec, id: &str, message: &str) -> String {
    if id == "FIXED_PARAMETER" && !spec.beams.is_empty() {
        return "a parameter fixed by this model was changed (a structural zero, a side of a \
                plate whose modes were computed for it, or the length, mass per length, tip \
                mass or tip inertia of a beam with a tip body)"
            .to_string();
    }
    message.replace("NAME", &spec.name)
}

/// The identifier prefix in capitals: `paper_10x10` -> `PAPER_10X10`.
pub fn prefix(name: &str) -> String {
    name.to_ascii_uppercase()
}

/// `src/lib.rs` of the wrapper crate.
pub fn wrapper(spec: &Spec, has_jacobians: bool) -> String {
    let n = &spec.name;
    let plates = !spec.plates.is_empty();
    let statuses: String = STATUSES
        .iter()
        .enumerate()
        .map(|(i, (id, _))| format!("const {id}: c_int = {i};\n"))
        .collect();
    let messages: String = STATUSES
        .iter()
        .map(|(id, m)| format!("    {:?},\n", format!("{}\0", status_text(spec, id, m))))
        .collect();
    let plate_struct = if plates {
        "/// One plate's parameters, as `model::PlateParams`.\n#[repr(C)]\n#[derive(Clone, Copy)]\n\
         pub struct PlateParams {\n    size: [f64; 2],\n    offset: [f64; 3],\n    density: f64,\n    \
         stiffness: f64,\n    damping: f64,\n}\n\n"
    } else {
        ""
    };
    let plate_field = if plates {
        "    plates: [PlateParams; model::PLATES],\n"
    } else {
        ""
    };
    let to_c_plates = if plates {
        "        plates: p.plates.map(|q| PlateParams { size: q.size, offset: q.offset, density: q.density, stiffness: q.stiffness, damping: q.damping }),\n"
    } else {
        ""
    };
    let from_c_plates = if plates {
        "        plates: p.plates.map(|q| model::PlateParams { size: q.size, offset: q.offset, density: q.density, stiffness: q.stiffness, damping: q.damping }),\n"
    } else {
        ""
    };
    // A model with beams has `BeamParams` and the field `beams` (none without).
    let beams = !spec.beams.is_empty();
    let beam_struct = if beams {
        "/// One beam's parameters, as `model::BeamParams`.\n#[repr(C)]\n#[derive(Clone, Copy)]\n\
         pub struct BeamParams {\n    root: [f64; 3],\n    length: f64,\n    mass_per_length: f64,\n    \
         bending_stiffness: [f64; 2],\n    tip_mass: f64,\n    tip_inertia: f64,\n    \
         tip_axial_inertia: f64,\n    damping: f64,\n}\n\n"
    } else {
        ""
    };
    let beam_field = if beams {
        "    beams: [BeamParams; model::BEAMS],\n"
    } else {
        ""
    };
    let to_c_beams = if beams {
        "        beams: p.beams.map(|q| BeamParams { root: q.root, length: q.length, mass_per_length: q.mass_per_length, bending_stiffness: q.bending_stiffness, tip_mass: q.tip_mass, tip_inertia: q.tip_inertia, tip_axial_inertia: q.tip_axial_inertia, damping: q.damping }),\n"
    } else {
        ""
    };
    let from_c_beams = if beams {
        "        beams: p.beams.map(|q| model::BeamParams { root: q.root, length: q.length, mass_per_length: q.mass_per_length, bending_stiffness: q.bending_stiffness, tip_mass: q.tip_mass, tip_inertia: q.tip_inertia, tip_axial_inertia: q.tip_axial_inertia, damping: q.damping }),\n"
    } else {
        ""
    };
    // A model with modal appendages has `ModalParams` and the field `modals` (none without).
    let modals = !spec.modals.is_empty();
    let modal_struct = if modals {
        "/// One modal appendage's parameters, as `model::ModalParams`.\n#[repr(C)]\n#[derive(Clone, Copy)]\n\
         pub struct ModalParams {\n    attach: [f64; 3],\n    damping: f64,\n}\n\n"
    } else {
        ""
    };
    let modal_field = if modals {
        "    modals: [ModalParams; model::MODALS],\n"
    } else {
        ""
    };
    let to_c_modals = if modals {
        "        modals: p.modals.map(|q| ModalParams { attach: q.attach, damping: q.damping }),\n"
    } else {
        ""
    };
    let from_c_modals = if modals {
        "        modals: p.modals.map(|q| model::ModalParams { attach: q.attach, damping: q.damping }),\n"
    } else {
        ""
    };
    // Without plates the C struct has no `plates` (C has no empty arrays): the empty array
    // of `model::Params` comes from its default.
    let from_c_rest = if plates {
        ""
    } else {
        "        ..model::Params::default()\n"
    };
    let jacobians = if has_jacobians {
        format!(
            r#"
/// `jac` (row-major `DIM x DIM`) = d closed_loop / dX at `x`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn {n}_closed_loop_jacobian(m: *const Model, x: *const f64, jac: *mut f64) -> c_int {{
    guard(|| unsafe {{
        let (m, x) = (model_ref(m)?, state(x)?);
        let jac = (jac as *mut [[f64; model::DIM]; model::DIM]).as_mut().ok_or(NULL_POINTER)?;
        m.closed_loop_jacobian(x, jac);
        Ok(())
    }})
}}

/// `jac` (row-major `DIM x DIM`) = d rhs / dX at `(x, f)`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn {n}_rhs_jacobian_state(m: *const Model, x: *const f64, f: *const f64, jac: *mut f64) -> c_int {{
    guard(|| unsafe {{
        let (m, x, f) = (model_ref(m)?, state(x)?, torque(f)?);
        let jac = (jac as *mut [[f64; model::DIM]; model::DIM]).as_mut().ok_or(NULL_POINTER)?;
        m.rhs_jacobian_state(x, f, jac);
        Ok(())
    }})
}}

/// `jac` (row-major `DIM x 3`) = d rhs / df at `(x, f)`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn {n}_rhs_jacobian_torque(m: *const Model, x: *const f64, f: *const f64, jac: *mut f64) -> c_int {{
    guard(|| unsafe {{
        let (m, x, f) = (model_ref(m)?, state(x)?, torque(f)?);
        let jac = (jac as *mut [[f64; 3]; model::DIM]).as_mut().ok_or(NULL_POINTER)?;
        m.rhs_jacobian_torque(x, f, jac);
        Ok(())
    }})
}}
"#
        )
    } else {
        String::new()
    };
    format!(
        r#"//! C interface of the model `{n}`, written by `cargo xtask export --to c` around the
//! emitted module (`model.rs`). Do not edit; it is rewritten. See `{n}.h`.
// The model module has more API than the interface uses.
#![allow(dead_code, clippy::all)]

mod model;

use core::ffi::{{c_char, c_int}};
use model::Model;

{statuses}
/// The text of each status, NUL-terminated.
static MESSAGES: [&str; {count}] = [
{messages}];

{plate_struct}{beam_struct}{modal_struct}/// `model::Params` with C layout; `formulation`: 0 paper, 1 consistent.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct Params {{
    formulation: c_int,
    inertia: [f64; 3],
    k: f64,
    alpha: [f64; 3],
{plate_field}{beam_field}{modal_field}}}

fn to_c(p: &model::Params) -> Params {{
    Params {{
        formulation: match p.formulation {{
            model::Formulation::Paper => 0,
            model::Formulation::Consistent => 1,
        }},
        inertia: p.inertia,
        k: p.k,
        alpha: p.alpha,
{to_c_plates}{to_c_beams}{to_c_modals}    }}
}}

fn from_c(p: &Params) -> Result<model::Params, c_int> {{
    Ok(model::Params {{
        formulation: match p.formulation {{
            0 => model::Formulation::Paper,
            1 => model::Formulation::Consistent,
            _ => return Err(UNKNOWN_FORMULATION),
        }},
        inertia: p.inertia,
        k: p.k,
        alpha: p.alpha,
{from_c_plates}{from_c_beams}{from_c_modals}{from_c_rest}    }})
}}

fn status_of(e: &model::Error) -> c_int {{
    match e {{
        model::Error::NotPositiveDefinite {{ .. }} => NOT_POSITIVE_DEFINITE,
        model::Error::FixedParameter {{ .. }} | model::Error::SpecValue {{ .. }} => FIXED_PARAMETER,
        model::Error::NonPhysical {{ .. }} => NON_PHYSICAL,
    }}
}}

/// Runs `f`, turning a panic into `PANIC`: no unwinding crosses the C boundary.
fn guard(f: impl FnOnce() -> Result<(), c_int>) -> c_int {{
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {{
        Ok(Ok(())) => OK,
        Ok(Err(code)) => code,
        Err(_) => PANIC,
    }}
}}

unsafe fn model_ref<'a>(m: *const Model) -> Result<&'a Model, c_int> {{
    unsafe {{ m.as_ref() }}.ok_or(NULL_POINTER)
}}

unsafe fn state<'a>(x: *const f64) -> Result<&'a [f64; model::DIM], c_int> {{
    unsafe {{ (x as *const [f64; model::DIM]).as_ref() }}.ok_or(NULL_POINTER)
}}

unsafe fn torque<'a>(f: *const f64) -> Result<&'a [f64; 3], c_int> {{
    unsafe {{ (f as *const [f64; 3]).as_ref() }}.ok_or(NULL_POINTER)
}}

/// Fills `out` with the spec's parameters.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn {n}_params_default(out: *mut Params) -> c_int {{
    guard(|| unsafe {{
        *out.as_mut().ok_or(NULL_POINTER)? = to_c(&model::Params::default());
        Ok(())
    }})
}}

/// Builds the model of `params` into `*out` (free it with `{n}_free`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn {n}_new(params: *const Params, out: *mut *mut Model) -> c_int {{
    guard(|| unsafe {{
        let out = out.as_mut().ok_or(NULL_POINTER)?;
        *out = core::ptr::null_mut();
        let p = from_c(params.as_ref().ok_or(NULL_POINTER)?)?;
        let m = Model::new(&p).map_err(|e| status_of(&e))?;
        *out = Box::into_raw(Box::new(m));
        Ok(())
    }})
}}

/// Frees a model of `{n}_new` (NULL is ignored).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn {n}_free(m: *mut Model) {{
    if !m.is_null() {{
        let _ = std::panic::catch_unwind(|| drop(unsafe {{ Box::from_raw(m) }}));
    }}
}}

/// `dx` = Phi(X) under the torque `f`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn {n}_rhs(m: *const Model, x: *const f64, f: *const f64, dx: *mut f64) -> c_int {{
    guard(|| unsafe {{
        let (m, x, f) = (model_ref(m)?, state(x)?, torque(f)?);
        let dx = (dx as *mut [f64; model::DIM]).as_mut().ok_or(NULL_POINTER)?;
        m.rhs_into(x, f, dx);
        Ok(())
    }})
}}

/// `f` = G(X), the feedback.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn {n}_control(m: *const Model, x: *const f64, f: *mut f64) -> c_int {{
    guard(|| unsafe {{
        let (m, x) = (model_ref(m)?, state(x)?);
        *(f as *mut [f64; 3]).as_mut().ok_or(NULL_POINTER)? = m.control(x);
        Ok(())
    }})
}}

/// `dx` = Phi(X) with f = G(X).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn {n}_closed_loop(m: *const Model, x: *const f64, dx: *mut f64) -> c_int {{
    guard(|| unsafe {{
        let (m, x) = (model_ref(m)?, state(x)?);
        let dx = (dx as *mut [f64; model::DIM]).as_mut().ok_or(NULL_POINTER)?;
        m.closed_loop_into(x, dx);
        Ok(())
    }})
}}

/// `*v` = V(X), the Lyapunov functional.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn {n}_lyapunov(m: *const Model, x: *const f64, v: *mut f64) -> c_int {{
    guard(|| unsafe {{
        let (m, x) = (model_ref(m)?, state(x)?);
        *v.as_mut().ok_or(NULL_POINTER)? = m.lyapunov(x);
        Ok(())
    }})
}}
{jacobians}
/// The text of a status (a static NUL-terminated string; unknown codes get a text too).
#[unsafe(no_mangle)]
pub extern "C" fn {n}_error_message(status: c_int) -> *const c_char {{
    let i = usize::try_from(status).ok().filter(|&i| i < MESSAGES.len());
    match i {{
        Some(i) => MESSAGES[i].as_ptr() as *const c_char,
        None => "unknown status\0".as_ptr() as *const c_char,
    }}
}}

/// Writes `Model::new`'s message for `params` (empty when they are accepted) into `buf` of
/// `len` bytes, NUL-terminated; returns the status of `{n}_new` for them, or
/// `BUFFER_TOO_SMALL` when the message was truncated.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn {n}_describe_params(params: *const Params, buf: *mut c_char, len: usize) -> c_int {{
    guard(|| unsafe {{
        let p = from_c(params.as_ref().ok_or(NULL_POINTER)?)?;
        if buf.is_null() || len == 0 {{
            return Err(NULL_POINTER);
        }}
        let out = core::slice::from_raw_parts_mut(buf as *mut u8, len);
        let (message, status) = match Model::new(&p) {{
            Ok(_) => (String::new(), OK),
            Err(e) => (e.to_string(), status_of(&e)),
        }};
        let n = message.len().min(len - 1);
        out[..n].copy_from_slice(&message.as_bytes()[..n]);
        out[n] = 0;
        if n < message.len() {{ Err(BUFFER_TOO_SMALL) }} else if status == OK {{ Ok(()) }} else {{ Err(status) }}
    }})
}}
"#,
        count = STATUSES.len(),
    )
}

/// The beam a parameter belongs to, if any.
pub(crate) fn beam_of(param: Param) -> Option<usize> {
    match param {
        Param::BeamRoot { beam, .. }
        | Param::BeamLength { beam }
        | Param::BeamMass { beam }
        | Param::BeamStiffness { beam, .. }
        | Param::TipMass { beam }
        | Param::TipInertia { beam }
        | Param::TipAxialInertia { beam }
        | Param::BeamDamping { beam } => Some(beam),
        _ => None,
    }
}

/// The modal appendage a parameter belongs to, if any.
pub(crate) fn modal_of(param: Param) -> Option<usize> {
    match param {
        Param::ModalAttach { modal, .. } | Param::ModalDamping { modal } => Some(modal),
        _ => None,
    }
}

/// The parameters of beam `b` that the model accepts at one value only ([`Requirement`]),
/// named as fields of one beam (`length`, `root[1]`): those its tip body fixes, with their
/// values, and the structural zeros.
pub(crate) fn fixed_beam_fields(spec: &Spec, b: usize) -> (Vec<(String, f64)>, Vec<String>) {
    fixed_fields(spec, |p| beam_of(p) == Some(b))
}

/// The structural zeros of modal appendage `m`, named as fields of one `ModalParams`
/// (`attach[0]`); the model fixes no other of its parameters.
pub(crate) fn fixed_modal_fields(spec: &Spec, m: usize) -> Vec<String> {
    fixed_fields(spec, |p| modal_of(p) == Some(m)).1
}

/// The parameters `of` selects that the model accepts at one value only, named as fields of
/// their appendage: those fixed at their spec value, with it, and the structural zeros.
fn fixed_fields(spec: &Spec, of: impl Fn(Param) -> bool) -> (Vec<(String, f64)>, Vec<String>) {
    let (mut values, mut zeros) = (Vec::new(), Vec::new());
    for param in Param::all(spec) {
        if !of(param) {
            continue;
        }
        let structural = param.zero_is_structural() && param.value(spec) == 0.0;
        let field = param.field();
        let field = field
            .split_once('.')
            .map_or(field.clone(), |(_, f)| f.to_string());
        match param.requirement(spec, structural) {
            Requirement::StructuralZero => zeros.push(field),
            Requirement::SpecValue(bits) => values.push((field, f64::from_bits(bits))),
            _ => {}
        }
    }
    (values, zeros)
}

/// The header's comment on the beam parameters that `NAME_new` requires at a fixed value:
/// structural zeros and those fixed by a tip body, by beam, as C fields.
fn fixed_beam_parameters(spec: &Spec, p: &str) -> String {
    let mut lines = Vec::new();
    for (b, beam) in spec.beams.iter().enumerate() {
        let (values, zeros) = fixed_beam_fields(spec, b);
        let values: Vec<String> = values
            .iter()
            .map(|(field, v)| format!("{field} = {v:?}"))
            .collect();
        let mut parts = Vec::new();
        if !values.is_empty() {
            parts.push(format!("fixed by its tip body: {}", values.join(", ")));
        }
        if !zeros.is_empty() {
            parts.push(format!("structural zeros: {}", zeros.join(", ")));
        }
        if !parts.is_empty() {
            lines.push(format!(
                "   beams[{b}] ({}): {}",
                beam.name,
                parts.join("; ")
            ));
        }
    }
    if lines.is_empty() {
        return format!(
            "/* Every beam parameter may be changed (within its range, else {p}_NON_PHYSICAL). */\n"
        );
    }
    format!(
        "/* The beam parameters that {n}_new accepts only at these values ({p}_FIXED_PARAMETER \
         otherwise;\n   the others within their range, else {p}_NON_PHYSICAL):\n{} */\n",
        lines.join("\n"),
        n = spec.name
    )
}

/// The header's comment on the modal-appendage parameters that `NAME_new` requires at a fixed
/// value: the structural zeros, by appendage, as C fields.
fn fixed_modal_parameters(spec: &Spec, p: &str) -> String {
    let mut lines = Vec::new();
    for (m, modal) in spec.modals.iter().enumerate() {
        let zeros = fixed_modal_fields(spec, m);
        if !zeros.is_empty() {
            lines.push(format!(
                "   modals[{m}] ({}): structural zeros: {}",
                modal.name,
                zeros.join(", ")
            ));
        }
    }
    if lines.is_empty() {
        return format!(
            "/* Every modal-appendage parameter may be changed (within its range, else \
             {p}_NON_PHYSICAL). */\n"
        );
    }
    format!(
        "/* The modal-appendage parameters that {n}_new accepts only at 0 ({p}_FIXED_PARAMETER \
         otherwise;\n   the others within their range, else {p}_NON_PHYSICAL):\n{} */\n",
        lines.join("\n"),
        n = spec.name
    )
}

/// The C99 header `NAME.h`.
pub fn header(spec: &Spec, has_jacobians: bool, command: &str) -> String {
    let n = &spec.name;
    let p = prefix(n);
    let layout = spec.layout();
    let mut h = String::new();
    let beams = if spec.beams.is_empty() {
        String::new()
    } else {
        format!(" and {} Euler-Bernoulli beam(s)", spec.beams.len())
    };
    let beams = if spec.modals.is_empty() {
        beams
    } else {
        format!(
            "{beams} and {} appendage(s) from finite-element modal data",
            spec.modals.len()
        )
    };
    let _ = writeln!(
        h,
        "/* {n}.h: C interface of the model `{n}` (rigid body with {} Kirchhoff plate(s){beams}, \
         {} modal coordinates).\n * Generated by `{command}`; do not edit. Self-contained C99. \
         Every function returns a status\n * ({p}_OK = 0 on success, see {n}_error_message); \
         arrays are caller-owned, of the sizes\n * given below. Only {n}_new allocates (free \
         with {n}_free). */",
        spec.plates.len(),
        spec.modal_count()
    );
    let _ = writeln!(h, "#ifndef {p}_H\n#define {p}_H\n\n#include <stddef.h>\n");
    let _ = writeln!(h, "#ifdef __cplusplus\nextern \"C\" {{\n#endif\n");
    let _ = writeln!(
        h,
        "/* Sizes: the state X has {p}_DIM = 12 + 2 N numbers, N = {p}_MODES. */"
    );
    let _ = writeln!(h, "#define {p}_DIM {}", layout.dim);
    let _ = writeln!(h, "#define {p}_MODES {}", layout.modal);
    let _ = writeln!(h, "#define {p}_PLATES {}", spec.plates.len());
    if !spec.beams.is_empty() {
        let _ = writeln!(h, "#define {p}_BEAMS {}", spec.beams.len());
    }
    if !spec.modals.is_empty() {
        let _ = writeln!(h, "#define {p}_MODALS {}", spec.modals.len());
    }
    let _ = writeln!(
        h,
        "/* 1 when the Jacobian functions are part of the interface. */\n#define {p}_JACOBIANS {}\n",
        u8::from(has_jacobians)
    );
    let _ = writeln!(
        h,
        "/* State layout: X = (g~11..g~33, w1..w3, q_1..q_N, qdot_1..qdot_N), G = g~ + Id. */"
    );
    for (what, at) in [
        ("ATTITUDE", layout.attitude),
        ("RATE", layout.rate),
        ("DEFLECTION", layout.deflection),
        ("DEFLECTION_RATE", layout.deflection_rate),
    ] {
        let _ = writeln!(h, "#define {p}_{what} {at}");
    }
    let _ = writeln!(
        h,
        "/* One index per coordinate; q_<plate>_<m>_<n> is the modal amplitude of mode (m, n) of \
         plate <plate> (from 1). */"
    );
    if !spec.beams.is_empty() {
        let _ = writeln!(
            h,
            "/* The appendages are numbered plates first, then beams: q_<a>_e2_<k> and \
             q_<a>_e3_<k> are the amplitudes\n   of mode k of the beam numbered <a> bending \
             along its axis e'2 and e'3 (the plates' modes of a Ritz basis,\n   edges not all \
             simply supported, are q_<a>_<k>, k by frequency). */"
        );
    }
    if !spec.modals.is_empty() {
        let _ = writeln!(
            h,
            "/* The appendages from finite-element modal data are numbered after the plates and \
             beams: q_<a>_<k> is the\n   amplitude of mode k (in the data's order) of the \
             appendage numbered <a>. */"
        );
    }
    for (i, name) in spec.state_names().iter().enumerate() {
        let _ = writeln!(h, "#define {p}_X_{} {i}", name.to_ascii_uppercase());
    }
    let _ = writeln!(h, "\n/* Formulations (the `formulation` of {n}_params). */");
    let _ = writeln!(h, "#define {p}_FORMULATION_PAPER 0");
    let _ = writeln!(h, "#define {p}_FORMULATION_CONSISTENT 1\n");
    let _ = writeln!(h, "/* Statuses. */");
    for (i, (id, message)) in STATUSES.iter().enumerate() {
        let _ = writeln!(
            h,
            "#define {p}_{id} {i} /* {} */",
            status_text(spec, id, message)
        );
    }
    let _ = writeln!(h);
    if !spec.plates.is_empty() {
        let _ = writeln!(
            h,
            "/* One plate: sides l1, l2; offset d in the plate frame; area density rho; stiffness a;\n   \
             damping: the modal damping ratio, or the factor on the per-mode ratios. */\n\
             typedef struct {n}_plate_params {{\n    double size[2];\n    double offset[3];\n    \
             double density;\n    double stiffness;\n    double damping;\n}} {n}_plate_params;\n"
        );
    }
    if !spec.beams.is_empty() {
        let _ = writeln!(
            h,
            "/* One beam, cantilevered at its root, free at its tip: root r_b in body coordinates; \
             length l;\n   mass per length m'; bending stiffness EI2 (deflection along e'2), \
             EI3; tip body: mass m_t, rotary\n   inertia j_t about the axes normal to the beam, \
             j_1 about its axis; damping: the modal damping ratio,\n   or the factor on the \
             per-mode ratios. */\n\
             typedef struct {n}_beam_params {{\n    double root[3];\n    double length;\n    \
             double mass_per_length;\n    double bending_stiffness[2];\n    double tip_mass;\n    \
             double tip_inertia;\n    double tip_axial_inertia;\n    double damping;\n}} \
             {n}_beam_params;\n"
        );
        let _ = writeln!(h, "{}", fixed_beam_parameters(spec, &p));
    }
    if !spec.modals.is_empty() {
        let _ = writeln!(
            h,
            "/* One appendage from finite-element modal data: attach, its interface point A in \
             body coordinates;\n   damping: the factor on its modes' damping ratios (the modal \
             data and the frame are constants\n   of the model). */\n\
             typedef struct {n}_modal_params {{\n    double attach[3];\n    double damping;\n}} \
             {n}_modal_params;\n"
        );
        let _ = writeln!(h, "{}", fixed_modal_parameters(spec, &p));
    }
    let mut plates = if spec.plates.is_empty() {
        String::new()
    } else {
        format!("    {n}_plate_params plates[{p}_PLATES]; /* in state order */\n")
    };
    if !spec.beams.is_empty() {
        plates.push_str(&format!(
            "    {n}_beam_params beams[{p}_BEAMS]; /* in state order, after the plates */\n"
        ));
    }
    if !spec.modals.is_empty() {
        plates.push_str(&format!(
            "    {n}_modal_params modals[{p}_MODALS]; /* in state order, after the plates and \
             beams */\n"
        ));
    }
    let names: Vec<&str> = spec.plates.iter().map(|q| q.name.as_str()).collect();
    let beam_names = if spec.beams.is_empty() {
        String::new()
    } else {
        let names: Vec<&str> = spec.beams.iter().map(|b| b.name.as_str()).collect();
        format!("; beams: {}", names.join(", "))
    };
    let beam_names = if spec.modals.is_empty() {
        beam_names
    } else {
        let names: Vec<&str> = spec.modals.iter().map(|m| m.name.as_str()).collect();
        format!("{beam_names}; modal appendages: {}", names.join(", "))
    };
    let _ = writeln!(
        h,
        "/* The physical parameters and gains (plates: {}{beam_names}). Fill with \
         {n}_params_default. */\n\
         typedef struct {n}_params {{\n    int formulation; /* {p}_FORMULATION_* */\n    \
         double inertia[3]; /* I1, I2, I3 */\n    double k; /* feedback gain */\n    \
         double alpha[3]; /* attitude weights */\n{plates}}} {n}_params;\n",
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    );
    let _ = writeln!(
        h,
        "/* The model with its constants for one set of parameters (opaque). */\n\
         typedef struct {n}_model {n}_model;\n"
    );
    let decls = [
        (
            "int",
            "params_default",
            "{n}_params *out",
            "Fills out with the spec's parameters.",
        ),
        (
            "int",
            "new",
            "const {n}_params *params, {n}_model **out",
            "Builds the model (*out = NULL on failure; then see {n}_describe_params).",
        ),
        (
            "void",
            "free",
            "{n}_model *model",
            "Frees a model of {n}_new (NULL is ignored).",
        ),
        (
            "int",
            "rhs",
            "const {n}_model *model, const double x[{p}_DIM], const double f[3], double dx[{p}_DIM]",
            "dx = Phi(X) under the torque f.",
        ),
        (
            "int",
            "control",
            "const {n}_model *model, const double x[{p}_DIM], double f[3]",
            "f = G(X), the feedback -k w + w x K + tau.",
        ),
        (
            "int",
            "closed_loop",
            "const {n}_model *model, const double x[{p}_DIM], double dx[{p}_DIM]",
            "dx = Phi(X) with f = G(X).",
        ),
        (
            "int",
            "lyapunov",
            "const {n}_model *model, const double x[{p}_DIM], double *v",
            "*v = V(X), the Lyapunov functional.",
        ),
    ];
    let jac_decls = [
        (
            "int",
            "closed_loop_jacobian",
            "const {n}_model *model, const double x[{p}_DIM], double *jac",
            "jac (row-major {p}_DIM x {p}_DIM) = d closed_loop / dX.",
        ),
        (
            "int",
            "rhs_jacobian_state",
            "const {n}_model *model, const double x[{p}_DIM], const double f[3], double *jac",
            "jac (row-major {p}_DIM x {p}_DIM) = d rhs / dX.",
        ),
        (
            "int",
            "rhs_jacobian_torque",
            "const {n}_model *model, const double x[{p}_DIM], const double f[3], double *jac",
            "jac (row-major {p}_DIM x 3) = d rhs / df.",
        ),
    ];
    let tail = [
        (
            "const char *",
            "error_message",
            "int status",
            "The text of a status (static storage).",
        ),
        (
            "int",
            "describe_params",
            "const {n}_params *params, char *buf, size_t len",
            "Writes {n}_new's message for params into buf (NUL-terminated; empty when accepted);\n   returns the status {n}_new gives them, or {p}_BUFFER_TOO_SMALL.",
        ),
    ];
    let jacs: &[_] = if has_jacobians { &jac_decls } else { &[] };
    for (ret, f, args, doc) in decls.iter().chain(jacs).chain(&tail) {
        let fill = |s: &str| s.replace("{n}", n).replace("{p}", &p);
        let space = if ret.ends_with('*') { "" } else { " " };
        let _ = writeln!(
            h,
            "/* {} */\n{ret}{space}{n}_{f}({});\n",
            fill(doc),
            fill(args)
        );
    }
    let _ = writeln!(h, "#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {p}_H */");
    h
}
