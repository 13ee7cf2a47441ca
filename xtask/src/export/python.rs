//! The Python export: a wrapper crate with PyO3 and rust-numpy around the emitted module,
//! built into a wheel by maturin; the Python module has the model's name.
//!
//! `Model(**params)` takes the spec's parameters as keywords, each defaulting to the spec's
//! value: `formulation` (`"paper"` or `"consistent"`), `inertia` (3 numbers), `k`, `alpha` (3
//! numbers), and `plates`, a list with one dict per plate (keys `size`, `offset`, `density`,
//! `stiffness`, `damping`, each optional); a model with beams also takes `beams`, one dict per
//! beam (keys `root`, `length`, `mass_per_length`, `bending_stiffness`, `tip_mass`,
//! `tip_inertia`, `tip_axial_inertia`, `damping`, the fields of `BeamParams`, each optional;
//! the docstring names those the model fixes); a model with appendages from finite-element
//! modal data also takes `modals`, one dict per such appendage (keys `attach`, its interface
//! point, and `damping`, the fields of `ModalParams`, each optional; the docstring names the
//! structural zeros). A refused parameter raises `ValueError` with the
//! message of the Rust `Model::new`; a keyword given as `None` keeps the spec's value.
//! `closed_loop(x)`, `rhs(x, f)`, `control(x)`, `lyapunov(x)` and `jacobian(x)` take a state
//! of shape `(dim,)` or a batch `(n, dim)` (with `f` of shape `(3,)` or `(n, 3)`): a float64
//! NumPy array is read as it is (any strides), anything else goes through `numpy.asarray`
//! (lists, float32, integers, ...); complex numbers, strings, other shapes and NaN or infinite
//! entries raise `ValueError` saying why. A batch is evaluated in Rust with the interpreter released and
//! comes back as one array. `dim` and `state_names` describe the state. The module and the
//! class have docstrings written from the spec (its appendages, parameters and their
//! values), and
//! `Model`'s signature shows the keywords with the spec's values.

use model_spec::Spec;

/// `Cargo.toml` of the wrapper crate.
pub fn manifest(spec: &Spec) -> String {
    let name = &spec.name;
    format!(
        "[package]\nname = \"{}-python\"\nversion = \"0.1.0\"\nedition = \"2024\"\npublish = false\n\n\
         [lib]\nname = \"{name}\"\ncrate-type = [\"cdylib\"]\n\n\
         [dependencies]\npyo3 = {{ version = \"0.30\", features = [\"extension-module\"] }}\n\
         numpy = \"0.30\"\n\n[profile.release]\ncodegen-units = 1\n\n[workspace]\n",
        name.replace('_', "-")
    )
}

/// `pyproject.toml` of the wheel.
pub fn pyproject(spec: &Spec) -> String {
    format!(
        "[build-system]\nrequires = [\"maturin>=1.16,<2\"]\nbuild-backend = \"maturin\"\n\n\
         [project]\nname = \"{name}\"\nversion = \"0.1.0\"\n\
         description = \"The model `{name}` (rigid body with Kirchhoff plates{beams}), exported by the plates toolchain\"\n\
         requires-python = \">=3.9\"\ndependencies = [\"numpy\"]\n",
        name = spec.name,
        beams = match (spec.beams.is_empty(), spec.modals.is_empty()) {
            (true, true) => "",
            (false, true) => " and Euler-Bernoulli beams",
            (true, false) => " and appendages from finite-element modal data",
            (false, false) =>
                ", Euler-Bernoulli beams and appendages from finite-element modal data",
        }
    )
}

/// A Python literal of a float (`1.0`, `0.05`, `1e-5`).
fn float(v: f64) -> String {
    format!("{v:?}")
}

/// A Python tuple of floats.
fn floats(v: &[f64]) -> String {
    format!(
        "({})",
        v.iter().map(|v| float(*v)).collect::<Vec<_>>().join(", ")
    )
}

/// The spec's parameters of the plate `i` as the dict `Model(plates=...)` takes.
fn plate_dict(spec: &Spec, i: usize) -> String {
    let p = &spec.plates[i];
    format!(
        "{{\"size\": {}, \"offset\": {}, \"density\": {}, \"stiffness\": {}, \"damping\": {}}}",
        floats(&p.size),
        floats(&p.offset),
        float(p.density),
        float(p.stiffness),
        float(p.damping.scale)
    )
}

/// The spec's parameters of the beam `i` as the dict `Model(beams=...)` takes.
fn beam_dict(spec: &Spec, i: usize) -> String {
    let b = &spec.beams[i];
    format!(
        "{{\"root\": {}, \"length\": {}, \"mass_per_length\": {}, \"bending_stiffness\": {},\n\
         \x20         \"tip_mass\": {}, \"tip_inertia\": {}, \"tip_axial_inertia\": {}, \"damping\": {}}}",
        floats(&b.root),
        float(b.length),
        float(b.mass_per_length),
        floats(&b.bending_stiffness),
        float(b.tip_mass),
        float(b.tip_inertia),
        float(b.tip_axial_inertia),
        float(b.damping.scale)
    )
}

