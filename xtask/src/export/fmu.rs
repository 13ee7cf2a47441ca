//! The FMU export: an FMI 2.0 Model Exchange unit. A wrapper crate (`cdylib`) implements the
//! FMI 2.0 C functions around the emitted module, and `modelDescription.xml` declares its
//! variables; both are zipped into `<name>.fmu` (`binaries/linux64/<name>.so`).
//!
//! Variables (value references in this order, one per line of `modelDescription.xml`):
//! - the `12 + 2N` states `x`, named as the state layout (`g11`, ..., `qdot_2_1_1`), with the
//!   start values of `cargo xtask simulate` (the paper's `X(0)`);
//! - their derivatives `der(g11)`, ...;
//! - every runtime parameter of `Params`, named as `cargo xtask sweep` names them (`inertia.1`,
//!   `k`, `alpha.2`, `plate-1.size.1`, ..., and for a beam `boom-1.root.3`, `boom-1.length`,
//!   `boom-1.mass_per_length`, `boom-1.bending_stiffness.2`, `boom-1.tip_mass`, ...), start
//!   value the spec's, and the Integer parameter `formulation` (0 paper, 1 consistent). The
//!   parameters a model fixes (structural zeros, a plate side of a Ritz basis, the length,
//!   mass per length and tip body of a beam with a tip body) are declared like the others; a
//!   beam's say so in their description. An appendage from finite-element modal data has
//!   `mast.attach.1..3` (its interface point) and `mast.damping`, their structural zeros
//!   saying so too;
//! - the inputs `disturbance.1..3`, an external torque added to the feedback;
//! - the outputs `norm` (`||X||`), `lyapunov` (`V(X)`) and `torque.1..3` (the feedback `G(X)`).
//!
//! The derivatives are `Phi(X, G(X) + disturbance)`. Parameters take effect when they are
//! set (the model is rebuilt before the next evaluation); values that `Model::new` refuses
//! make the next call fail with `fmi2Error` and the model's message in the log. Every other
//! refusal logs its reason too, through the importer's logger: a value outside its range
//! (`formulation = 7`), a value reference that is no variable of the kind asked for or that
//! cannot be set, a NULL array, a Boolean or String access (there are none), an unsupported
//! function, an instantiation for another kind or GUID, and a panic inside the model.

use derive::params::{Param, Requirement};
use model_spec::Spec;
use std::fmt::Write as _;

/// The XML-escaped text.
fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A stable GUID of the model, from fingerprints of its emitted module.
pub fn guid(module: &str) -> String {
    let h = crate::workspace::fingerprint(module.as_bytes());
    let g = crate::workspace::fingerprint(format!("{h}{module}").as_bytes());
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &g[0..4],
        &g[4..16]
    )
}

/// What the description of a beam or modal-appendage parameter adds when the model accepts one value only (any
/// other makes the next evaluation fail with the model's message, as for a fixed plate
/// parameter): a structural zero, or a value its tip body fixes. Empty otherwise, and for
/// every parameter that is not a beam's (whose descriptions stay as they were).
fn fixed_note(spec: &Spec, p: Param) -> &'static str {
    if super::c::beam_of(p).is_none() && super::c::modal_of(p).is_none() {
        return "";
    }
    let structural = p.zero_is_structural() && p.value(spec) == 0.0;
    match p.requirement(spec, structural) {
        Requirement::StructuralZero => " (a structural zero of this model: only 0 is accepted)",
        Requirement::SpecValue(_) => {
            " (fixed at the spec's value: the beam's modes were computed for its tip body)"
        }
        _ => "",
    }
}

