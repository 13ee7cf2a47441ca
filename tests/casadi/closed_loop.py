#!/usr/bin/env python3
"""The CasADi bar: the paper's closed loop built with CasADi symbolics, exported to C,
compiled with gcc and timed, to compare with the generated Rust (`cargo xtask bench`).

For each mode grid the script
1. computes the constants (mu_k, kappa_k, b_k, J, C, L or S) in closed form, following
   the README's section "The model" (products of one-dimensional integrals), with the numbers baked in;
2. builds X -> dX with CasADi SX in the README's state layout, already reduced to the closed
   loop (the gyroscopic terms w x K cancel): A wdot = -k w + tau + sum (kappa/mu) b q, with
   inv(A) as a constant DM, qddot_k = -(kappa_k/mu_k) q_k - (b_k . wdot)/mu_k and the
   Poisson equations d/dt g~_i = -w x (g~_i + e_i);
3. checks it at the benchmark state against the Rust evaluator and, at 1x1 and 3x3, the
   committed generated models (the `check` crate next to this file), to 1e-10;
4. emits C in several variants (CSE on or off, CasADi's codegen options), compiles each with
   `gcc -O3 -march=native` together with harness.c and times it (median ns per call).

Everything is written under target/casadi/ of the workspace (not committed). See README.md.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time
import tomllib

import casadi as ca
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

# The C variants: (label, Function options, CodeGenerator options).
VARIANTS = [
    ("default", {}, {"with_header": True}),
    ("cse", {"cse": True}, {"with_header": True}),
    ("cse+codegen_scalars", {"cse": True}, {"with_header": True, "codegen_scalars": True}),
    ("cse+avoid_stack", {"cse": True}, {"with_header": True, "avoid_stack": True}),
]
GCC_FLAGS = ["-O3", "-march=native"]


# ---------------------------------------------------------------- constants (README, "The model")

def sin_integral(m, l):
    """int_0^l sin(m pi x / l) dx."""
    return l * (1 - (-1) ** m) / (m * math.pi)


def x_sin_integral(m, l):
    """int_0^l x sin(m pi x / l) dx."""
    return (-1) ** (m + 1) * l * l / (m * math.pi)


def plate_constants(plate):
    """mu, kappa, b (body coordinates) per mode, and the plate's J and C (body coordinates)."""
    if "axes" not in plate or "stiffness" not in plate:
        sys.exit(f"plate {plate.get('name')}: only explicit `axes` and `stiffness` are supported")
    l1, l2 = plate["size"]
    d = np.array(plate["offset"], dtype=float)
    rho, a = plate["density"], plate["stiffness"]
    rot = np.array(plate["axes"], dtype=float).T  # columns are the plate axes e'_j
    det = np.linalg.det(rot)
    m1, m2 = plate["modes"]

    # P = int p p^T dA with p = d + (x1, x2, 0) over [0, l1] x [0, l2] (plate frame).
    area = l1 * l2
    first = np.array([l1 * l1 * l2 / 2, l1 * l2 * l2 / 2, 0.0])  # int u, u = (x1, x2, 0)
    second = np.zeros((3, 3))  # int u u^T
    second[0, 0] = l1**3 * l2 / 3
    second[1, 1] = l1 * l2**3 / 3
    second[0, 1] = second[1, 0] = l1 * l1 * l2 * l2 / 4
    p = area * np.outer(d, d) + np.outer(d, first) + np.outer(first, d) + second
    j_plate = rho * (np.trace(p) * np.eye(3) - p)
    # r0 x n = det(R) R (p x e3), p x e3 = (p2, -p1, 0).
    flip = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    c_plate = rho * flip @ p @ flip.T
    frozen = rot @ j_plate @ rot.T
    cmat = rot @ c_plate @ rot.T

    mu, kappa, b = [], [], []
    for m in range(1, m1 + 1):
        for n in range(1, m2 + 1):
            beta = math.pi**2 * (m * m / (l1 * l1) + n * n / (l2 * l2))
            mu.append(rho * l1 * l2 / 4)
            kappa.append(rho * a * a * beta * beta * l1 * l2 / 4)
            p2_phi = sin_integral(m, l1) * (d[1] * sin_integral(n, l2) + x_sin_integral(n, l2))
            p1_phi = (d[0] * sin_integral(m, l1) + x_sin_integral(m, l1)) * sin_integral(n, l2)
            b.append(det * rot @ (rho * np.array([p2_phi, -p1_phi, 0.0])))
    return mu, kappa, b, frozen, cmat