/// The spec's parameters of the modal appendage `i` as the dict `Model(modals=...)` takes.
fn modal_dict(spec: &Spec, i: usize) -> String {
    let m = &spec.modals[i];
    format!(
        "{{\"attach\": {}, \"damping\": {}}}",
        floats(&m.attach),
        float(m.damping.scale)
    )
}

/// What the docstring of `Model` says of the beams' parameters the model fixes, one line per
/// beam that has any (empty when none has).
fn fixed_beams(spec: &Spec) -> String {
    let mut lines = String::new();
    for (b, beam) in spec.beams.iter().enumerate() {
        let (values, zeros) = super::c::fixed_beam_fields(spec, b);
        let mut parts = Vec::new();
        if !values.is_empty() {
            let values: Vec<String> = values.iter().map(|(f, v)| format!("{f} = {v:?}")).collect();
            parts.push(format!("fixed by its tip body: {}", values.join(", ")));
        }
        if !zeros.is_empty() {
            parts.push(format!("structural zeros (only 0): {}", zeros.join(", ")));
        }
        if !parts.is_empty() {
            lines.push_str(&format!("\x20     {}: {}\n", beam.name, parts.join("; ")));
        }
    }
    lines
}

/// `text` as Rust doc comment lines (`///`), which PyO3 makes the docstring.
fn doc_comment(text: &str) -> String {
    text.lines()
        .map(|l| {
            if l.is_empty() {
                "///\n".to_string()
            } else {
                format!("/// {l}\n")
            }
        })
        .collect()
}

/// The docstring of the Python module: what the model is and what the module holds.
fn module_doc(spec: &Spec) -> String {
    let layout = spec.layout();
    let plates: Vec<String> = spec
        .plates
        .iter()
        .map(|p| format!("\x20   {}: {}x{} modes", p.name, p.modes[0], p.modes[1]))
        .collect();
    let name = &spec.name;
    if !spec.modals.is_empty() {
        return module_doc_with_modals(spec, &plates);
    }
    if !spec.beams.is_empty() {
        return module_doc_with_beams(spec, &plates);
    }
    format!(
        "The model {name}: a rigid spacecraft body with {n} elastic Kirchhoff plate{s} under the\n\
         feedback law f = -k w + w x K + tau, exported by the plates toolchain\n\
         (cargo xtask export --to python). Plates, in state order:\n\
         {plates}\n\
         \n\
         The state X has DIM = {dim} coordinates, named in STATE_NAMES: the nine entries\n\
         g11 .. g33 of the attitude, the angular velocity w1 .. w3, the MODES = {modal} modal\n\
         coordinates q (plate by plate), then their rates qdot in the same order.\n\
         \n\
         Contents:\n\
         \x20   Model        the model for one set of parameters; see help({name}.Model)\n\
         \x20   DIM          the state dimension 12 + 2 N\n\
         \x20   MODES        N, the number of modal coordinates\n\
         \x20   STATE_NAMES  the names of the state coordinates, in order\n\
         \n\
         Example (the closed loop from the paper's X(0) for 40 s):\n\
         \x20   import numpy as np\n\
         \x20   from scipy.integrate import solve_ivp\n\
         \x20   import {name}\n\
         \x20   m = {name}.Model(k=1.0)\n\
         \x20   x0 = np.zeros(m.dim); x0[[4, 5, 7, 8]] = [-1, 1, -1, -1]\n\
         \x20   sol = solve_ivp(lambda t, x: m.closed_loop(x), (0, 40), x0, method=\"DOP853\", rtol=1e-10)\n\
         \x20   print(np.linalg.norm(sol.y[:, -1]))\n",
        n = spec.plates.len(),
        s = if spec.plates.len() == 1 { "" } else { "s" },
        plates = plates.join("\n"),
        dim = layout.dim,
        modal = layout.modal,
    )
}