/// `modelDescription.xml`.
pub fn model_description(spec: &Spec, guid: &str, command: &str) -> String {
    let n = &spec.name;
    let dim = spec.dim();
    let names = spec.state_names();
    let x0 = dynamics::study::paper_initial_state(dim);
    let params = derive::params::Param::all(spec);
    let mut v = String::new();
    let mut index = 0usize;
    let mut next = |v: &mut String, line: String| {
        index += 1;
        let _ = writeln!(v, "    <!-- {index} -->\n{line}");
        index
    };
    let mut derivatives = Vec::new();
    for (i, name) in names.iter().enumerate() {
        next(
            &mut v,
            format!(
                "    <ScalarVariable name=\"{}\" valueReference=\"{i}\" causality=\"local\" \
                 variability=\"continuous\" initial=\"exact\">\n      <Real start=\"{:?}\"/>\n    </ScalarVariable>",
                xml(name),
                x0[i]
            ),
        );
    }
    for (i, name) in names.iter().enumerate() {
        let at = next(
            &mut v,
            format!(
                "    <ScalarVariable name=\"der({})\" valueReference=\"{}\" causality=\"local\" \
                 variability=\"continuous\" initial=\"calculated\">\n      <Real derivative=\"{}\"/>\n    </ScalarVariable>",
                xml(name),
                dim + i,
                i + 1
            ),
        );
        derivatives.push(at);
    }
    for (j, p) in params.iter().enumerate() {
        let description = format!("{}{}", p.describe(spec), fixed_note(spec, *p));
        next(
            &mut v,
            format!(
                "    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" \
                 causality=\"parameter\" variability=\"tunable\" initial=\"exact\">\n      <Real start=\"{:?}\"/>\n    </ScalarVariable>",
                xml(&p.path(spec)),
                2 * dim + j,
                xml(&description),
                p.value(spec)
            ),
        );
    }
    let formulation = match spec.formulation {
        model_spec::Formulation::Paper => 0,
        model_spec::Formulation::Consistent => 1,
    };
    next(
        &mut v,
        format!(
            "    <ScalarVariable name=\"formulation\" valueReference=\"0\" description=\"0: A = L \
             (paper), 1: A = S (consistent)\" causality=\"parameter\" variability=\"fixed\" \
             initial=\"exact\">\n      <Integer start=\"{formulation}\" min=\"0\" max=\"1\"/>\n    </ScalarVariable>"
        ),
    );
    let first_input = 2 * dim + params.len();
    for i in 0..3 {
        next(
            &mut v,
            format!(
                "    <ScalarVariable name=\"disturbance.{}\" valueReference=\"{}\" description=\"external \
                 torque about e{}, added to the feedback\" causality=\"input\" variability=\"continuous\">\n      <Real start=\"0.0\"/>\n    </ScalarVariable>",
                i + 1,
                first_input + i,
                i + 1
            ),
        );
    }
    let first_output = first_input + 3;
    let mut outputs = Vec::new();
    for (k, (name, what)) in [
        ("norm", "||X||"),
        ("lyapunov", "the Lyapunov functional V(X)"),
        ("torque.1", "feedback torque G(X) about e1"),
        ("torque.2", "feedback torque G(X) about e2"),
        ("torque.3", "feedback torque G(X) about e3"),
    ]
    .iter()
    .enumerate()
    {
        outputs.push(next(
            &mut v,
            format!(
                "    <ScalarVariable name=\"{name}\" valueReference=\"{}\" description=\"{}\" \
                 causality=\"output\" variability=\"continuous\" initial=\"calculated\">\n      <Real/>\n    </ScalarVariable>",
                first_output + k,
                xml(what)
            ),
        ));
    }
    let unknowns = |list: &[usize]| -> String {
        list.iter()
            .map(|i| format!("      <Unknown index=\"{i}\"/>\n"))
            .collect()
    };
    let initial: Vec<usize> = derivatives.iter().chain(&outputs).copied().collect();
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="{n}"
  guid="{guid}"
  description="Rigid body with {plates} Kirchhoff plate(s){beams} ({modes} modal coordinates) under the stabilising feedback, derived and emitted by the plates toolchain"
  generationTool="plates: {tool}"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="{n}" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>
  <DefaultExperiment startTime="0.0" stopTime="40.0" tolerance="1e-9"/>
  <ModelVariables>
{v}  </ModelVariables>
  <ModelStructure>
    <Outputs>
{outputs}    </Outputs>
    <Derivatives>
{derivatives}    </Derivatives>
    <InitialUnknowns>
{initial}    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#,
        plates = spec.plates.len(),
        beams = if spec.beams.is_empty() {
            String::new()
        } else {
            format!(" and {} Euler-Bernoulli beam(s)", spec.beams.len())
        } + &if spec.modals.is_empty() {
            String::new()
        } else {
            format!(
                " and {} appendage(s) from finite-element modal data",
                spec.modals.len()
            )
        },
        modes = spec.modal_count(),
        tool = xml(command),
        outputs = unknowns(&outputs),
        derivatives = unknowns(&derivatives),
        initial = unknowns(&initial),
    )
}

