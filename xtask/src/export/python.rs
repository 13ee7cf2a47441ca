//! The Python export: a wrapper crate with PyO3 and rust-numpy around the emitted module,
//! built into a wheel by maturin; the Python module has the model's name.
//!
//! `Model(**params)` takes the spec's parameters as keywords, each defaulting to the spec's
//! value: `formulation` (`"paper"` or `"consistent"`), `inertia` (3 numbers), `k`, `alpha` (3
//! numbers), and `plates`, a list with one dict per plate (keys `size`, `offset`, `density`,
//! `stiffness`, `damping`, each optional). A refused parameter raises `ValueError` with the message of the
//! Rust `Model::new`. `closed_loop(x)`, `rhs(x, f)`, `control(x)`, `lyapunov(x)` and
//! `jacobian(x)` take a float64 NumPy array of shape `(dim,)` or a batch `(n, dim)` (with `f`
//! of shape `(3,)` or `(n, 3)`); a batch is evaluated in Rust with the interpreter released
//! and comes back as one array. `dim` and `state_names` describe the state.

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
         description = \"The model `{name}` (rigid body with Kirchhoff plates), exported by the plates toolchain\"\n\
         requires-python = \">=3.9\"\ndependencies = [\"numpy\"]\n",
        name = spec.name
    )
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
use pyo3::types::{{PyDict, PyList}};

const STATE_NAMES: [&str; model::DIM] = [{names}];

/// The numbers of a float64 array of shape (L,) or (n, L), copied (the evaluation runs
/// without the interpreter, which could change the array meanwhile), and the batch size.
fn rows(a: &Bound<'_, PyAny>, l: usize, what: &str) -> PyResult<(Vec<f64>, Option<usize>)> {{
    let array: PyReadonlyArrayDyn<'_, f64> = a.extract().map_err(|_| {{
        PyValueError::new_err(format!("{{what}} must be a NumPy array of float64"))
    }})?;
    let shape = array.shape().to_vec();
    let batch = match shape.as_slice() {{
        [n] if *n == l => None,
        [n, m] if *m == l => Some(*n),
        _ => {{
            return Err(PyValueError::new_err(format!(
                "{{what}} must have shape ({{l}},) or (n, {{l}}), found {{shape:?}}"
            )))
        }}
    }};
    // Contiguous input is copied in one go; anything else element by element.
    let flat: Vec<f64> = match array.as_slice() {{
        Ok(s) => s.to_vec(),
        Err(_) => array.as_array().iter().copied().collect(),
    }};
    Ok((flat, batch))
}}

/// `f(x, out)` for every state of `x`, `out` the state's `item`-shaped result, without the
/// interpreter; one array of shape `item` (or (n, *item)).
fn evaluate<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    item: &[usize],
    f: impl Fn(&[f64; model::DIM], &mut [f64]) + Send + Sync,
) -> PyResult<Bound<'py, PyAny>> {{
    let (flat, batch) = rows(x, model::DIM, "x")?;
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

/// The model `{name}` for one set of parameters (keywords as the spec's; defaults the spec's).
#[pyclass(name = "Model", frozen, module = "{name}")]
struct PyModel {{
    inner: model::Model,
}}

#[pymethods]
impl PyModel {{
    #[new]
    #[pyo3(signature = (**params))]
    fn new(params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {{
        let mut p = model::Params::default();
        for (key, value) in params.into_iter().flat_map(|d| d.iter()) {{
            let key: String = key.extract()?;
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
                    let list = value.cast::<PyList>().map_err(|_| {{
                        PyValueError::new_err("plates must be a list of dicts, one per plate")
                    }})?;
                    if list.len() != model::PLATES {{
                        return Err(PyValueError::new_err(format!(
                            "plates must have {{}} entries, found {{}}",
                            model::PLATES,
                            list.len()
                        )));
                    }}
                    for (i, plate) in list.iter().enumerate() {{
                        let d = plate.cast::<PyDict>().map_err(|_| {{
                            PyValueError::new_err(format!("plates[{{i}}] must be a dict"))
                        }})?;
                        let q = &mut p.plates[i];
                        for (k, v) in d.iter() {{
                            let k: String = k.extract()?;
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
                other => {{
                    return Err(PyTypeError::new_err(format!(
                        "Model() got an unexpected keyword argument `{{other}}` (expected formulation, inertia, k, alpha, plates)"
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
        let (xs, batch) = rows(x, model::DIM, "x")?;
        let (fs, fbatch) = rows(f, 3, "f")?;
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

#[pymodule]
fn {name}(m: &Bound<'_, PyModule>) -> PyResult<()> {{
    m.add_class::<PyModel>()?;
    m.add("DIM", model::DIM)?;
    m.add("MODES", model::MODES)?;
    m.add("STATE_NAMES", STATE_NAMES.to_vec())?;
    Ok(())
}}
"#,
        name = spec.name,
    )
}
