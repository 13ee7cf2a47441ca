"""The Python export of the paper's spec (and of its 3x3 grid, for the timing), of
`boom-craft.toml` (two plates and two beams) and of `fe-array.toml` (a plate and an appendage
from finite-element modal data).

Builds the wheel with `cargo xtask export --to python --python <this interpreter>`, installs it
with pip into the running interpreter's environment, and checks:
- `scipy.integrate.solve_ivp(lambda t, x: m.closed_loop(x), ...)` with DOP853 at rtol 1e-10
  reproduces the norms of `cargo xtask simulate --k 1,5` at t = 5, 10, 20, 40 to 1e-6;
- a batch call equals the row-by-row calls bit for bit, for every function;
- what NumPy converts is accepted with the float64 results of the converted array (lists,
  tuples, float32, integers, big-endian floats, strided views, object arrays), and only what
  cannot be converted raises ValueError saying why (other shapes, complex numbers, strings,
  ragged lists, NaN and infinite entries);
- a refused parameter raises ValueError with the message of the Rust `Model::new`, an unknown
  keyword TypeError, a keyword given as None keeps the spec's value;
- the module and `Model` have docstrings, and `Model`'s signature shows its keywords;
- an export from inside a fresh virtual environment (`VIRTUAL_ENV` set, its `bin` not on the
  `PATH`, so that `python3` on the `PATH` is another interpreter) is built for the venv's
  `python`, says so, and imports and evaluates there; and where another Python version is
  installed (`python3.9` ... `python3.14` on the `PATH`, or a pyenv version), a venv of that
  version gets a wheel of its tag (`cp312` for 3.12) that imports there;
and prints the cost per state of a batch of 10^4 states against 10^4 single calls at 3x3.
For boom-craft: rhs, control, closed_loop and lyapunov equal `cargo xtask eval --engine
generated` (the Rust model) bit for bit at random states; solve_ivp reproduces the norms of
`cargo xtask simulate --k 5 --t-end 5`; the spec's beam parameters given back as `beams`
give the same model (a round trip of the defaults), a changed free one changes it, and the
ones the model fixes (a tip body's length, a structural zero) raise ValueError with the Rust
message; `beams` is in the signature and the docstrings describe the beams.
For fe-array the same, with `modals`: rhs, control, closed_loop and lyapunov equal the Rust
model bit for bit, solve_ivp reproduces `simulate --k 5 --t-end 5`, the spec's `modals` given
back give the same model, a changed interface point or damping changes it, a structural zero
of the interface point and a negative damping raise ValueError with the Rust message, and the
signature and docstrings show `modals`. Then fe-mast, whose model is in the table form: its
outputs equal those of `eval` (whose runner is straight-line at this size) to 1e-12, and a
moved interface point changes them. Each wheel costs about a minute to build (PyO3 and
rust-numpy compiled once more, in the model's own target directory), so this check runs only
with `--modal` (or PLATES_CHECK_MODAL=1); without it, fe-array's Python wrapper is checked
without building by `tests/tests/export_c.rs` (the `modals` keyword, its validation, the
signature and the docstrings).

    python tests/export/python_check.py target/release/xtask [--modal]
"""

import csv
import importlib
import inspect
import json
import os
import pathlib
import platform
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

TIMES = [5.0, 10.0, 20.0, 40.0]


def export(xtask, repo, out, modes=None, python=None, env=None, spec=None):
    """Runs `xtask export --to python`; returns the wheel and the output (stdout and stderr)."""
    args = [xtask, "export", "--to", "python", "--out", str(out)]
    if spec:
        args += ["--spec", spec]
    if modes:
        args += ["--modes", modes]
    if python:
        args += ["--python", str(python)]
    run = subprocess.run(args, cwd=repo, capture_output=True, text=True, env=env)
    if run.returncode != 0:
        raise RuntimeError(f"{args} failed:\n{run.stdout}{run.stderr}")
    return next(pathlib.Path(out).glob("*.whl")), run.stdout + run.stderr