/// `src/lib.rs` of the FMU's wrapper crate.
pub fn wrapper(spec: &Spec) -> String {
    let dim = spec.dim();
    let params = derive::params::Param::all(spec);
    let set_arms: String = params
        .iter()
        .enumerate()
        .map(|(j, p)| {
            format!(
                "            {} => self.params.{} = v,\n",
                2 * dim + j,
                p.field()
            )
        })
        .collect();
    let get_arms: String = params
        .iter()
        .enumerate()
        .map(|(j, p)| {
            format!(
                "            {} => self.params.{},\n",
                2 * dim + j,
                p.field()
            )
        })
        .collect();
    let first_input = 2 * dim + params.len();
    let first_output = first_input + 3;
    format!(
        r##"//! FMI 2.0 Model Exchange interface of the model `{name}`, written by
//! `cargo xtask export --to fmu` around the emitted module (`model.rs`). Do not edit.
#![allow(dead_code, non_snake_case, clippy::all)]

mod model;

use core::ffi::{{c_char, c_int, c_uint, c_void}};

type Status = c_int;
const OK: Status = 0;
const ERROR: Status = 3;

const DIM: usize = model::DIM;
const FIRST_INPUT: usize = {first_input};
const FIRST_OUTPUT: usize = {first_output};

/// One instance: the parameters, the model built from them (rebuilt after a change), the
/// time, the state and the disturbance input.
struct Instance {{
    params: model::Params,
    model: Option<model::Model>,
    time: f64,
    x: [f64; DIM],
    disturbance: [f64; 3],
    logger: Option<Logger>,
    environment: *mut c_void,
    name: Vec<u8>,
}}

/// `fmi2CallbackLogger` (variadic in C; called here with a plain "%s" message).
type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...);

/// The first field of `fmi2CallbackFunctions`, the only one used.
#[repr(C)]
pub struct Callbacks {{
    logger: Option<Logger>,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    environment: *mut c_void,
}}

/// `fmi2EventInfo`.
#[repr(C)]
pub struct EventInfo {{
    new_discrete_states_needed: c_int,
    terminate_simulation: c_int,
    nominals_changed: c_int,
    values_changed: c_int,
    next_event_time_defined: c_int,
    next_event_time: f64,
}}

/// Sends `message` to the importer's `logger` (if any) as an error of the instance `name`
/// (NUL-terminated). The message is the format string itself, its `%` doubled, with no
/// further arguments: an importer that prints the format as it is (FMPy) shows the text, and
/// one that formats it (as the standard says) shows the same.
fn emit(logger: Option<Logger>, environment: *mut c_void, name: &[u8], message: &str) {{
    if let Some(logger) = logger {{
        // A NUL inside the message would cut it short; none of ours has one.
        let mut text: Vec<u8> = message
            .replace('%', "%%")
            .bytes()
            .filter(|&b| b != 0)
            .collect();
        text.push(0);
        // SAFETY: the logger is the importer's; the strings are NUL-terminated, and the format
        // has no conversions (every `%` is doubled).
        unsafe {{
            logger(
                environment,
                name.as_ptr() as *const c_char,
                ERROR,
                b"error\0".as_ptr() as *const c_char,
                text.as_ptr() as *const c_char,
            );
        }}
    }}
}}

impl Instance {{
    fn log(&self, message: &str) {{
        emit(self.logger, self.environment, &self.name, message);
    }}

    /// Logs why a call is refused and gives the status that refuses it.
    fn refuse(&self, message: &str) -> Status {{
        self.log(message);
        ERROR
    }}

    /// The model of the current parameters, built if they changed.
    fn model(&mut self) -> Result<&model::Model, Status> {{
        if self.model.is_none() {{
            match model::Model::new(&self.params) {{
                Ok(m) => self.model = Some(m),
                Err(e) => {{
                    self.log(&e.to_string());
                    return Err(ERROR);
                }}
            }}
        }}
        self.model.as_ref().ok_or(ERROR)
    }}

    fn get_real(&mut self, vr: usize) -> Result<f64, Status> {{
        if vr < DIM {{
            return Ok(self.x[vr]);
        }}
        if vr < 2 * DIM {{
            let (x, d) = (self.x, self.disturbance);
            let m = self.model()?;
            let g = m.control(&x);
            let f = [g[0] + d[0], g[1] + d[1], g[2] + d[2]];
            return Ok(m.rhs(&x, &f)[vr - DIM]);
        }}
        if vr >= FIRST_INPUT && vr < FIRST_OUTPUT {{
            return Ok(self.disturbance[vr - FIRST_INPUT]);
        }}
        if vr >= FIRST_OUTPUT && vr < FIRST_OUTPUT + 5 {{
            let x = self.x;
            return Ok(match vr - FIRST_OUTPUT {{
                0 => x.iter().map(|v| v * v).sum::<f64>().sqrt(),
                1 => self.model()?.lyapunov(&x),
                k => self.model()?.control(&x)[k - 2],
            }});
        }}
        Ok(match vr {{
{get_arms}            _ => {{
                return Err(self.refuse(&format!(
                    "fmi2GetReal: no Real variable has the value reference {{vr}}"
                )));
            }}
        }})
    }}

    fn set_real(&mut self, vr: usize, v: f64) -> Result<(), Status> {{
        if vr < DIM {{
            self.x[vr] = v;
            return Ok(());
        }}
        if vr >= FIRST_INPUT && vr < FIRST_OUTPUT {{
            self.disturbance[vr - FIRST_INPUT] = v;
            return Ok(());
        }}
        match vr {{
{set_arms}            _ => {{
                let what = if vr < 2 * DIM {{
                    "it is a derivative, which the model computes"
                }} else if (FIRST_OUTPUT..FIRST_OUTPUT + 5).contains(&vr) {{
                    "it is an output, which the model computes"
                }} else {{
                    "no Real variable has it"
                }};
                return Err(self.refuse(&format!(
                    "fmi2SetReal: the value reference {{vr}} cannot be set ({{what}}; value {{v}})"
                )));
            }}
        }}
        self.model = None;
        Ok(())
    }}
}}

/// Runs `f` on the instance, a panic becoming `fmi2Error`.
fn with(c: *mut c_void, f: impl FnOnce(&mut Instance) -> Result<(), Status>) -> Status {{
    // SAFETY: `c` is an instance of fmi2Instantiate (or NULL).
    let Some(instance) = (unsafe {{ (c as *mut Instance).as_mut() }}) else {{
        return ERROR;
    }};
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(&mut *instance))) {{
        Ok(Ok(())) => OK,
        Ok(Err(s)) => s,
        Err(payload) => {{
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "no message".to_string());
            instance.refuse(&format!("a panic inside the model: {{what}}"))
        }}
    }}
}}

