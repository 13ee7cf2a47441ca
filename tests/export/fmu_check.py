"""The FMU export of the paper's spec against `cargo xtask simulate`.

Exports `paper.fmu` with the xtask binary, validates it with FMPy (no problems allowed), and
simulates it with FMPy's `simulate_fmu` (CVode, relative tolerance 1e-10) from the paper's
X(0) for k = 1 and k = 5; `norm` at t = 5, 10, 20, 40 must equal the `norm` column of
`cargo xtask simulate --k 1,5` (DOP853, rtol 1e-9) to 1e-6 relative.

    python tests/export/fmu_check.py target/release/xtask
"""

import csv
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

TIMES = [5.0, 10.0, 20.0, 40.0]
TOLERANCE = 1e-6


def main() -> int:
    xtask = str(pathlib.Path(sys.argv[1]).resolve())
    repo = str(pathlib.Path(__file__).resolve().parents[2])
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        subprocess.run([xtask, "export", "--to", "fmu", "--out", str(tmp / "fmu")],
                       cwd=repo, check=True, capture_output=True)
        fmu = str(tmp / "fmu" / "paper.fmu")
        problems = validate_fmu(fmu)
        if problems:
            print("FAIL: FMPy finds problems:", *problems, sep="\n  ", file=sys.stderr)
            return 1
        md = read_model_description(fmu)
        states = [v.name for v in md.modelVariables if v.derivative is None
                  and v.causality == "local" and not v.name.startswith("der(")]
        subprocess.run([xtask, "simulate", "--k", "1,5", "--out", str(tmp / "sim")],
                       cwd=repo, check=True, capture_output=True)
        worst = 0.0
        for k in ["1", "5"]:
            with open(tmp / "sim" / f"paper-k{k}.csv") as f:
                rows = list(csv.DictReader(f))
            reference = {float(r["t"]): float(r["norm"]) for r in rows}
            result = simulate_fmu(fmu, stop_time=40.0, relative_tolerance=1e-10,
                                  output_interval=0.05, output=["norm"],
                                  start_values={"k": float(k)})
            for t in TIMES:
                i = int(np.argmin(np.abs(result["time"] - t)))
                if abs(result["time"][i] - t) > 1e-9:
                    print(f"FAIL: no output at t = {t}", file=sys.stderr)
                    return 1
                want = next(v for s, v in reference.items() if abs(s - t) < 1e-9)
                got = float(result["norm"][i])
                rel = abs(got - want) / abs(want)
                worst = max(worst, rel)
                print(f"k = {k}, t = {t:>4}: FMU {got:.10e}, simulate {want:.10e}, "
                      f"relative difference {rel:.2e}")
                if rel > TOLERANCE:
                    print(f"FAIL: above {TOLERANCE}", file=sys.stderr)
                    return 1
        print(f"ok: paper.fmu validates with no problems ({len(states)} states); norm at "
              f"t = 5, 10, 20, 40 for k = 1, 5 within {worst:.1e} relative of simulate")
    return 0


if __name__ == "__main__":
    sys.exit(main())