def install(xtask, repo, tmp, modes=None, spec=None):
    """Exports the wheel for this interpreter and installs it here."""
    env = {k: v for k, v in os.environ.items() if k != "VIRTUAL_ENV"}
    out = tmp / ("wheel" + (modes or "") + (pathlib.Path(spec).stem if spec else ""))
    wheel, output = export(xtask, repo, out, modes, sys.executable, env, spec)
    assert f"the wheel is for {sys.executable} (Python {platform.python_version()}, --python)" \
        in output, output
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--force-reinstall",
                    "--no-deps", str(wheel)], check=True)


def refuses(call, *words):
    """Whether `call()` raises ValueError with every one of `words` in its message."""
    try:
        call()
    except ValueError as e:
        missing = [w for w in words if w not in str(e)]
        if missing:
            print(f"FAIL: the message {str(e)!r} lacks {missing}", file=sys.stderr)
            return False
        return True
    print(f"FAIL: accepted, expected ValueError with {words}", file=sys.stderr)
    return False


def conversions(paper, m):
    """What NumPy converts is accepted, the rest refused saying why; True if all hold."""
    rng = np.random.default_rng(11)
    x = rng.uniform(-1, 1, 16)
    xs = rng.uniform(-1, 1, (4, 16))
    f = rng.uniform(-1, 1, 3)
    x32 = x.astype(np.float32)
    wide = np.zeros((16, 3))
    wide[:, 1] = x
    for what, given, want in [
        ("a list", list(x), x),
        ("a tuple", tuple(x), x),
        ("float32", x32, x32.astype(np.float64)),
        ("integers", np.arange(16) - 8, np.arange(16.0) - 8),
        ("a list of ints", [1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 2, 3, 0, 0, 0, 0],
         np.array([1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 2, 3, 0, 0, 0, 0], dtype=np.float64)),
        ("big-endian float64", x.astype(">f8"), x),
        ("a strided view", wide[:, 1], x),
        ("an object array", np.array(list(x), dtype=object), x),
        ("a batch as a list of lists", xs.tolist(), xs),
        ("a batch of float32", xs.astype(np.float32), xs.astype(np.float32).astype(np.float64)),
        ("a transposed batch", np.ascontiguousarray(xs.T).T, xs),
    ]:
        for name in ["closed_loop", "control", "lyapunov", "jacobian"]:
            method = getattr(m, name)
            if not np.array_equal(method(given), method(want)):
                print(f"FAIL: {name} of {what} differs from float64", file=sys.stderr)
                return False
    if not np.array_equal(m.rhs(list(x), list(f.astype(np.float32))),
                          m.rhs(x, f.astype(np.float32).astype(np.float64))):
        print("FAIL: rhs of lists differs from float64", file=sys.stderr)
        return False
    nan = x.copy()
    nan[9] = np.nan
    inf = xs.copy()
    inf[2, 13] = -np.inf
    return all([
        refuses(lambda: m.closed_loop(np.zeros(15)), "shape (16,) or (n, 16)", "(15,)"),
        refuses(lambda: m.closed_loop(np.zeros((2, 2, 16))), "(2, 2, 16)"),
        refuses(lambda: m.closed_loop(1.0), "found ()"),
        refuses(lambda: m.closed_loop(x + 0j), "real numbers", "complex128"),
        refuses(lambda: m.closed_loop(["1"] * 16), "not strings"),
        refuses(lambda: m.closed_loop([[0.0] * 16, [0.0] * 15]), "NumPy cannot convert"),
        refuses(lambda: m.closed_loop(nan), "finite", "x[9] (w1) is NaN"),
        refuses(lambda: m.jacobian(inf), "finite", "x[2, 13] (q_2_1_1) is -inf"),
        refuses(lambda: m.rhs(x, [0, 1j, 0]), "f must be real"),
        refuses(lambda: m.rhs(x, [0, np.nan, 0]), "f[1] (f2) is NaN"),
        refuses(lambda: m.rhs(xs, f), "f must have shape (3,) for one state"),
    ])