/// Refuses a call of a function this FMU does not support, with the reason in the log.
fn unsupported(c: *mut c_void, function: &str) -> Status {{
    with(c, |i| {{
        Err(i.refuse(&format!(
            "{{function}} is not supported by this FMU (canGetAndSetFMUstate, \
             canSerializeFMUstate and providesDirectionalDerivative are false)"
        )))
    }})
}}

/// The slices of a get or set call, or the refusal of a NULL array (with the reason logged).
unsafe fn arrays<'a, T, U>(
    i: &Instance,
    function: &str,
    vr: *const T,
    values: *mut U,
    n: usize,
) -> Result<(&'a [T], &'a mut [U]), Status> {{
    match unsafe {{ (slice(vr, n), slice_mut(values, n)) }} {{
        (Ok(vr), Ok(values)) => Ok((vr, values)),
        _ => Err(i.refuse(&format!(
            "{{function}}: a NULL array of value references or values for {{n}} values"
        ))),
    }}
}}

unsafe fn slice<'a, T>(p: *const T, n: usize) -> Result<&'a [T], Status> {{
    if n == 0 {{
        return Ok(&[]);
    }}
    if p.is_null() {{
        return Err(ERROR);
    }}
    Ok(unsafe {{ core::slice::from_raw_parts(p, n) }})
}}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Result<&'a mut [T], Status> {{
    if n == 0 {{
        return Ok(&mut []);
    }}
    if p.is_null() {{
        return Err(ERROR);
    }}
    Ok(unsafe {{ core::slice::from_raw_parts_mut(p, n) }})
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {{
    b"default\0".as_ptr() as *const c_char
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {{
    b"2.0\0".as_ptr() as *const c_char
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetDebugLogging(c: *mut c_void, _on: c_int, _n: usize, _categories: *const *const c_char) -> Status {{
    with(c, |_| Ok(()))
}}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    name: *const c_char,
    kind: c_int,
    guid: *const c_char,
    _resources: *const c_char,
    callbacks: *const Callbacks,
    _visible: c_int,
    _logging: c_int,
) -> *mut c_void {{
    // Model Exchange only (fmi2ModelExchange = 0), and only this model.
    let guid_ok = !guid.is_null()
        && unsafe {{ core::ffi::CStr::from_ptr(guid) }}.to_bytes() == b"{guid}";
    let mut label = if name.is_null() {{
        b"{name}".to_vec()
    }} else {{
        unsafe {{ core::ffi::CStr::from_ptr(name) }}.to_bytes().to_vec()
    }};
    label.push(0);
    let (logger, environment) = match unsafe {{ callbacks.as_ref() }} {{
        Some(cb) => (cb.logger, cb.environment),
        None => (None, core::ptr::null_mut()),
    }};
    if kind != 0 {{
        emit(logger, environment, &label, &format!(
            "fmi2Instantiate: this FMU is for Model Exchange (fmi2Type 0) only, asked for {{kind}}"
        ));
        return core::ptr::null_mut();
    }}
    if !guid_ok {{
        emit(logger, environment, &label, "fmi2Instantiate: the GUID is not this model's ({guid})");
        return core::ptr::null_mut();
    }}
    let instance = Instance {{
        params: model::Params::default(),
        model: None,
        time: 0.0,
        x: [{x0}],
        disturbance: [0.0; 3],
        logger,
        environment,
        name: label,
    }};
    Box::into_raw(Box::new(instance)) as *mut c_void
}}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {{
    if !c.is_null() {{
        drop(unsafe {{ Box::from_raw(c as *mut Instance) }});
    }}
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetupExperiment(c: *mut c_void, _tol_defined: c_int, _tol: f64, start: f64, _stop_defined: c_int, _stop: f64) -> Status {{
    with(c, |i| {{
        i.time = start;
        Ok(())
    }})
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Status {{
    with(c, |_| Ok(()))
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Status {{
    // The parameters are final here: refuse them now if the model does.
    with(c, |i| i.model().map(|_| ()))
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Terminate(c: *mut c_void) -> Status {{
    with(c, |_| Ok(()))
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Reset(c: *mut c_void) -> Status {{
    with(c, |i| {{
        i.params = model::Params::default();
        i.model = None;
        i.time = 0.0;
        i.x = [{x0}];
        i.disturbance = [0.0; 3];
        Ok(())
    }})
}}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(c: *mut c_void, vr: *const c_uint, n: usize, values: *mut f64) -> Status {{
    with(c, |i| {{
        let (vr, values) = unsafe {{ arrays(i, "fmi2GetReal", vr, values, n)? }};
        for (r, v) in vr.iter().zip(values) {{
            *v = i.get_real(*r as usize)?;
        }}
        Ok(())
    }})
}}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(c: *mut c_void, vr: *const c_uint, n: usize, values: *const f64) -> Status {{
    with(c, |i| {{
        let (vr, values) = unsafe {{ arrays(i, "fmi2SetReal", vr, values as *mut f64, n)? }};
        for (r, v) in vr.iter().zip(values) {{
            i.set_real(*r as usize, *v)?;
        }}
        Ok(())
    }})
}}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(c: *mut c_void, vr: *const c_uint, n: usize, values: *mut c_int) -> Status {{
    with(c, |i| {{
        let (vr, values) = unsafe {{ arrays(i, "fmi2GetInteger", vr, values, n)? }};
        for (r, v) in vr.iter().zip(values) {{
            if *r != 0 {{
                return Err(i.refuse(&format!(
                    "fmi2GetInteger: no Integer variable has the value reference {{r}} (the \
                     only one is 0, formulation)"
                )));
            }}
            *v = match i.params.formulation {{
                model::Formulation::Paper => 0,
                model::Formulation::Consistent => 1,
            }};
        }}
        Ok(())
    }})
}}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(c: *mut c_void, vr: *const c_uint, n: usize, values: *const c_int) -> Status {{
    with(c, |i| {{
        let (vr, values) = unsafe {{ arrays(i, "fmi2SetInteger", vr, values as *mut c_int, n)? }};
        for (r, v) in vr.iter().zip(values) {{
            i.params.formulation = match (*r, *v) {{
                (0, 0) => model::Formulation::Paper,
                (0, 1) => model::Formulation::Consistent,
                (0, v) => {{
                    return Err(i.refuse(&format!(
                        "fmi2SetInteger: formulation = {{v}} is refused: expected 0 (paper, \
                         A = L) or 1 (consistent, A = S)"
                    )));
                }}
                (r, v) => {{
                    return Err(i.refuse(&format!(
                        "fmi2SetInteger: no Integer variable has the value reference {{r}} \
                         (value {{v}}; the only one is 0, formulation)"
                    )));
                }}
            }};
            i.model = None;
        }}
        Ok(())
    }})
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetBoolean(c: *mut c_void, _vr: *const c_uint, n: usize, _v: *mut c_int) -> Status {{
    with(c, |i| {{
        if n == 0 {{
            return Ok(());
        }}
        Err(i.refuse("fmi2GetBoolean: this model has no Boolean variables"))
    }})
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetBoolean(c: *mut c_void, _vr: *const c_uint, n: usize, _v: *const c_int) -> Status {{
    with(c, |i| {{
        if n == 0 {{
            return Ok(());
        }}
        Err(i.refuse("fmi2SetBoolean: this model has no Boolean variables"))
    }})
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetString(c: *mut c_void, _vr: *const c_uint, n: usize, _v: *mut *const c_char) -> Status {{
    with(c, |i| {{
        if n == 0 {{
            return Ok(());
        }}
        Err(i.refuse("fmi2GetString: this model has no String variables"))
    }})
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetString(c: *mut c_void, _vr: *const c_uint, n: usize, _v: *const *const c_char) -> Status {{
    with(c, |i| {{
        if n == 0 {{
            return Ok(());
        }}
        Err(i.refuse("fmi2SetString: this model has no String variables"))
    }})
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetFMUstate(c: *mut c_void, _s: *mut *mut c_void) -> Status {{
    unsupported(c, "fmi2GetFMUstate")
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetFMUstate(c: *mut c_void, _s: *mut c_void) -> Status {{
    unsupported(c, "fmi2SetFMUstate")
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2FreeFMUstate(c: *mut c_void, _s: *mut *mut c_void) -> Status {{
    unsupported(c, "fmi2FreeFMUstate")
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SerializedFMUstateSize(c: *mut c_void, _s: *mut c_void, _n: *mut usize) -> Status {{
    unsupported(c, "fmi2SerializedFMUstateSize")
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SerializeFMUstate(c: *mut c_void, _s: *mut c_void, _b: *mut c_char, _n: usize) -> Status {{
    unsupported(c, "fmi2SerializeFMUstate")
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2DeSerializeFMUstate(c: *mut c_void, _b: *const c_char, _n: usize, _s: *mut *mut c_void) -> Status {{
    unsupported(c, "fmi2DeSerializeFMUstate")
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _u: *const c_uint,
    _nu: usize,
    _k: *const c_uint,
    _nk: usize,
    _dv: *const f64,
    _df: *mut f64,
) -> Status {{
    unsupported(c, "fmi2GetDirectionalDerivative")
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterEventMode(c: *mut c_void) -> Status {{
    with(c, |_| Ok(()))
}}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: *mut c_void, info: *mut EventInfo) -> Status {{
    with(c, |_| {{
        let info = unsafe {{ info.as_mut() }}.ok_or(ERROR)?;
        *info = EventInfo {{
            new_discrete_states_needed: 0,
            terminate_simulation: 0,
            nominals_changed: 0,
            values_changed: 0,
            next_event_time_defined: 0,
            next_event_time: 0.0,
        }};
        Ok(())
    }})
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterContinuousTimeMode(c: *mut c_void) -> Status {{
    with(c, |_| Ok(()))
}}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(c: *mut c_void, _no_prior: c_int, enter_event: *mut c_int, terminate: *mut c_int) -> Status {{
    with(c, |_| {{
        unsafe {{
            *enter_event.as_mut().ok_or(ERROR)? = 0;
            *terminate.as_mut().ok_or(ERROR)? = 0;
        }}
        Ok(())
    }})
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetTime(c: *mut c_void, t: f64) -> Status {{
    with(c, |i| {{
        i.time = t;
        Ok(())
    }})
}}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: *mut c_void, x: *const f64, n: usize) -> Status {{
    with(c, |i| {{
        if n != DIM {{
            return Err(i.refuse(&format!(
                "fmi2SetContinuousStates: {{n}} values, the model has {{DIM}} states"
            )));
        }}
        let x = unsafe {{ slice(x, n) }}
            .map_err(|_| i.refuse("fmi2SetContinuousStates: a NULL array of states"))?;
        i.x.copy_from_slice(x);
        Ok(())
    }})
}}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetContinuousStates(c: *mut c_void, x: *mut f64, n: usize) -> Status {{
    with(c, |i| {{
        if n != DIM {{
            return Err(i.refuse(&format!(
                "fmi2GetContinuousStates: {{n}} values, the model has {{DIM}} states"
            )));
        }}
        unsafe {{ slice_mut(x, n) }}
            .map_err(|_| i.refuse("fmi2GetContinuousStates: a NULL array of states"))?
            .copy_from_slice(&i.x);
        Ok(())
    }})
}}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDerivatives(c: *mut c_void, dx: *mut f64, n: usize) -> Status {{
    with(c, |i| {{
        if n != DIM {{
            return Err(i.refuse(&format!(
                "fmi2GetDerivatives: {{n}} values, the model has {{DIM}} states"
            )));
        }}
        let out: &mut [f64; DIM] = unsafe {{ slice_mut(dx, n) }}
            .map_err(|_| i.refuse("fmi2GetDerivatives: a NULL array of derivatives"))?
            .try_into()
            .map_err(|_| ERROR)?;
        let (x, d) = (i.x, i.disturbance);
        let m = i.model()?;
        let g = m.control(&x);
        let f = [g[0] + d[0], g[1] + d[1], g[2] + d[2]];
        m.rhs_into(&x, &f, out);
        Ok(())
    }})
}}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetEventIndicators(c: *mut c_void, _z: *mut f64, n: usize) -> Status {{
    with(c, |i| {{
        if n == 0 {{
            return Ok(());
        }}
        Err(i.refuse(&format!(
            "fmi2GetEventIndicators: {{n}} asked for, the model has none"
        )))
    }})
}}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(c: *mut c_void, x: *mut f64, n: usize) -> Status {{
    with(c, |_| {{
        unsafe {{ slice_mut(x, n)? }}.fill(1.0);
        Ok(())
    }})
}}
"##,
        name = spec.name,
        guid = "{GUID}",
        x0 = dynamics::study::paper_initial_state(dim)
            .iter()
            .map(|v| format!("{v:?}"))
            .collect::<Vec<_>>()
            .join(", "),
    )
}
