"""The FMU export of the paper's spec against `cargo xtask simulate`.

Exports `paper.fmu` with the xtask binary, validates it with FMPy (no problems allowed), and
simulates it with FMPy's `simulate_fmu` (CVode, relative tolerance 1e-10) from the paper's
X(0) for k = 1 and k = 5; `norm` at t = 5, 10, 20, 40 must equal the `norm` column of
`cargo xtask simulate --k 1,5` (DOP853, rtol 1e-9) to 1e-6 relative. Every refused value
logs its reason through the importer's logger: `formulation = 7`, a Real value reference that
cannot be set (a derivative), an Integer one that does not exist, a Boolean.

Then the same for `boom-craft.toml` (two plates and two beams), briefly: it validates, declares
every runtime parameter of the beams by its sweep name (`boom-1.mass_per_length`, ...) with the
spec's value as its start, its `norm` at t = 2.5, 5 for k = 5 equals `cargo xtask simulate
--t-end 5` to 1e-6 relative, a free beam parameter (the damping of boom-2) changes the
trajectory, and one its tip body fixes (the length of boom-1) or a structural zero (the root
r2 of boom-1) is refused with the model's message in the log. And for `fe-array.toml` (a plate
and the appendage `mast` from finite-element modal data): it validates, declares `mast.attach.1..3`
and `mast.damping` with the spec's values, its `norm` at t = 2.5, 5 for k = 5 equals `cargo
xtask simulate --t-end 5` to 1e-6 relative, the damping of the mast changes the trajectory and
a structural zero (the interface point's r1) is refused with the model's message. The same for
`fe-mast.toml` (its model in the table form, the interface point off every axis): there moving
the interface point changes the trajectory instead.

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


BEAM_TIMES = [2.5, 5.0]

# The runtime parameters of the beams of boom-craft.toml and their spec values.
BEAM_PARAMETERS = {
    "boom-1.root.1": 0.5, "boom-1.root.2": 0.0, "boom-1.root.3": 0.1, "boom-1.length": 2.0,
    "boom-1.mass_per_length": 0.1, "boom-1.bending_stiffness.1": 0.5,
    "boom-1.bending_stiffness.2": 0.8, "boom-1.tip_mass": 0.05, "boom-1.tip_inertia": 0.001,
    "boom-1.tip_axial_inertia": 0.0005, "boom-1.damping": 0.0,
    "boom-2.root.1": -0.5, "boom-2.root.2": 0.0, "boom-2.root.3": 0.0, "boom-2.length": 1.5,
    "boom-2.mass_per_length": 0.08, "boom-2.bending_stiffness.1": 0.4,
    "boom-2.bending_stiffness.2": 0.4, "boom-2.tip_mass": 0.0, "boom-2.tip_inertia": 0.0,
    "boom-2.tip_axial_inertia": 0.0, "boom-2.damping": 0.005,
}


def refused_parameter(fmu: str, md, name: str, value: float, words) -> bool:
    """Setting `name` to `value` makes the end of initialisation fail with every one of
    `words` in the logged message."""
    messages = []

    def logger(_environment, _name, _status, _category, message):
        messages.append(message.decode("utf-8"))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    model = FMU2Model(guid=md.guid, unzipDirectory=extract(fmu),
                      modelIdentifier=md.modelExchange.modelIdentifier, instanceName="beams")
    model.instantiate(callbacks=callbacks)
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    reference = {v.name: v.valueReference for v in md.modelVariables}
    model.setReal([reference[name]], [value])
    try:
        model.exitInitializationMode()
    except FMICallException:
        pass
    else:
        print(f"FAIL: {name} = {value} was accepted", file=sys.stderr)
        return False
    if not any(all(w in m for w in words) for m in messages):
        print(f"FAIL: {name} = {value} refused without a message with {words}; logged: "
              f"{messages}", file=sys.stderr)
        return False
    print(f"{name} = {value} refused with the reason: {messages[-1]}")
    model.freeInstance()
    return True


def norms_match_simulate(xtask: str, repo: str, tmp: pathlib.Path, spec: str, fmu: str,
                         changed: dict) -> tuple[float, dict] | None:
    """`norm` of the FMU at BEAM_TIMES (k = 5) against `cargo xtask simulate --spec
    model-spec/SPEC.toml --t-end 5`, printed per time; also the run with the start values
    `changed`. Returns the worst relative difference and both runs, or None (after saying why)
    when a difference is above TOLERANCE."""
    subprocess.run([xtask, "simulate", "--spec", f"model-spec/{spec}.toml", "--k", "5",
                    "--t-end", "5", "--out", str(tmp / f"{spec}-sim")],
                   cwd=repo, check=True, capture_output=True)
    with open(tmp / f"{spec}-sim" / "consistent-k5.csv") as f:
        reference = {float(r["t"]): float(r["norm"]) for r in csv.DictReader(f)}
    runs = {}
    for label, start in [("spec", {"k": 5.0}), ("changed", {"k": 5.0, **changed})]:
        runs[label] = simulate_fmu(fmu, stop_time=BEAM_TIMES[-1], relative_tolerance=1e-10,
                                   output_interval=0.05, output=["norm"], start_values=start)
    worst = 0.0
    for t in BEAM_TIMES:
        i = int(np.argmin(np.abs(runs["spec"]["time"] - t)))
        want = next(v for s, v in reference.items() if abs(s - t) < 1e-9)
        got = float(runs["spec"]["norm"][i])
        rel = abs(got - want) / abs(want)
        worst = max(worst, rel)
        print(f"{spec}, k = 5, t = {t:>4}: FMU {got:.10e}, simulate {want:.10e}, "
              f"relative difference {rel:.2e}")
        if rel > TOLERANCE:
            print(f"FAIL: above {TOLERANCE}", file=sys.stderr)
            return None
    return worst, runs


def check_beams(xtask: str, repo: str, tmp: pathlib.Path) -> int:
    """The FMU of boom-craft.toml (plates and beams); 0 if every check holds."""
    subprocess.run([xtask, "export", "--spec", "model-spec/boom-craft.toml", "--to", "fmu",
                    "--out", str(tmp / "boom-fmu")], cwd=repo, check=True, capture_output=True)
    fmu = str(tmp / "boom-fmu" / "boom_craft.fmu")
    problems = validate_fmu(fmu)
    if problems:
        print("FAIL: FMPy finds problems in boom_craft.fmu:", *problems, sep="\n  ",
              file=sys.stderr)
        return 1
    md = read_model_description(fmu)
    declared = {v.name: v for v in md.modelVariables}
    for name, value in BEAM_PARAMETERS.items():
        v = declared.get(name)
        if v is None or v.causality != "parameter" or float(v.start) != value:
            print(f"FAIL: {name} is not a parameter with start {value}: "
                  f"{v and (v.causality, v.start)}", file=sys.stderr)
            return 1
    compared = norms_match_simulate(xtask, repo, tmp, "boom-craft", fmu, {"boom-2.damping": 0.05})
    if compared is None:
        return 1
    worst, runs = compared
    if np.array_equal(runs["spec"]["norm"], runs["changed"]["norm"]):
        print("FAIL: boom-2.damping = 0.05 does not change the trajectory", file=sys.stderr)
        return 1
    if not refused_parameter(fmu, md, "boom-1.length", 2.5,
                             ["length of boom-1", "fixed at 2e0"]):
        return 1
    if not refused_parameter(fmu, md, "boom-1.root.2", 0.1,
                             ["root r2 of boom-1", "structural zero"]):
        return 1
    print(f"ok: boom_craft.fmu validates with no problems; its {len(BEAM_PARAMETERS)} beam "
          f"parameters are declared with the spec's values; norm at t = 2.5, 5 for k = 5 "
          f"within {worst:.1e} relative of simulate; a free beam parameter takes effect, fixed "
          f"ones are refused with the model's message")
    return 0


# The runtime parameters of the modal appendage `mast` of each spec with modal data, and their
# spec values; fe-array's interface point lies on e3 (r1 is a structural zero), fe-mast's
# (emitted in the table form) off every axis.
MODAL_SPECS = {
    "fe-array": {"mast.attach.1": 0.0, "mast.attach.2": 0.0, "mast.attach.3": 0.6,
                 "mast.damping": 1.0},
    "fe-mast": {"mast.attach.1": 0.2, "mast.attach.2": -0.1, "mast.attach.3": 0.6,
                "mast.damping": 1.0},
}


def check_modal(xtask: str, repo: str, tmp: pathlib.Path, spec: str) -> int:
    """The FMU of a spec with modal data (`fe-array`, `fe-mast`); 0 if every check holds."""
    model = spec.replace("-", "_")
    spec_file = f"model-spec/{spec}.toml"
    parameters = MODAL_SPECS[spec]
    subprocess.run([xtask, "export", "--spec", spec_file, "--to", "fmu",
                    "--out", str(tmp / f"{spec}-fmu")], cwd=repo, check=True,
                   capture_output=True)
    fmu = str(tmp / f"{spec}-fmu" / f"{model}.fmu")
    problems = validate_fmu(fmu)
    if problems:
        print(f"FAIL: FMPy finds problems in {model}.fmu:", *problems, sep="\n  ",
              file=sys.stderr)
        return 1
    md = read_model_description(fmu)
    declared = {v.name: v for v in md.modelVariables}
    for name, value in parameters.items():
        v = declared.get(name)
        if v is None or v.causality != "parameter" or float(v.start) != value:
            print(f"FAIL: {name} is not a parameter with start {value}: "
                  f"{v and (v.causality, v.start)}", file=sys.stderr)
            return 1
    structural_zero = parameters["mast.attach.1"] == 0.0
    if structural_zero and "structural zero" not in (declared["mast.attach.1"].description or ""):
        print("FAIL: the description of mast.attach.1 does not say it is a structural zero",
              file=sys.stderr)
        return 1
    compared = norms_match_simulate(xtask, repo, tmp, spec, fmu, {"mast.damping": 10.0})
    if compared is None:
        return 1
    worst, runs = compared
    if np.array_equal(runs["spec"]["norm"], runs["changed"]["norm"]):
        print("FAIL: mast.damping = 10 does not change the trajectory", file=sys.stderr)
        return 1
    if structural_zero and not refused_parameter(fmu, md, "mast.attach.1", 0.1,
                                                 ["interface point r1 of mast",
                                                  "structural zero"]):
        return 1
    if not structural_zero:
        # Off every axis, the interface point is free: moving it changes the trajectory.
        moved = simulate_fmu(fmu, stop_time=BEAM_TIMES[-1], relative_tolerance=1e-10,
                             output_interval=0.05, output=["norm"],
                             start_values={"k": 5.0, "mast.attach.1": 0.3})
        if np.array_equal(runs["spec"]["norm"], moved["norm"]):
            print("FAIL: mast.attach.1 = 0.3 does not change the trajectory", file=sys.stderr)
            return 1
    print(f"ok: {model}.fmu validates with no problems; its {len(parameters)} modal "
          f"parameters are declared with the spec's values; norm at t = 2.5, 5 for k = 5 "
          f"within {worst:.1e} relative of simulate; the mast's damping takes effect"
          + (", a structural zero is refused with the model's message" if structural_zero
             else ", so does its interface point"))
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
        if check_beams(xtask, repo, tmp):
            return 1
        for spec in MODAL_SPECS:
            if check_modal(xtask, repo, tmp, spec):
                return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
