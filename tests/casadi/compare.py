#!/usr/bin/env python3
"""Runs `cargo xtask bench --json` and closed_loop.py alternately (ROUNDS times each, so both
see the same machine load), and prints the Markdown table of RESULTS.md: per grid each
engine's ns per call over the rounds (by default the least disturbed round, see
`--statistic`), the ratios, and flops per ns.

    python3 tests/casadi/compare.py [--rounds 2] [--modes 1x1,3x3,10x10,20x20] [--statistic min]

On a shared host another tenant's load only ever adds time, and it adds more to the table
form (bound by loads from the L1 cache, a resource an SMT sibling shares) than to CasADi's
scalar code: medians over rounds then compare the noise as much as the code. The minimum over
the rounds of each round's median batch is the estimate of the undisturbed cost, taken the same
way for every engine; `--statistic median` gives the median over the rounds instead.

Needs the Python with casadi (see README.md); the raw JSON of every round is written to
target/casadi/compare.json.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def xtask_bench(modes, formulation, cpu, generated_only):
    """Rows of `cargo xtask bench --json` in the form the generator picks for each grid; the
    engines of a build for `cpu` (other than the baseline) are tagged `@cpu`."""
    cmd = ["cargo", "xtask", "bench", "--json", "--modes", modes, "--form", "auto",
           "--no-compile-time", "--formulation", formulation]
    if cpu != "baseline":
        cmd += ["--target-cpu", cpu]
    if generated_only:
        cmd += ["--generated-only"]
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True).stdout
    rows = json.loads(out)["results"]
    for row in rows:
        if cpu != "baseline" and row["engine"] != "evaluator":
            row["engine"] = f"{row['engine']}@{cpu}"
    return rows


def casadi_bench(modes, variants, formulation):
    out = subprocess.run([sys.executable, os.path.join(HERE, "closed_loop.py"), "--modes", modes,
                          "--variants", variants, "--no-check", "--formulation", formulation],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--modes", default="1x1,3x3,10x10,20x20")
    parser.add_argument("--variants", default="default,cse+codegen_scalars")
    parser.add_argument("--formulation", default="paper")
    parser.add_argument("--statistic", choices=["min", "median"], default="min",
                        help="how the rounds' values of one engine are combined")
    parser.add_argument("--target-cpus", default="baseline",
                        help="comma-separated Rust builds: baseline (no flags) or a -C target-cpu")
    args = parser.parse_args()
    cpus = args.target_cpus.split(",")

    times = {}  # (grid, engine) -> [ns per call, one per round]
    modal = {}
    flops = {}
    forms = {}
    raw = []
    for r in range(args.rounds):
        rust = []
        for i, cpu in enumerate(cpus):
            print(f"round {r + 1}/{args.rounds}: cargo xtask bench ({cpu})", file=sys.stderr)
            rust += xtask_bench(args.modes, args.formulation, cpu, generated_only=i > 0)
        print(f"round {r + 1}/{args.rounds}: closed_loop.py", file=sys.stderr)
        cas = casadi_bench(args.modes, args.variants, args.formulation)
        raw.append({"xtask": rust, "casadi": cas})
        for row in rust + cas["results"]:
            times.setdefault((row["modes"], row["engine"]), []).append(row["ns_per_call"])
            modal[row["modes"]] = row["modal_coordinates"]
            if "adds_plus_muls" in row:
                flops[row["modes"]] = row["adds_plus_muls"]
            if "form" in row:
                forms[row["modes"]] = row["form"]
    os.makedirs(os.path.join(ROOT, "target", "casadi"), exist_ok=True)
    with open(os.path.join(ROOT, "target", "casadi", "compare.json"), "w") as f:
        json.dump(raw, f, indent=1)

    combine = min if args.statistic == "min" else statistics.median
    med = {key: combine(v) for key, v in times.items()}
    grids = args.modes.split(",")
    casadi_engines = [f"casadi-c/{v}" for v in args.variants.split(",")]
    tags = ["" if c == "baseline" else f"@{c}" for c in cpus]
    header = ["modes", "N", "form"]
    header += [f"generated{t} ns" for t in tags] + [f"baked{t} ns" for t in tags]
    header += ["evaluator ns"] + [f"{e} ns" for e in casadi_engines]
    header += [f"gen{t}/best CasADi" for t in tags] + ["gen flops"]
    header += [f"gen{t} flops/ns" for t in tags]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for g in grids:
        gen = [med.get((g, f"generated{t}")) for t in tags]
        baked = [med.get((g, f"baked{t}")) for t in tags]
        ev = med.get((g, "evaluator"))
        cas = [med.get((g, e)) for e in casadi_engines]
        best = min((c for c in cas if c is not None), default=None)
        fl = flops.get(g)

        def cell(v, fmt="{:.1f}"):
            return "-" if v is None else fmt.format(v)

        row = [g, str(modal[g]), forms.get(g, "-")]
        row += [cell(x) for x in gen] + [cell(x) for x in baked] + [cell(ev)]
        row += [cell(c) for c in cas]
        row += [cell(x / best if best and x else None, "{:.2f}") for x in gen]
        row += [cell(fl, "{}")] + [cell(fl / x if fl and x else None, "{:.2f}") for x in gen]
        print("| " + " | ".join(row) + " |")
    which = "minimum" if args.statistic == "min" else "median"
    print(f"\nrounds: {args.rounds}; each cell is the {which} over the rounds of the median of 31 "
          "batches of >= 20 ms", file=sys.stderr)
    for key, v in sorted(times.items()):
        print(f"  {key[0]:>6} {key[1]:28s} " + " ".join(f"{x:.1f}" for x in v), file=sys.stderr)


if __name__ == "__main__":
    main()
