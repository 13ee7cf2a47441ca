"""The Python export of the paper's spec (and of its 3x3 grid, for the timing).

Builds the wheel with `cargo xtask export --to python`, installs it with pip into the running
interpreter's environment, and checks:
- `scipy.integrate.solve_ivp(lambda t, x: m.closed_loop(x), ...)` with DOP853 at rtol 1e-10
  reproduces the norms of `cargo xtask simulate --k 1,5` at t = 5, 10, 20, 40 to 1e-6;
- a batch call equals the row-by-row calls bit for bit, for every function;
- a wrong shape or dtype raises ValueError, a refused parameter raises ValueError with the
  message of the Rust `Model::new`, an unknown keyword TypeError;
and prints the cost per state of a batch of 10^4 states against 10^4 single calls at 3x3.

    python tests/export/python_check.py target/release/xtask
"""

import csv
import importlib
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

TIMES = [5.0, 10.0, 20.0, 40.0]


def install(xtask, repo, tmp, modes=None):
    out = tmp / ("wheel" + (modes or ""))
    args = [xtask, "export", "--to", "python", "--out", str(out)]
    if modes:
        args += ["--modes", modes]
    subprocess.run(args, cwd=repo, check=True, capture_output=True)
    wheel = next(out.glob("*.whl"))
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--force-reinstall",
                    "--no-deps", str(wheel)], check=True)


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
        for bad in [np.zeros(15), np.zeros((3, 15)), np.zeros(16, dtype=np.float32),
                    np.zeros((2, 2, 16))]:
            try:
                m.closed_loop(bad)
                print(f"FAIL: {bad.dtype} {bad.shape} accepted", file=sys.stderr)
                return 1
            except ValueError:
                pass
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
              f"{worst:.1e}; batches equal single calls bit for bit; bad input raises")
    return 0


if __name__ == "__main__":
    sys.exit(main())