def documented(paper):
    """The module and `Model` have docstrings and a signature; True if so."""
    module, model = paper.__doc__ or "", paper.Model.__doc__ or ""
    keywords = list(inspect.signature(paper.Model).parameters)
    checks = [
        ("the module's docstring", "STATE_NAMES" in module and "solve_ivp" in module
         and "plate-1: 1x1 modes" in module),
        ("Model's docstring", "formulation" in model and "spec: 5.0" in model
         and "closed_loop(x)" in model and "NumPy converts" in model),
        ("Model's signature", keywords == ["formulation", "inertia", "k", "alpha", "plates"]),
        ("every method's docstring", all(getattr(paper.Model, n).__doc__ for n in
                                         ["closed_loop", "rhs", "control", "lyapunov",
                                          "jacobian"])),
    ]
    for what, ok in checks:
        if not ok:
            print(f"FAIL: {what}: {module!r} {model!r} {keywords}", file=sys.stderr)
            return False
    return True


def venv_python(venv):
    return pathlib.Path(venv) / "bin" / "python"


def in_venv(xtask, repo, tmp, base, name, share_numpy):
    """Creates the venv `tmp/name` with the interpreter `base`, exports from inside it (its
    `bin` not on the PATH) without --python, and installs the wheel there; returns the venv's
    python and the wheel."""
    venv = tmp / name
    subprocess.run([str(base), "-m", "venv", str(venv)], check=True)
    python = venv_python(venv)
    if share_numpy:
        # NumPy of this interpreter (the same version), without a download: links to its
        # package, its libraries and its metadata (not the whole site-packages, where this
        # interpreter's `paper` is installed too).
        site = subprocess.run([str(python), "-c",
                               "import sysconfig; print(sysconfig.get_path('purelib'))"],
                              check=True, capture_output=True, text=True).stdout.strip()
        for entry in pathlib.Path(np.__file__).resolve().parents[1].glob("numpy*"):
            (pathlib.Path(site) / entry.name).symlink_to(entry)
    env = dict(os.environ)
    env["VIRTUAL_ENV"] = str(venv)
    env.pop("MATURIN", None)
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if pathlib.Path(p).resolve() != (venv / "bin").resolve())
    path_python = shutil.which("python3", path=env["PATH"])
    assert path_python and pathlib.Path(path_python) != python, path_python
    wheel, output = export(xtask, repo, tmp / (name + "-wheel"), env=env)
    version = subprocess.run([str(python), "-c",
                              "import platform; print(platform.python_version())"],
                             check=True, capture_output=True, text=True).stdout.strip()
    said = (f"the wheel is for {python} (Python {version}, "
            f"the active virtual environment $VIRTUAL_ENV)")
    assert said in output, output
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                    "--no-deps", str(wheel)], check=True)
    return python, wheel


def other_python():
    """A working Python 3.9+ whose minor version differs from this one, or None: `python3.X`
    on the PATH, else an installed pyenv version (`$PYENV_ROOT/versions/*/bin/python3`)."""
    candidates = [shutil.which(f"python3.{minor}") for minor in range(9, 15)]
    pyenv = pathlib.Path(os.environ.get("PYENV_ROOT", pathlib.Path.home() / ".pyenv"))
    candidates += sorted(str(p) for p in pyenv.glob("versions/*/bin/python3"))
    for path in candidates:
        if path is None:
            continue
        run = subprocess.run([path, "-c", "import sys, venv; print(*sys.version_info[:2])"],
                             capture_output=True, text=True)
        if run.returncode != 0:
            continue
        major, minor = map(int, run.stdout.split())
        if major == 3 and 9 <= minor and minor != sys.version_info.minor:
            return path, minor
    return None


