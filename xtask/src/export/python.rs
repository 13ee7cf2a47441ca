//! The Python export: a wrapper crate with PyO3 and rust-numpy around the emitted module,
//! built into a wheel by maturin; the Python module has the model's name.
//!
//! `Model(**params)` takes the spec's parameters as keywords, each defaulting to the spec's
//! value: `formulation` (`"paper"` or `"consistent"`), `inertia` (3 numbers), `k`, `alpha` (3
//! numbers), and `plates`, a list with one dict per plate (keys `size`, `offset`, `density`,
//! `stiffness`, each optional). A refused parameter raises `ValueError` with the message of the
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
        let (xs, batch) = states(x)?;
        let m = &self.inner;
        let out: Vec<f64> = py.detach(|| {
            let mut jac = vec![[0.0f64; model::DIM]; model::DIM];
            let mut out = Vec::with_capacity(xs.len() * model::DIM * model::DIM);
            for x in &xs {
                let rows: &mut [[f64; model::DIM]; model::DIM] =
                    jac.as_mut_slice().try_into().expect("DIM rows");
                m.closed_loop_jacobian(x, rows);
                out.extend(jac.iter().flatten());
            }
            out
        });
        shaped(py, out, batch, &[model::DIM, model::DIM])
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

/// The states of `x`: one for shape (DIM,), n for a batch (n, DIM); the batch size if any.
fn states(x: &Bound<'_, PyAny>) -> PyResult<(Vec<[f64; model::DIM]>, Option<usize>)> {{
    rows::<{{ model::DIM }}>(x, "x")
}}

/// The rows of length `L` of a float64 array of shape (L,) or (n, L).
fn rows<const L: usize>(a: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<[f64; L]>, Option<usize>)> {{
    let array: PyReadonlyArrayDyn<'_, f64> = a.extract().map_err(|_| {{
        PyValueError::new_err(format!("{{what}} must be a NumPy array of float64"))
    }})?;
    let shape = array.shape().to_vec();
    // Contiguous input is copied in one go; anything else element by element.
    let flat: Vec<f64> = match array.as_slice() {{
        Ok(s) => s.to_vec(),
        Err(_) => array.as_array().iter().copied().collect(),
    }};
    let to_rows = |flat: &[f64]| -> Vec<[f64; L]> {{
        flat.chunks_exact(L).map(|c| c.try_into().expect("chunk of L")).collect()
    }};
    match shape.as_slice() {{
        [l] if *l == L => Ok((to_rows(&flat), None)),
        [n, l] if *l == L => Ok((to_rows(&flat), Some(*n))),
        _ => Err(PyValueError::new_err(format!(
            "{{what}} must have shape ({{L}},) or (n, {{L}}), found {{shape:?}}"
        ))),
    }}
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
                                other => {{
                                    return Err(PyTypeError::new_err(format!(
                                        "plates[{{i}}]: unexpected key `{{other}}` (expected size, offset, density, stiffness)"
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
        let (xs, batch) = states(x)?;
        let m = &self.inner;
        let out: Vec<f64> = py.detach(|| xs.iter().flat_map(|x| m.closed_loop(x)).collect());
        shaped(py, out, batch, &[model::DIM])
    }}

    /// Phi(X) under the torque f (shape (3,), or (n, 3) with a batch of states).
    fn rhs<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>, f: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {{
        let (xs, batch) = states(x)?;
        let (fs, fbatch) = rows::<3>(f, "f")?;
        if fbatch != batch {{
            return Err(PyValueError::new_err("f must have shape (3,) for one state, (n, 3) for n states"));
        }}
        let m = &self.inner;
        let out: Vec<f64> = py.detach(|| xs.iter().zip(&fs).flat_map(|(x, f)| m.rhs(x, f)).collect());
        shaped(py, out, batch, &[model::DIM])
    }}

    /// The feedback G(X): shape (3,), or (n, 3).
    fn control<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {{
        let (xs, batch) = states(x)?;
        let m = &self.inner;
        let out: Vec<f64> = py.detach(|| xs.iter().flat_map(|x| m.control(x)).collect());
        shaped(py, out, batch, &[3])
    }}

    /// The Lyapunov functional V(X): a float, or shape (n,) for a batch.
    fn lyapunov<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {{
        let (xs, batch) = states(x)?;
        let m = &self.inner;
        let out: Vec<f64> = py.detach(|| xs.iter().map(|x| m.lyapunov(x)).collect());
        match batch {{
            None => Ok(out[0].into_pyobject(py)?.into_any()),
            Some(_) => shaped(py, out, batch, &[]),
        }}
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