/// The docstring of the Python module of a model with beams (`plates`: the lines of the
/// plates).
fn module_doc_with_beams(spec: &Spec, plates: &[String]) -> String {
    let layout = spec.layout();
    let beams: Vec<String> = spec
        .beams
        .iter()
        .map(|b| {
            format!(
                "\x20   {}: {} + {} modes (bending along e'2, e'3){}",
                b.name,
                b.modes[0],
                b.modes[1],
                if b.has_tip_body() {
                    ", with a tip body"
                } else {
                    ""
                }
            )
        })
        .collect();
    let name = &spec.name;
    let plural = |n: usize| if n == 1 { "" } else { "s" };
    let plates = if plates.is_empty() {
        "\x20   none".to_string()
    } else {
        plates.join("\n")
    };
    format!(
        "The model {name}: a rigid spacecraft body with {n} elastic Kirchhoff plate{s} and {nb}\n\
         Euler-Bernoulli beam{sb} under the feedback law f = -k w + w x K + tau, exported by the\n\
         plates toolchain (cargo xtask export --to python). Plates, in state order:\n\
         {plates}\n\
         Beams, in state order after the plates (cantilevered at the root, free at the tip):\n\
         {beams}\n\
         \n\
         The state X has DIM = {dim} coordinates, named in STATE_NAMES: the nine entries\n\
         g11 .. g33 of the attitude, the angular velocity w1 .. w3, the MODES = {modal} modal\n\
         coordinates q (appendage by appendage: the plates, then the beams, a beam's modes of\n\
         plane e'2 before those of e'3), then their rates qdot in the same order.\n\
         \n\
         Contents:\n\
         \x20   Model        the model for one set of parameters; see help({name}.Model)\n\
         \x20   DIM          the state dimension 12 + 2 N\n\
         \x20   MODES        N, the number of modal coordinates\n\
         \x20   STATE_NAMES  the names of the state coordinates, in order\n\
         \n\
         Example (the closed loop from the paper's X(0) for 40 s):\n\
         \x20   import numpy as np\n\
         \x20   from scipy.integrate import solve_ivp\n\
         \x20   import {name}\n\
         \x20   m = {name}.Model(k=1.0)\n\
         \x20   x0 = np.zeros(m.dim); x0[[4, 5, 7, 8]] = [-1, 1, -1, -1]\n\
         \x20   sol = solve_ivp(lambda t, x: m.closed_loop(x), (0, 40), x0, method=\"DOP853\", rtol=1e-10)\n\
         \x20   print(np.linalg.norm(sol.y[:, -1]))\n",
        n = spec.plates.len(),
        s = plural(spec.plates.len()),
        nb = spec.beams.len(),
        sb = plural(spec.beams.len()),
        beams = beams.join("\n"),
        dim = layout.dim,
        modal = layout.modal,
    )
}

/// The docstring of the Python module of a model with appendages from finite-element modal
/// data (and maybe beams; `plates`: the lines of the plates).
fn module_doc_with_modals(spec: &Spec, plates: &[String]) -> String {
    let layout = spec.layout();
    let name = &spec.name;
    let plural = |n: usize| if n == 1 { "" } else { "s" };
    let plates = if plates.is_empty() {
        "\x20   none".to_string()
    } else {
        plates.join("\n")
    };
    let (beams_intro, beams, beams_order) = if spec.beams.is_empty() {
        (String::new(), String::new(), "")
    } else {
        let lines: Vec<String> = spec
            .beams
            .iter()
            .map(|b| {
                format!(
                    "\x20   {}: {} + {} modes (bending along e'2, e'3){}\n",
                    b.name,
                    b.modes[0],
                    b.modes[1],
                    if b.has_tip_body() {
                        ", with a tip body"
                    } else {
                        ""
                    }
                )
            })
            .collect();
        (
            format!(
                ", {} Euler-Bernoulli beam{}",
                spec.beams.len(),
                plural(spec.beams.len())
            ),
            format!(
                "Beams, in state order after the plates (cantilevered at the root, free at the \
                 tip):\n{}",
                lines.concat()
            ),
            ", then the beams, a beam's modes of plane e'2 before those of e'3",
        )
    };
    let modals: Vec<String> = spec
        .modals
        .iter()
        .map(|m| format!("\x20   {}: {} modes from {}", m.name, m.modes, m.data_file))
        .collect();
    format!(
        "The model {name}: a rigid spacecraft body with {n} elastic Kirchhoff plate{s}{beams_intro}\n\
         and {nm} appendage{sm} from finite-element modal data under the feedback law\n\
         f = -k w + w x K + tau, exported by the plates toolchain (cargo xtask export --to\n\
         python). Plates, in state order:\n\
         {plates}\n\
         {beams}\
         Appendages from modal data, in state order after the plates and beams (each about\n\
         its interface point, its modes in the data's order):\n\
         {modals}\n\
         \n\
         The state X has DIM = {dim} coordinates, named in STATE_NAMES: the nine entries\n\
         g11 .. g33 of the attitude, the angular velocity w1 .. w3, the MODES = {modal} modal\n\
         coordinates q (appendage by appendage: the plates{beams_order}, then the\n\
         appendages from modal data), then their rates qdot in the same order.\n\
         \n\
         Contents:\n\
         \x20   Model        the model for one set of parameters; see help({name}.Model)\n\
         \x20   DIM          the state dimension 12 + 2 N\n\
         \x20   MODES        N, the number of modal coordinates\n\
         \x20   STATE_NAMES  the names of the state coordinates, in order\n\
         \n\
         Example (the closed loop from the paper's X(0) for 40 s):\n\
         \x20   import numpy as np\n\
         \x20   from scipy.integrate import solve_ivp\n\
         \x20   import {name}\n\
         \x20   m = {name}.Model(k=1.0)\n\
         \x20   x0 = np.zeros(m.dim); x0[[4, 5, 7, 8]] = [-1, 1, -1, -1]\n\
         \x20   sol = solve_ivp(lambda t, x: m.closed_loop(x), (0, 40), x0, method=\"DOP853\", rtol=1e-10)\n\
         \x20   print(np.linalg.norm(sol.y[:, -1]))\n",
        n = spec.plates.len(),
        s = plural(spec.plates.len()),
        nm = spec.modals.len(),
        sm = plural(spec.modals.len()),
        modals = modals.join("\n"),
        dim = layout.dim,
        modal = layout.modal,
    )
}