def model_constants(spec, formulation):
    """All constants of the model: mu, kappa, B (3 x N), I + J and A."""
    mu, kappa, b = [], [], []
    frozen, cmat = np.zeros((3, 3)), np.zeros((3, 3))
    for plate in spec["plate"]:
        pm, pk, pb, pj, pc = plate_constants(plate)
        mu += pm
        kappa += pk
        b += pb
        frozen += pj
        cmat += pc
    inertia = np.diag(spec["body"]["inertia"]) + frozen
    bmat = np.array(b).T
    mu, kappa = np.array(mu), np.array(kappa)
    if formulation == "paper":
        amat = inertia - cmat
    else:
        amat = inertia - (bmat / mu) @ bmat.T
    if np.any(np.linalg.eigvalsh(amat) <= 0):
        sys.exit(f"A ({formulation}) is not positive definite")
    return mu, kappa, bmat, inertia, amat


# ---------------------------------------------------------------- the CasADi model

def closed_loop_function(spec, formulation, name, options):
    """X -> dX of the closed loop as a CasADi SX Function with the constants baked in."""
    mu, kappa, bmat, _, amat = model_constants(spec, formulation)
    n = len(mu)
    k = spec["control"]["k"]
    alpha = spec["control"]["alpha"]
    x = ca.SX.sym("x", 12 + 2 * n)
    g = [x[3 * i : 3 * i + 3] for i in range(3)]  # rows g~_i
    w = x[9:12]
    q = x[12 : 12 + n]
    qdot = x[12 + n :]
    tau = ca.vertcat(
        alpha[1] * g[1][2] - alpha[2] * g[2][1],
        alpha[2] * g[2][0] - alpha[0] * g[0][2],
        alpha[0] * g[0][1] - alpha[1] * g[1][0],
    )
    # Closed loop: the gyroscopic terms of f and of the body equation cancel.
    body = -k * w + tau + ca.mtimes(ca.DM(bmat * (kappa / mu)), q)
    wdot = ca.mtimes(ca.DM(np.linalg.inv(amat)), body)
    qddot = -ca.DM(kappa / mu) * q - ca.mtimes(ca.DM((bmat / mu).T), wdot)
    poisson = [-ca.cross(w, g[i] + ca.DM(np.eye(3)[i])) for i in range(3)]
    dx = ca.vertcat(*poisson, wdot, qdot, qddot)
    return ca.Function(name, [x], [dx], options)


# ---------------------------------------------------------------- the benchmark state

MASK = (1 << 64) - 1


class SplitMix:
    """The generator of xtask::bench::bench_state, bit for bit."""

    def __init__(self, seed):
        self.state = seed

    def next(self):
        self.state = (self.state + 0x9E3779B97F4A7C15) & MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def signed(self):
        return (self.next() >> 11) / float(1 << 52) - 1.0


def bench_state(n):
    """The state `cargo xtask bench` uses: rotation-based g~, |w| = 1, small q and qdot."""
    rng = SplitMix(0x5EED0F91A7E5)
    quat = [rng.signed() for _ in range(4)]
    norm = math.sqrt(sum(v * v for v in quat))
    a, b, c, d = (v / norm for v in quat)
    rot = [
        [a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)],
        [2 * (b * c + a * d), a * a - b * b + c * c - d * d, 2 * (c * d - a * b)],
        [2 * (b * d - a * c), 2 * (c * d + a * b), a * a - b * b - c * c + d * d],
    ]
    x = [rot[i][j] - (1.0 if i == j else 0.0) for i in range(3) for j in range(3)]
    w = [rng.signed() for _ in range(3)]
    wn = math.sqrt(sum(v * v for v in w))
    x += [v / wn for v in w]
    x += [1e-2 * rng.signed() for _ in range(n)]
    x += [1e-1 * rng.signed() for _ in range(n)]
    return x


# ---------------------------------------------------------------- checks, C, timing

def state_text(x):
    return "".join(f"{v!r}\n" for v in x)


def check_against_rust(spec_path, grid, formulation, x, ours, tolerance):
    """Compares CasADi's numeric evaluation with the evaluator and the generated code."""
    manifest = os.path.join(HERE, "check", "Cargo.toml")
    env = dict(os.environ)
    env.setdefault("CARGO_TARGET_DIR", os.path.join(ROOT, "target", "casadi", "check-target"))
    out = subprocess.run(
        ["cargo", "run", "--release", "--quiet", "--manifest-path", manifest, "--",
         spec_path, grid, formulation],
        input=state_text(x), capture_output=True, text=True, env=env, check=True,
    ).stdout
    scale = max(abs(v) for v in ours)
    report = {}
    for line in out.splitlines():
        label, *values = line.split()
        other = np.array([float(v) for v in values])
        diff = float(np.max(np.abs(other - ours)) / scale)
        report[label] = diff
        status = "ok" if diff < tolerance else "MISMATCH"
        print(f"  {grid}: CasADi vs {label}: max |diff| / max |dx| = {diff:.1e} {status}",
              file=sys.stderr)
        if diff >= tolerance:
            sys.exit(f"CasADi model disagrees with the {label} at {grid}")
    return report