def venvs(xtask, repo, tmp, x, want):
    """The exports from inside virtual environments; True if they hold."""
    python, wheel = in_venv(xtask, repo, tmp, sys.executable, "venv", share_numpy=True)
    script = ("import json, paper, sys; m = paper.Model(); x = json.loads(sys.argv[1]); "
              "print(json.dumps([paper.__file__, m.closed_loop(x).tolist()]))")
    run = subprocess.run([str(python), "-c", script, json.dumps(list(x))], check=True,
                         capture_output=True, text=True)
    where, got = json.loads(run.stdout)
    if not pathlib.Path(where).resolve().is_relative_to((tmp / "venv").resolve()):
        print(f"FAIL: the venv imported paper from {where}", file=sys.stderr)
        return False
    if got != list(want):
        print("FAIL: the venv's module differs from this one's", file=sys.stderr)
        return False
    print(f"venv: exported from inside {tmp / 'venv'} (python3 on the PATH: "
          f"{shutil.which('python3')}) for its python; imported and evaluated there")
    other = other_python()
    if other is None:
        print("venv of another Python version: skipped, no other python3.X on the PATH or "
              "in pyenv")
        return True
    base, minor = other
    python, wheel = in_venv(xtask, repo, tmp, base, "venv-other", share_numpy=False)
    if f"-cp3{minor}-" not in wheel.name:
        print(f"FAIL: the wheel {wheel.name} is not for Python 3.{minor}", file=sys.stderr)
        return False
    # No NumPy there: the module imports and describes itself without it.
    run = subprocess.run([str(python), "-c", "import paper; print(paper.DIM, paper.Model().dim)"],
                         capture_output=True, text=True)
    if run.returncode != 0 or run.stdout.split() != ["16", "16"]:
        print(f"FAIL: the wheel of Python 3.{minor} in its venv: {run.stdout}{run.stderr}",
              file=sys.stderr)
        return False
    print(f"venv of Python 3.{minor} ({base}): the wheel {wheel.name} imports there")
    return True


BOOM_CRAFT = "model-spec/boom-craft.toml"

# The spec's beams of boom-craft.toml, as `Model(beams=...)` takes them.
BOOM_CRAFT_BEAMS = [
    {"root": [0.5, 0.0, 0.1], "length": 2.0, "mass_per_length": 0.1,
     "bending_stiffness": [0.5, 0.8], "tip_mass": 0.05, "tip_inertia": 0.001,
     "tip_axial_inertia": 0.0005, "damping": 0.0},
    {"root": [-0.5, 0.0, 0.0], "length": 1.5, "mass_per_length": 0.08,
     "bending_stiffness": [0.4, 0.4], "tip_mass": 0.0, "tip_inertia": 0.0,
     "tip_axial_inertia": 0.0, "damping": 0.005},
]


def raises(call, kind, *words):
    """Whether `call()` raises `kind` with every one of `words` in its message."""
    try:
        call()
    except kind as e:
        if all(w in str(e) for w in words):
            return True
        print(f"FAIL: the message {str(e)!r} lacks one of {words}", file=sys.stderr)
        return False
    print(f"FAIL: accepted, expected {kind.__name__} with {words}", file=sys.stderr)
    return False


def solve_ivp_matches_simulate(xtask, repo, tmp, spec, m, label):
    """SciPy's DOP853 on `m.closed_loop` from the paper's X(0) against the norms of `cargo xtask
    simulate --k 5 --t-end 5` at t = 2.5 and 5: the worst relative difference, or None (after
    saying why) above 1e-6."""
    subprocess.run([xtask, "simulate", "--spec", spec, "--k", "5", "--t-end", "5",
                    "--out", str(tmp / f"{label}-sim")], cwd=repo, check=True,
                   capture_output=True)
    with open(tmp / f"{label}-sim" / "consistent-k5.csv") as f:
        reference = {float(r["t"]): float(r["norm"]) for r in csv.DictReader(f)}
    x0 = np.zeros(m.dim)
    x0[[4, 5, 7, 8]] = [-1.0, 1.0, -1.0, -1.0]
    sol = solve_ivp(lambda t, x: m.closed_loop(x), (0.0, 5.0), x0, method="DOP853",
                    rtol=1e-10, atol=1e-13, t_eval=[2.5, 5.0])
    assert sol.success, sol.message
    worst = 0.0
    for t, x in zip(sol.t, sol.y.T):
        want = next(v for s, v in reference.items() if abs(s - t) < 1e-9)
        rel = abs(np.linalg.norm(x) - want) / want
        worst = max(worst, rel)
        if rel > 1e-6:
            print(f"FAIL: {label}, t = {t}: {np.linalg.norm(x)} vs {want}", file=sys.stderr)
            return None
    return worst