/// The keyword `modals` in the docstring of `Model` (empty without modal appendages).
fn modals_keyword_doc(spec: &Spec) -> String {
    if spec.modals.is_empty() {
        return String::new();
    }
    let names: Vec<&str> = spec.modals.iter().map(|m| m.name.as_str()).collect();
    let dicts: Vec<String> = (0..spec.modals.len())
        .map(|i| {
            format!(
                "\x20       {}{}",
                modal_dict(spec, i),
                if i + 1 < spec.modals.len() { "," } else { "" }
            )
        })
        .collect();
    let mut fixed = String::new();
    for (m, modal) in spec.modals.iter().enumerate() {
        let zeros = super::c::fixed_modal_fields(spec, m);
        if !zeros.is_empty() {
            fixed.push_str(&format!(
                "\x20     {}: structural zeros (only 0): {}\n",
                modal.name,
                zeros.join(", ")
            ));
        }
    }
    let fixed = if fixed.is_empty() {
        String::new()
    } else {
        format!(
            "\x20                the model accepts only these values (else ValueError):\n{fixed}"
        )
    };
    format!(
        "\x20   modals       a list with one dict per appendage from finite-element modal data,\n\
         \x20                in state order ({names}), with the keys attach (3 numbers,\n\
         \x20                the interface point in body coordinates) and damping (the\n\
         \x20                factor on the modes' damping ratios), each optional (None for\n\
         \x20                the spec's appendage or value; the modal data and the frame\n\
         \x20                are constants of the model); spec:\n\
         \x20       [\n{dicts}\n\x20       ]\n\
         {fixed}",
        names = names.join(", "),
        dicts = dicts.join("\n"),
    )
}

/// The keyword `beams` in the docstring of `Model` (empty without beams).
fn beams_keyword_doc(spec: &Spec) -> String {
    if spec.beams.is_empty() {
        return String::new();
    }
    let names: Vec<&str> = spec.beams.iter().map(|b| b.name.as_str()).collect();
    let dicts: Vec<String> = (0..spec.beams.len())
        .map(|i| {
            format!(
                "\x20       {}{}",
                beam_dict(spec, i),
                if i + 1 < spec.beams.len() { "," } else { "" }
            )
        })
        .collect();
    let fixed = fixed_beams(spec);
    let fixed = if fixed.is_empty() {
        String::new()
    } else {
        format!(
            "\x20                the model accepts only these values (else ValueError):\n{fixed}"
        )
    };
    format!(
        "\x20   beams        a list with one dict per beam, in state order ({names}),\n\
         \x20                with the keys root (3 numbers, body coordinates), length,\n\
         \x20                mass_per_length, bending_stiffness (2 numbers: EI2, EI3),\n\
         \x20                tip_mass, tip_inertia, tip_axial_inertia and damping, each\n\
         \x20                optional (None for the spec's beam or value); spec:\n\
         \x20       [\n{dicts}\n\x20       ]\n\
         {fixed}",
        names = names.join(", "),
        dicts = dicts.join("\n"),
    )
}

