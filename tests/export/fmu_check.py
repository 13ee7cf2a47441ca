"""The FMU export of the paper's spec against `cargo xtask simulate`.

Exports `paper.fmu` with the xtask binary, validates it with FMPy (no problems allowed), and
simulates it with FMPy's `simulate_fmu` (CVode, relative tolerance 1e-10) from the paper's
X(0) for k = 1 and k = 5; `norm` at t = 5, 10, 20, 40 must equal the `norm` column of
`cargo xtask simulate --k 1,5` (DOP853, rtol 1e-9) to 1e-6 relative. Every refused value
logs its reason through the importer's logger: `formulation = 7`, a Real value reference that
cannot be set (a derivative), an Integer one that does not exist, a Boolean.

    python tests/export/fmu_check.py target/release/xtask
"""

import csv
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Model, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
                       fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, calloc, free)
from fmpy.validation import validate_fmu

TIMES = [5.0, 10.0, 20.0, 40.0]
TOLERANCE = 1e-6


def check_refusals(fmu: str, md) -> int:
    """Each refused call fails with fmi2Error and logs a reason that names what was refused."""
    messages = []

    def logger(_environment, _name, _status, _category, message):
        messages.append(message.decode("utf-8"))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    directory = extract(fmu)
    model = FMU2Model(guid=md.guid, unzipDirectory=directory,
                      modelIdentifier=md.modelExchange.modelIdentifier, instanceName="refusals")
    model.instantiate(callbacks=callbacks)
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    reference = {v.name: v.valueReference for v in md.modelVariables}
    cases = [
        (lambda: model.setInteger([reference["formulation"]], [7]), "formulation = 7"),
        (lambda: model.setInteger([5], [1]), "no Integer variable has the value reference 5"),
        (lambda: model.setReal([reference["der(g11)"]], [1.0]), "it is a derivative"),
        (lambda: model.setBoolean([0], [True]), "has no Boolean variables"),
    ]
    for call, reason in cases:
        before = len(messages)
        try:
            call()
        except FMICallException:
            pass
        else:
            print(f"FAIL: the call that should log {reason!r} was accepted", file=sys.stderr)
            return 1
        logged = messages[before:]
        if not any(reason in m for m in logged):
            print(f"FAIL: refused without logging {reason!r}; logged: {logged}", file=sys.stderr)
            return 1
        print(f"refused with the reason: {logged[-1]}")
    model.freeInstance()
    return 0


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
        if check_refusals(fmu, md):
            return 1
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