def check_beams(xtask, repo, tmp) -> int:
    """The Python module of boom-craft.toml (plates and beams); 0 if every check holds."""
    install(xtask, repo, tmp, spec=BOOM_CRAFT)
    boom = importlib.import_module("boom_craft")
    m = boom.Model()
    assert m.dim == 48 and boom.MODES == 18, (m.dim, boom.MODES)
    assert m.state_names[14] == "q_3_e2_1" and m.state_names[47] == "qdot_4_e3_4", \
        m.state_names
    # Bit for bit against the Rust model (the generated module through `xtask eval`).
    rng = np.random.default_rng(3)
    if not same_as_rust(xtask, repo, tmp, BOOM_CRAFT, m, "boom_craft", 48, rng):
        return 1
    # The closed loop against `simulate`.
    worst = solve_ivp_matches_simulate(xtask, repo, tmp, BOOM_CRAFT, m, "boom_craft")
    if worst is None:
        return 1
    # The parameters of the beams.
    xs = rng.uniform(-1, 1, (5, 48))
    same = [boom.Model(beams=BOOM_CRAFT_BEAMS), boom.Model(beams=[None, {}]),
            boom.Model(beams=({"length": None}, None))]
    for other in same:
        if not np.array_equal(other.closed_loop(xs), m.closed_loop(xs)):
            print("FAIL: the spec's beams given back change the model", file=sys.stderr)
            return 1
    for change in [[{"bending_stiffness": [0.6, 0.8]}, {}], [{}, {"damping": 0.05}],
                   [{"tip_axial_inertia": 0.001}, {}], [{}, {"length": 1.7, "root": [-0.6, 0, 0]}]]:
        if np.array_equal(boom.Model(beams=change).closed_loop(xs), m.closed_loop(xs)):
            print(f"FAIL: beams={change} does not change the model", file=sys.stderr)
            return 1
    module, model = boom.__doc__ or "", boom.Model.__doc__ or ""
    keywords = list(inspect.signature(boom.Model).parameters)
    if not all([
        raises(lambda: boom.Model(beams=[{"length": 2.5}, {}]), ValueError,
               "the length of boom-1 is fixed at 2e0"),
        raises(lambda: boom.Model(beams=[{"root": [0.5, 0.1, 0.1]}, {}]), ValueError,
               "root r2 of boom-1", "structural zero"),
        raises(lambda: boom.Model(beams=[{}, {"bending_stiffness": [-1.0, 0.4]}]), ValueError,
               "bending stiffness EI2 of boom-2 must be finite and positive"),
        raises(lambda: boom.Model(beams=[{}]), ValueError, "beams must have 2 entries, found 1"),
        raises(lambda: boom.Model(beams=[{}, {"bending_stiffness": [1.0]}]), ValueError,
               "beams[1].bending_stiffness must be 2 numbers"),
        raises(lambda: boom.Model(beams=[{"lenght": 2.0}, {}]), TypeError, "`lenght`"),
        raises(lambda: boom.Model(beam=[]), TypeError, "plates, beams"),
    ]):
        return 1
    checks = [
        ("the signature", keywords == ["formulation", "inertia", "k", "alpha", "plates",
                                       "beams"]),
        ("the module's docstring", "boom-1: 4 + 4 modes" in module and "Beams" in module),
        ("Model's docstring", "beams        a list with one dict per beam" in model
         and "fixed by its tip body: length = 2.0" in model),
    ]
    for what, ok in checks:
        if not ok:
            print(f"FAIL: boom_craft {what}: {module!r} {model!r} {keywords}", file=sys.stderr)
            return 1
    print(f"ok: boom_craft (plates and beams) equals the Rust model bit for bit; solve_ivp "
          f"within {worst:.1e} of simulate; beam parameters round trip, take effect, and the "
          f"fixed ones are refused with the Rust message")
    return 0