/// The docstring of the class `Model`: its keywords with the spec's values, its methods and
/// what they accept.
fn class_doc(spec: &Spec, has_jacobians: bool) -> String {
    let name = &spec.name;
    let plate_names: Vec<&str> = spec.plates.iter().map(|p| p.name.as_str()).collect();
    let plates: Vec<String> = (0..spec.plates.len())
        .map(|i| {
            format!(
                "\x20       {}{}",
                plate_dict(spec, i),
                if i + 1 < spec.plates.len() { "," } else { "" }
            )
        })
        .collect();
    let jacobian = if has_jacobians {
        "    jacobian(x)     d closed_loop / dX: shape (dim, dim), or (n, dim, dim)\n"
    } else {
        ""
    };
    format!(
        "The model {name} for one set of parameters.\n\
         \n\
         Model(**params) takes the spec's runtime parameters as keywords; a keyword left out\n\
         (or None) keeps the spec's value:\n\
         \x20   formulation  \"paper\" (A = L, the paper's route) or \"consistent\" (A = S);\n\
         \x20                spec: {formulation:?}\n\
         \x20   inertia      3 numbers I1, I2, I3; spec: {inertia}\n\
         \x20   k            the damping gain, finite and >= 0; spec: {k}\n\
         \x20   alpha        3 attitude weights alpha_1 .. alpha_3; spec: {alpha}\n\
         \x20   plates       a list with one dict per plate, in state order ({plate_names}),\n\
         \x20                with the keys size (2 numbers), offset (3 numbers), density,\n\
         \x20                stiffness and damping, each optional (None for the spec's\n\
         \x20                plate or value); spec:\n\
         \x20       [\n{plates}\n\x20       ]\n\
         {beams}\
         {modals}\
         \n\
         A value the model refuses raises ValueError with the reason; an unknown keyword\n\
         raises TypeError.\n\
         \n\
         The methods take a state x of shape (dim,), or a batch of n states of shape (n, dim):\n\
         a NumPy array or anything NumPy converts to float64 (lists, float32 or integer\n\
         arrays, strided views). The numbers must be finite; complex numbers, strings and\n\
         other shapes raise ValueError saying why. A batch is evaluated without the GIL and\n\
         returns one array.\n\
         \x20   closed_loop(x)  Phi(X) with the feedback torque f = G(X): shape (dim,) or (n, dim)\n\
         \x20   rhs(x, f)       Phi(X) under the torque f, of shape (3,), or (n, 3) with a batch\n\
         \x20   control(x)      the feedback torque G(X): shape (3,) or (n, 3)\n\
         \x20   lyapunov(x)     the Lyapunov functional V(X): a float, or shape (n,)\n\
         {jacobian}\
         \x20   dim, state_names  the state dimension and the names of its coordinates\n\
         \n\
         Example:\n\
         \x20   m = {name}.Model(k=5.0, plates=[{{\"density\": 1.2}}{others}]{beam_example})\n\
         \x20   m.closed_loop(np.zeros(m.dim))\n",
        formulation = spec.formulation.as_str(),
        inertia = floats(&spec.body.inertia),
        k = float(spec.control.k),
        alpha = floats(&spec.control.alpha),
        plate_names = plate_names.join(", "),
        plates = plates.join("\n"),
        others = ", {}".repeat(spec.plates.len().saturating_sub(1)),
        beams = beams_keyword_doc(spec),
        modals = modals_keyword_doc(spec),
        beam_example = match spec.beams.first() {
            None => String::new(),
            Some(b) => format!(
                ",\n{}beams=[{{\"bending_stiffness\": {}}}{}]",
                " ".repeat(4 + "m = .Model(".len() + name.len()),
                floats(&b.bending_stiffness.map(|v| 2.0 * v)),
                ", {}".repeat(spec.beams.len() - 1)
            ),
        } + &match spec.modals.first() {
            None => String::new(),
            Some(m) => format!(
                ",\n{}modals=[{{\"damping\": {}}}{}]",
                " ".repeat(4 + "m = .Model(".len() + name.len()),
                float(2.0 * m.damping.scale),
                ", {}".repeat(spec.modals.len() - 1)
            ),
        },
    )
}

/// The `text_signature` of `Model`: the keywords with the spec's values (`plates=None`: the
/// spec's plates).
fn signature(spec: &Spec) -> String {
    format!(
        "(*, formulation={:?}, inertia={}, k={}, alpha={}, plates=None{}{})",
        spec.formulation.as_str(),
        floats(&spec.body.inertia),
        float(spec.control.k),
        floats(&spec.control.alpha),
        if spec.beams.is_empty() {
            ""
        } else {
            ", beams=None"
        },
        if spec.modals.is_empty() {
            ""
        } else {
            ", modals=None"
        }
    )
    .replace('"', "'")
}

/// The arm of the keyword `modals` in `Model::new` of the wrapper (empty without modal
/// appendages).
fn modals_arm(spec: &Spec) -> &'static str {
    if spec.modals.is_empty() {
        return "";
    }
    r#"                "modals" => {
                    let list = appendage_list(&value, "modals", "modal appendage", model::MODALS)?;
                    for (i, entry) in list.iter().enumerate() {
                        let Some(d) = appendage_dict(entry, "modals", i)? else {
                            continue;
                        };
                        let q = &mut p.modals[i];
                        for (k, v) in d.iter() {
                            let k: String = k.extract()?;
                            if v.is_none() {
                                continue;
                            }
                            match k.as_str() {
                                "attach" => q.attach = three(&v, "attach")?,
                                "damping" => q.damping = v.extract()?,
                                other => {
                                    return Err(PyTypeError::new_err(format!(
                                        "modals[{i}]: unexpected key `{other}` (expected attach, damping)"
                                    )))
                                }
                            }
                        }
                    }
                }
"#
}