def operation_counts(function):
    """Arithmetic operations of an SX Function: (adds + subs + muls + divs, negations)."""
    ops = [function.instruction_id(k) for k in range(function.n_instructions())]
    arith = sum(ops.count(op) for op in (ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV))
    return arith, ops.count(ca.OP_NEG)


def build_and_time(function, codegen, build_dir, x, flags):
    """Emits C for one variant, compiles it with the harness, runs it; returns its JSON."""
    name = function.name()
    source = f"{name}.c"
    cg = ca.CodeGenerator(source, codegen)
    cg.add(function)
    cg.generate(build_dir + os.sep)
    binary = os.path.join(build_dir, f"bench_{name}")
    started = time.time()
    subprocess.run(
        ["gcc", *flags, f"-DCL_NAME={name}", "-include", os.path.join(build_dir, f"{name}.h"),
         os.path.join(HERE, "harness.c"), os.path.join(build_dir, source), "-lm", "-o", binary],
        check=True,
    )
    compile_s = time.time() - started
    out = subprocess.run([binary], input=state_text(x), capture_output=True, text=True,
                         check=True).stdout
    result = json.loads(out)
    result["compile_s"] = compile_s
    result["c_lines"] = sum(1 for _ in open(os.path.join(build_dir, source)))
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--spec", default=os.path.join(ROOT, "model-spec", "paper.toml"))
    parser.add_argument("--formulation", choices=["paper", "consistent"])
    parser.add_argument("--modes", default="1x1,3x3,10x10,20x20")
    parser.add_argument("--variants", default=",".join(v[0] for v in VARIANTS),
                        help="comma-separated subset of: " + ", ".join(v[0] for v in VARIANTS))
    parser.add_argument("--no-check", action="store_true", help="skip the Rust comparison")
    parser.add_argument("--out", default=os.path.join(ROOT, "target", "casadi"))
    parser.add_argument("--flags", default=" ".join(GCC_FLAGS),
                        help="gcc optimisation flags (default: %(default)s)")
    args = parser.parse_args()
    flags = args.flags.split()

    with open(args.spec, "rb") as f:
        spec = tomllib.load(f)
    formulation = args.formulation or spec.get("formulation", "paper")
    chosen = args.variants.split(",")
    gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout.split("\n")[0]
    print(f"casadi {ca.__version__}, numpy {np.__version__}, {gcc}, flags {' '.join(flags)}",
          file=sys.stderr)
    results = []
    for grid in args.modes.split(","):
        m1, m2 = (int(v) for v in grid.lower().split("x"))
        grid_spec = dict(spec)
        grid_spec["plate"] = [dict(p, modes=[m1, m2]) for p in spec["plate"]]
        n = sum(m1 * m2 for _ in spec["plate"])
        x = bench_state(n)
        name = f"closed_loop_{m1}x{m2}"
        build_dir = os.path.join(args.out, f"{m1}x{m2}")
        os.makedirs(build_dir, exist_ok=True)
        plain = closed_loop_function(grid_spec, formulation, name, {})
        ours = np.array(plain(ca.DM(x))).ravel()
        if not args.no_check:
            check_against_rust(args.spec, grid, formulation, x, ours, 1e-10)
        for label, fopts, copts in VARIANTS:
            if label not in chosen:
                continue
            started = time.time()
            function = closed_loop_function(grid_spec, formulation, name, fopts)
            built = time.time() - started
            variant_dir = os.path.join(build_dir, label)
            os.makedirs(variant_dir, exist_ok=True)
            result = build_and_time(function, copts, variant_dir, x, flags)
            flops, negations = operation_counts(function)
            diff = float(np.max(np.abs(np.array(result["output"]) - ours)) / np.max(np.abs(ours)))
            row = {
                "modes": grid, "engine": f"casadi-c/{label}", "ns_per_call": result["ns_per_call"],
                "modal_coordinates": n, "instructions": function.n_instructions(),
                "flops": flops, "negations": negations,
                "calls_per_batch": result["calls_per_batch"], "work_size": result["sz_w"],
                "c_lines": result["c_lines"], "symbolic_s": round(built, 3),
                "gcc_s": round(result["compile_s"], 2), "diff_vs_casadi_eval": diff,
            }
            print(f"  {grid} {label}: {row['ns_per_call']:.1f} ns/call, "
                  f"{flops} flops, gcc {row['gcc_s']} s, diff {diff:.1e}",
                  file=sys.stderr)
            results.append(row)
    print(json.dumps({"casadi": ca.__version__, "gcc": gcc, "flags": flags,
                      "formulation": formulation, "results": results}, indent=1))


if __name__ == "__main__":
    main()
