#!/usr/bin/env python3
"""Runs `cargo xtask bench --json` and closed_loop.py alternately (ROUNDS times each, so both
see the same machine load), and prints the Markdown table of RESULTS.md: per grid the
median over the rounds of each engine's ns per call, the ratios, and ns per modal coordinate.

    python3 tests/casadi/compare.py [--rounds 2] [--modes 1x1,3x3,10x10,20x20]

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


def xtask_bench(modes):
    out = subprocess.run(["cargo", "xtask", "bench", "--json", "--modes", modes],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return json.loads(out)["results"]


def casadi_bench(modes, variants):
    out = subprocess.run([sys.executable, os.path.join(HERE, "closed_loop.py"), "--modes", modes,
                          "--variants", variants, "--no-check"],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--modes", default="1x1,3x3,10x10,20x20")
    parser.add_argument("--variants", default="default,cse+codegen_scalars")
    args = parser.parse_args()

    times = {}  # (grid, engine) -> [ns per call, one per round]
    modal = {}
    flops = {}
    raw = []
    for r in range(args.rounds):
        print(f"round {r + 1}/{args.rounds}: cargo xtask bench", file=sys.stderr)
        rust = xtask_bench(args.modes)
        print(f"round {r + 1}/{args.rounds}: closed_loop.py", file=sys.stderr)
        cas = casadi_bench(args.modes, args.variants)
        raw.append({"xtask": rust, "casadi": cas})
        for row in rust + cas["results"]:
            times.setdefault((row["modes"], row["engine"]), []).append(row["ns_per_call"])
            modal[row["modes"]] = row["modal_coordinates"]
            if "adds_plus_muls" in row:
                flops[row["modes"]] = row["adds_plus_muls"]
    os.makedirs(os.path.join(ROOT, "target", "casadi"), exist_ok=True)
    with open(os.path.join(ROOT, "target", "casadi", "compare.json"), "w") as f:
        json.dump(raw, f, indent=1)

    med = {key: statistics.median(v) for key, v in times.items()}
    grids = args.modes.split(",")
    casadi_engines = [f"casadi-c/{v}" for v in args.variants.split(",")]
    header = ["modes", "N", "generated ns", "baked ns", "evaluator ns"]
    header += [f"{e} ns" for e in casadi_engines]
    header += ["eval/gen", "best CasADi/gen", "best CasADi/baked", "gen ns/N", "gen flops",
               "gen flops/ns"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for g in grids:
        gen = med.get((g, "generated"))
        baked = med.get((g, "baked"))
        ev = med.get((g, "evaluator"))
        cas = [med.get((g, e)) for e in casadi_engines]
        best = min((c for c in cas if c is not None), default=None)
        fl = flops.get(g)

        def cell(v, fmt="{:.1f}"):
            return "-" if v is None else fmt.format(v)

        row = [g, str(modal[g]), cell(gen), cell(baked), cell(ev)] + [cell(c) for c in cas]
        row += [cell(ev / gen if ev and gen else None, "{:.2f}"),
                cell(best / gen if best and gen else None, "{:.2f}"),
                cell(best / baked if best and baked else None, "{:.2f}"),
                cell(gen / modal[g] if gen else None, "{:.2f}"),
                cell(fl, "{}"), cell(fl / gen if fl and gen else None, "{:.2f}")]
        print("| " + " | ".join(row) + " |")
    print(f"\nrounds: {args.rounds}; each cell is the median over the rounds of the median of 31 "
          "batches of >= 20 ms", file=sys.stderr)
    for key, v in sorted(times.items()):
        print(f"  {key[0]:>6} {key[1]:28s} " + " ".join(f"{x:.1f}" for x in v), file=sys.stderr)


if __name__ == "__main__":
    main()