/// The arm of the keyword `beams` in `Model::new` of the wrapper (empty without beams).
fn beams_arm(spec: &Spec) -> &'static str {
    if spec.beams.is_empty() {
        return "";
    }
    r#"                "beams" => {
                    let list = appendage_list(&value, "beams", "beam", model::BEAMS)?;
                    for (i, entry) in list.iter().enumerate() {
                        let Some(d) = appendage_dict(entry, "beams", i)? else {
                            continue;
                        };
                        let q = &mut p.beams[i];
                        for (k, v) in d.iter() {
                            let k: String = k.extract()?;
                            if v.is_none() {
                                continue;
                            }
                            match k.as_str() {
                                "root" => q.root = three(&v, "root")?,
                                "length" => q.length = v.extract()?,
                                "mass_per_length" => q.mass_per_length = v.extract()?,
                                "bending_stiffness" => {
                                    let s: Vec<f64> = v.extract()?;
                                    q.bending_stiffness = s.try_into().map_err(|_| {
                                        PyValueError::new_err(format!("beams[{i}].bending_stiffness must be 2 numbers"))
                                    })?;
                                }
                                "tip_mass" => q.tip_mass = v.extract()?,
                                "tip_inertia" => q.tip_inertia = v.extract()?,
                                "tip_axial_inertia" => q.tip_axial_inertia = v.extract()?,
                                "damping" => q.damping = v.extract()?,
                                other => {
                                    return Err(PyTypeError::new_err(format!(
                                        "beams[{i}]: unexpected key `{other}` (expected root, length, mass_per_length, bending_stiffness, tip_mass, tip_inertia, tip_axial_inertia, damping)"
                                    )))
                                }
                            }
                        }
                    }
                }
"#
}

/// `src/lib.rs` of the wrapper crate.
pub fn wrapper(spec: &Spec, has_jacobians: bool) -> String {
    let names: String = spec
        .state_names()
        .iter()
        .map(|n| format!("{n:?}, "))
        .collect();
    let jacobian = if has_jacobians {
        r#"
    /// d closed_loop / dX at x: shape (dim, dim), or (n, dim, dim) for a batch.
    fn jacobian<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        evaluate(py, x, &[model::DIM, model::DIM], |x, o| {
            let mut jac = vec![[0.0f64; model::DIM]; model::DIM];
            let rows: &mut [[f64; model::DIM]; model::DIM] =
                jac.as_mut_slice().try_into().expect("DIM rows");
            m.closed_loop_jacobian(x, rows);
            for (o, v) in o.iter_mut().zip(jac.iter().flatten()) {
                *o = *v;
            }
        })
    }
"#
    } else {
        ""
    };
    format!(
        r#"//! Python module of the model `{name}`, written by `cargo xtask export --to python`
//! around the emitted module (`model.rs`). Do not edit; it is rewritten.
#![allow(dead_code, clippy::all)]

mod model;

use numpy::{{IntoPyArray, PyReadonlyArrayDyn, PyUntypedArrayMethods}};
use pyo3::exceptions::{{PyTypeError, PyValueError}};
use pyo3::prelude::*;
use pyo3::types::PyDict;

const STATE_NAMES: [&str; model::DIM] = [{names}];

/// `a` as a float64 array: a float64 array as it is (any strides), anything else through
/// `numpy.asarray` when NumPy converts it without loss of meaning (lists, tuples, integer,
/// bool and other float dtypes, object arrays of numbers). Complex numbers, strings, dates
/// and what NumPy cannot convert raise ValueError saying why.
fn as_float64<'py>(a: &Bound<'py, PyAny>, what: &str) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {{
    if let Ok(array) = a.extract::<PyReadonlyArrayDyn<'py, f64>>() {{
        return Ok(array);
    }}
    let numpy = a.py().import("numpy")?;
    let array = numpy.call_method1("asarray", (a,)).map_err(|e| {{
        PyValueError::new_err(format!("{{what}} must be an array of numbers; NumPy cannot convert it: {{e}}"))
    }})?;
    let dtype = array.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    let refused = match kind.as_str() {{
        "c" => Some("real numbers, not complex ones (pass .real if the imaginary parts are zero)"),
        "U" | "S" => Some("numbers, not strings"),
        "M" | "m" => Some("numbers, not dates or durations"),
        "V" => Some("numbers, not structured records"),
        _ => None,
    }};
    if let Some(why) = refused {{
        return Err(PyValueError::new_err(format!("{{what}} must be {{why}}; found dtype {{dtype}}")));
    }}
    let converted = numpy.call_method1("asarray", (&array, "float64")).map_err(|e| {{
        PyValueError::new_err(format!("{{what}} must be numbers convertible to float64 (dtype {{dtype}}): {{e}}"))
    }})?;
    converted.extract().map_err(|_| {{
        PyValueError::new_err(format!("{{what}} could not be converted to a float64 array"))
    }})
}}