FE_ARRAY = "model-spec/fe-array.toml"

# The spec's modal appendage of fe-array.toml, as `Model(modals=...)` takes it.
FE_ARRAY_MODALS = [{"attach": [0.0, 0.0, 0.6], "damping": 1.0}]


def same_as_rust(xtask, repo, tmp, spec, m, label, dim, rng, tolerance=0.0) -> bool:
    """rhs, control, closed_loop and lyapunov of `m` equal `xtask eval --engine generated` of
    `spec` at 3 random states: bit for bit, or with `tolerance > 0` to that relative size (of
    the largest entry) where the two are emitted in different forms."""
    for case in range(3):
        x = rng.uniform(-1, 1, dim)
        f = rng.uniform(-1, 1, 3)
        state = tmp / f"{label}-state-{case}.json"
        state.write_text(json.dumps({"x": x.tolist(), "f": f.tolist()}))
        run = subprocess.run([xtask, "eval", "--spec", spec, "--engine", "generated",
                              "--state", str(state)], cwd=repo, check=True, capture_output=True,
                             text=True)
        want = json.loads(run.stdout)
        for name, got in [("rhs", m.rhs(x, f)), ("control", m.control(x)),
                          ("closed_loop", m.closed_loop(x)), ("lyapunov", m.lyapunov(x))]:
            got, expected = np.asarray(got), np.asarray(want[name])
            scale = max(np.max(np.abs(expected)), 1e-300)
            if not (np.array_equal(got, expected) if tolerance == 0.0
                    else np.max(np.abs(got - expected)) <= tolerance * scale):
                print(f"FAIL: {label} {name} differs from the Rust model at state {case}",
                      file=sys.stderr)
                return False
    return True


FE_MAST = "model-spec/fe-mast.toml"


def check_modal_tables(xtask, repo, tmp) -> int:
    """The Python module of fe-mast.toml (a plate, a beam and modal data, its model in the table
    form): the Rust model's outputs bit for bit, and the interface point takes effect."""
    install(xtask, repo, tmp, spec=FE_MAST)
    fm = importlib.import_module("fe_mast")
    m = fm.Model()
    dim = m.dim
    assert dim == 12 + 2 * fm.MODES, (dim, fm.MODES)
    rng = np.random.default_rng(9)
    # The wheel carries the Jacobians, so at N = 40 its model is in the table form; `eval`'s
    # runner has none and is straight-line up to N = 64 (README, "Which form, by measurement"):
    # the same model, equal to rounding.
    if not same_as_rust(xtask, repo, tmp, FE_MAST, m, "fe_mast", dim, rng, tolerance=1e-12):
        return 1
    xs = rng.uniform(-1, 1, (5, dim))
    moved = fm.Model(modals=[{"attach": [0.3, -0.1, 0.6]}])
    if np.array_equal(moved.closed_loop(xs), m.closed_loop(xs)):
        print("FAIL: fe_mast: moving the interface point does not change the model",
              file=sys.stderr)
        return 1
    print(f"ok: fe_mast (table form, dim X = {dim}): rhs, control, closed_loop, lyapunov equal "
          f"the Rust model's straight-line runner to 1e-12; the interface point is a parameter")
    return 0