/// The numbers of an array of shape (L,) or (n, L), converted to float64 (see
/// [`as_float64`]) and copied (the evaluation runs without the interpreter, which could
/// change the array meanwhile), and the batch size. `names` name the L columns in the
/// message that refuses a NaN or an infinity.
fn rows(a: &Bound<'_, PyAny>, names: &[&str], what: &str) -> PyResult<(Vec<f64>, Option<usize>)> {{
    let l = names.len();
    let array = as_float64(a, what)?;
    let shape = array.shape().to_vec();
    let batch = match shape.as_slice() {{
        [n] if *n == l => None,
        [n, m] if *m == l => Some(*n),
        _ => {{
            return Err(PyValueError::new_err(format!(
                "{{what}} must have shape ({{l}},) or (n, {{l}}), found {{}}",
                describe_shape(&shape)
            )))
        }}
    }};
    // C-contiguous input is copied in one go; anything else (a view with strides, a Fortran
    // order array, whose memory order is not the logical one) element by element in logical
    // order. ndarray's `as_slice` is `Some` only for the standard (C) layout, unlike NumPy's
    // `as_slice`, which also takes a Fortran-contiguous array.
    let view = array.as_array();
    let flat: Vec<f64> = match view.as_slice() {{
        Some(s) => s.to_vec(),
        None => view.iter().copied().collect(),
    }};
    // The model of a state with a NaN or an infinity is NaN everywhere: refused, naming the
    // first such entry.
    if let Some(i) = flat.iter().position(|v| !v.is_finite()) {{
        let (row, column) = (i / l, i % l);
        let at = match batch {{
            Some(_) => format!("{{what}}[{{row}}, {{column}}]"),
            None => format!("{{what}}[{{column}}]"),
        }};
        return Err(PyValueError::new_err(format!(
            "{{what}} must be finite; {{at}} ({{}}) is {{}}",
            names[column], flat[i]
        )));
    }}
    Ok((flat, batch))
}}

/// A shape as Python writes it: `(15,)`, `(2, 2, 16)`, `()`.
fn describe_shape(shape: &[usize]) -> String {{
    match shape {{
        [n] => format!("({{n}},)"),
        _ => format!(
            "({{}})",
            shape.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", ")
        ),
    }}
}}

/// `f(x, out)` for every state of `x`, `out` the state's `item`-shaped result, without the
/// interpreter; one array of shape `item` (or (n, *item)).
fn evaluate<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    item: &[usize],
    f: impl Fn(&[f64; model::DIM], &mut [f64]) + Send + Sync,
) -> PyResult<Bound<'py, PyAny>> {{
    let (flat, batch) = rows(x, &STATE_NAMES, "x")?;
    let width: usize = item.iter().product();
    let out = py.detach(|| {{
        let mut out = vec![0.0; flat.len() / model::DIM * width];
        for (x, o) in flat.chunks_exact(model::DIM).zip(out.chunks_exact_mut(width)) {{
            f(x.try_into().expect("a state"), o);
        }}
        out
    }});
    shaped(py, out, batch, item)
}}

/// `values` as an array of shape `item` (or (n, *item) for a batch).
fn shaped<'py>(py: Python<'py>, values: Vec<f64>, batch: Option<usize>, item: &[usize]) -> PyResult<Bound<'py, PyAny>> {{
    let mut shape: Vec<usize> = batch.into_iter().collect();
    shape.extend(item);
    let array = numpy::ndarray::ArrayD::from_shape_vec(shape, values)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py).into_any())
}}

fn three(value: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 3]> {{
    let v: Vec<f64> = value
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{{what}} must be 3 numbers")))?;
    v.try_into()
        .map_err(|v: Vec<f64>| PyValueError::new_err(format!("{{what}} must be 3 numbers, found {{}}", v.len())))
}}

/// The keyword `what` of one kind of appendage: any sequence (a list, a tuple), but not a
/// string, of `count` entries, one per `each`.
fn appendage_list<'py>(value: &Bound<'py, PyAny>, what: &str, each: &str, count: usize) -> PyResult<Vec<Bound<'py, PyAny>>> {{
    let list: Vec<Bound<'py, PyAny>> = value.extract().map_err(|_| {{
        PyValueError::new_err(format!("{{what}} must be a list of dicts, one per {{each}}"))
    }})?;
    if list.len() != count {{
        return Err(PyValueError::new_err(format!(
            "{{what}} must have {{count}} entries, found {{}}",
            list.len()
        )));
    }}
    Ok(list)
}}

/// Entry `i` of such a list: a dict, or None (the spec's values stay).
fn appendage_dict<'a, 'py>(entry: &'a Bound<'py, PyAny>, what: &str, i: usize) -> PyResult<Option<&'a Bound<'py, PyDict>>> {{
    if entry.is_none() {{
        return Ok(None);
    }}
    entry
        .cast::<PyDict>()
        .map(Some)
        .map_err(|_| PyValueError::new_err(format!("{{what}}[{{i}}] must be a dict")))
}}

{class_doc}#[pyclass(name = "Model", frozen, module = "{name}")]
struct PyModel {{
    inner: model::Model,
}}

#[pymethods]
impl PyModel {{
    #[new]
    #[pyo3(signature = (**params), text_signature = {signature:?})]
    fn new(params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {{
        let mut p = model::Params::default();
        for (key, value) in params.into_iter().flat_map(|d| d.iter()) {{
            let key: String = key.extract()?;
            // None keeps the spec's value, as a keyword left out does.
            if value.is_none() {{
                continue;
            }}
            match key.as_str() {{
                "formulation" => {{
                    let s: String = value.extract()?;
                    p.formulation = s.parse().map_err(|e: model::UnknownFormulation| {{
                        PyValueError::new_err(format!("{{e}}, found `{{s}}`"))
                    }})?;
                }}
                "inertia" => p.inertia = three(&value, "inertia")?,
                "k" => p.k = value.extract()?,
                "alpha" => p.alpha = three(&value, "alpha")?,
                "plates" => {{
                    let list = appendage_list(&value, "plates", "plate", model::PLATES)?;
                    for (i, entry) in list.iter().enumerate() {{
                        let Some(d) = appendage_dict(entry, "plates", i)? else {{
                            continue;
                        }};
                        let q = &mut p.plates[i];
                        for (k, v) in d.iter() {{
                            let k: String = k.extract()?;
                            if v.is_none() {{
                                continue;
                            }}
                            match k.as_str() {{
                                "size" => {{
                                    let s: Vec<f64> = v.extract()?;
                                    q.size = s.try_into().map_err(|_| {{
                                        PyValueError::new_err(format!("plates[{{i}}].size must be 2 numbers"))
                                    }})?;
                                }}
                                "offset" => q.offset = three(&v, "offset")?,
                                "density" => q.density = v.extract()?,
                                "stiffness" => q.stiffness = v.extract()?,
                                "damping" => q.damping = v.extract()?,
                                other => {{
                                    return Err(PyTypeError::new_err(format!(
                                        "plates[{{i}}]: unexpected key `{{other}}` (expected size, offset, density, stiffness, damping)"
                                    )))
                                }}
                            }}
                        }}
                    }}
                }}
{beams_arm}{modals_arm}                other => {{
                    return Err(PyTypeError::new_err(format!(
                        "Model() got an unexpected keyword argument `{{other}}` (expected formulation, inertia, k, alpha, plates{beams_keyword}{modals_keyword})"
                    )))
                }}
            }}
        }}
        model::Model::new(&p)
            .map(|inner| PyModel {{ inner }})
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }}

    /// The state dimension 12 + 2 N.
    #[getter]
    fn dim(&self) -> usize {{
        model::DIM
    }}

    /// The names of the state coordinates, in order.
    #[getter]
    fn state_names(&self) -> Vec<&'static str> {{
        STATE_NAMES.to_vec()
    }}

    /// Phi(X) with f = G(X): shape (dim,), or (n, dim) for a batch.
    fn closed_loop<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {{
        let m = &self.inner;
        evaluate(py, x, &[model::DIM], |x, o| {{
            m.closed_loop_into(x, o.try_into().expect("DIM"))
        }})
    }}

    /// Phi(X) under the torque f (shape (3,), or (n, 3) with a batch of states).
    fn rhs<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>, f: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {{
        let (xs, batch) = rows(x, &STATE_NAMES, "x")?;
        let (fs, fbatch) = rows(f, &["f1", "f2", "f3"], "f")?;
        if fbatch != batch {{
            return Err(PyValueError::new_err("f must have shape (3,) for one state, (n, 3) for n states"));
        }}
        let m = &self.inner;
        let out = py.detach(|| {{
            let mut out = vec![0.0; xs.len()];
            for ((x, f), o) in xs
                .chunks_exact(model::DIM)
                .zip(fs.chunks_exact(3))
                .zip(out.chunks_exact_mut(model::DIM))
            {{
                m.rhs_into(
                    x.try_into().expect("a state"),
                    f.try_into().expect("a torque"),
                    o.try_into().expect("DIM"),
                );
            }}
            out
        }});
        shaped(py, out, batch, &[model::DIM])
    }}

    /// The feedback G(X): shape (3,), or (n, 3).
    fn control<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {{
        let m = &self.inner;
        evaluate(py, x, &[3], |x, o| o.copy_from_slice(&m.control(x)))
    }}

    /// The Lyapunov functional V(X): a float, or shape (n,) for a batch.
    fn lyapunov<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {{
        let m = &self.inner;
        let values = evaluate(py, x, &[], |x, o| o[0] = m.lyapunov(x))?;
        // One state: a float, not a 0-d array.
        if values.cast::<numpy::PyUntypedArray>().is_ok_and(|a| a.ndim() == 0) {{
            return values.call_method0("item");
        }}
        Ok(values)
    }}
{jacobian}}}

{module_doc}#[pymodule]
fn {name}(m: &Bound<'_, PyModule>) -> PyResult<()> {{
    m.add_class::<PyModel>()?;
    m.add("DIM", model::DIM)?;
    m.add("MODES", model::MODES)?;
    m.add("STATE_NAMES", STATE_NAMES.to_vec())?;
    Ok(())
}}
"#,
        name = spec.name,
        module_doc = doc_comment(&module_doc(spec)),
        class_doc = doc_comment(&class_doc(spec, has_jacobians)),
        signature = signature(spec),
        beams_arm = beams_arm(spec),
        beams_keyword = if spec.beams.is_empty() { "" } else { ", beams" },
        modals_arm = modals_arm(spec),
        modals_keyword = if spec.modals.is_empty() {
            ""
        } else {
            ", modals"
        },
    )
}