def check_modal(xtask, repo, tmp) -> int:
    """The Python module of fe-array.toml (a plate and modal data); 0 if every check holds."""
    install(xtask, repo, tmp, spec=FE_ARRAY)
    fe = importlib.import_module("fe_array")
    m = fe.Model()
    assert m.dim == 40 and fe.MODES == 14, (m.dim, fe.MODES)
    assert m.state_names[16] == "q_2_1" and m.state_names[39] == "qdot_2_10", m.state_names
    rng = np.random.default_rng(5)
    if not same_as_rust(xtask, repo, tmp, FE_ARRAY, m, "fe_array", 40, rng):
        return 1
    worst = solve_ivp_matches_simulate(xtask, repo, tmp, FE_ARRAY, m, "fe_array")
    if worst is None:
        return 1
    xs = rng.uniform(-1, 1, (5, 40))
    same = [fe.Model(modals=FE_ARRAY_MODALS), fe.Model(modals=[None]),
            fe.Model(modals=({"attach": None},))]
    for other in same:
        if not np.array_equal(other.closed_loop(xs), m.closed_loop(xs)):
            print("FAIL: the spec's modals given back change the model", file=sys.stderr)
            return 1
    for change in [[{"attach": [0.0, 0.0, 0.7]}], [{"damping": 2.0}]]:
        if np.array_equal(fe.Model(modals=change).closed_loop(xs), m.closed_loop(xs)):
            print(f"FAIL: modals={change} does not change the model", file=sys.stderr)
            return 1
    module, model = fe.__doc__ or "", fe.Model.__doc__ or ""
    keywords = list(inspect.signature(fe.Model).parameters)
    if not all([
        raises(lambda: fe.Model(modals=[{"attach": [0.1, 0.0, 0.6]}]), ValueError,
               "interface point r1 of mast", "structural zero"),
        raises(lambda: fe.Model(modals=[{"damping": -1.0}]), ValueError,
               "damping of mast must be finite and >= 0"),
        raises(lambda: fe.Model(modals=[{}, {}]), ValueError,
               "modals must have 1 entries, found 2"),
        raises(lambda: fe.Model(modals=[{"attach": [0.0, 0.6]}]), ValueError,
               "attach must be 3 numbers"),
        raises(lambda: fe.Model(modals=[{"atach": [0.0, 0.0, 0.6]}]), TypeError, "`atach`"),
        raises(lambda: fe.Model(modal=[]), TypeError, "plates, modals"),
    ]):
        return 1
    checks = [
        ("the signature", keywords == ["formulation", "inertia", "k", "alpha", "plates",
                                       "modals"]),
        ("the module's docstring", "mast: 10 modes" in module and "modal data" in module),
        ("Model's docstring", "modals       a list with one dict per appendage" in model
         and "mast: structural zeros (only 0): attach[0], attach[1]" in model),
    ]
    for what, ok in checks:
        if not ok:
            print(f"FAIL: fe_array {what}: {module!r} {model!r} {keywords}", file=sys.stderr)
            return 1
    print(f"ok: fe_array (a plate and modal data) equals the Rust model bit for bit; solve_ivp "
          f"within {worst:.1e} of simulate; modal parameters round trip, take effect, and the "
          f"structural zeros are refused with the Rust message")
    return 0


def main() -> int:
    xtask = str(pathlib.Path(sys.argv[1]).resolve())
    repo = str(pathlib.Path(__file__).resolve().parents[2])
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        install(xtask, repo, tmp)
        paper = importlib.import_module("paper")
        m = paper.Model()
        assert m.dim == 16 and len(m.state_names) == 16, (m.dim, m.state_names)
        assert m.state_names[9] == "w1" and m.state_names[15] == "qdot_2_1_1", m.state_names

        subprocess.run([xtask, "simulate", "--k", "1,5", "--out", str(tmp / "sim")],
                       cwd=repo, check=True, capture_output=True)
        x0 = np.zeros(16)
        x0[[4, 5, 7, 8]] = [-1.0, 1.0, -1.0, -1.0]
        worst = 0.0
        for k in [1, 5]:
            with open(tmp / "sim" / f"paper-k{k}.csv") as f:
                reference = {float(r["t"]): float(r["norm"]) for r in csv.DictReader(f)}
            model = paper.Model(k=float(k))
            sol = solve_ivp(lambda t, x: model.closed_loop(x), (0.0, 40.0), x0, method="DOP853",
                            rtol=1e-10, atol=1e-13, t_eval=TIMES)
            assert sol.success, sol.message
            for t, x in zip(sol.t, sol.y.T):
                want = next(v for s, v in reference.items() if abs(s - t) < 1e-9)
                rel = abs(np.linalg.norm(x) - want) / want
                worst = max(worst, rel)
                if rel > 1e-6:
                    print(f"FAIL: k = {k}, t = {t}: {np.linalg.norm(x)} vs {want}", file=sys.stderr)
                    return 1

        rng = np.random.default_rng(7)
        xs = rng.uniform(-1, 1, (200, 16))
        fs = rng.uniform(-1, 1, (200, 3))
        for name, batch, single in [
            ("closed_loop", m.closed_loop(xs), [m.closed_loop(x) for x in xs]),
            ("control", m.control(xs), [m.control(x) for x in xs]),
            ("lyapunov", m.lyapunov(xs), [m.lyapunov(x) for x in xs]),
            ("jacobian", m.jacobian(xs), [m.jacobian(x) for x in xs]),
            ("rhs", m.rhs(xs, fs), [m.rhs(x, f) for x, f in zip(xs, fs)]),
        ]:
            if not np.array_equal(batch, np.array(single)):
                print(f"FAIL: the batch of {name} differs from its single calls", file=sys.stderr)
                return 1
        if not conversions(paper, m) or not documented(paper):
            return 1
        try:
            paper.Model(k=-1.0)
            print("FAIL: k = -1 accepted", file=sys.stderr)
            return 1
        except ValueError as e:
            assert str(e) == "the gain k must be finite and >= 0, found -1e0", str(e)
        try:
            paper.Model(kk=1.0)
            return 1
        except TypeError as e:
            assert "kk" in str(e), str(e)
        m2 = paper.Model(formulation="consistent", plates=[{"density": 1.5}, {}])
        assert not np.array_equal(m2.closed_loop(xs[0]), m.closed_loop(xs[0]))
        m3 = paper.Model(k=None, plates=({"density": None}, None))
        assert np.array_equal(m3.closed_loop(xs[0]), m.closed_loop(xs[0]))
        if not venvs(xtask, repo, tmp, xs[0], m.closed_loop(xs[0])):
            return 1
        if check_beams(xtask, repo, tmp):
            return 1
        if ("--modal" in sys.argv[2:] or os.environ.get("PLATES_CHECK_MODAL") == "1") \
                and (check_modal(xtask, repo, tmp) or check_modal_tables(xtask, repo, tmp)):
            return 1

        install(xtask, repo, tmp, "3x3")
        p33 = importlib.import_module("paper_3x3")
        m3 = p33.Model()
        xs = rng.uniform(-0.1, 0.1, (10_000, m3.dim))
        for _ in range(3):
            t0 = time.perf_counter()
            m3.closed_loop(xs)
            batch = (time.perf_counter() - t0) / len(xs)
            t0 = time.perf_counter()
            for x in xs:
                m3.closed_loop(x)
            single = (time.perf_counter() - t0) / len(xs)
        print(f"3x3 closed_loop: batch of 10^4 states {batch * 1e9:.0f} ns per state, "
              f"10^4 single calls {single * 1e9:.0f} ns per call")
        print(f"ok: solve_ivp on the Python module reproduces simulate's norms within "
              f"{worst:.1e}; batches equal single calls bit for bit; what NumPy converts is "
              f"accepted, the rest raises saying why; docstrings; exports from inside venvs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
