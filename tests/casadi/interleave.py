#!/usr/bin/env python3
"""Runs several benchmark binaries alternately, ROUNDS times, on one state file, and prints
per binary the minimum and the median over the rounds of its median ns per call. Alternating
spreads the machine's load over all of them, so their ratios stay meaningful on a busy host.

    python3 interleave.py ROUNDS STATE_FILE LABEL='BINARY ARGS' ...

A binary is either a scratch runner of `cargo xtask bench` (arguments: formulation, batches,
minimum batch length in ns; e.g. `target/scratch-target/release/bench-paper-3x3 paper 11 2e7`)
or a CasADi harness built by closed_loop.py (no arguments). Both read the state on stdin and
print JSON with `per_call_ns`. STATE_FILE holds the state, one number per line (for instance
`closed_loop.state_text(closed_loop.bench_state(N))`).
"""

import json
import statistics
import subprocess
import sys


def main():
    rounds = int(sys.argv[1])
    with open(sys.argv[2]) as f:
        state = f.read()
    commands = [a.split("=", 1) for a in sys.argv[3:]]
    results = {label: [] for label, _ in commands}
    for _ in range(rounds):
        for label, command in commands:
            out = subprocess.run(command.split(), input=state, capture_output=True, text=True,
                                 check=True).stdout
            results[label].append(statistics.median(json.loads(out)["per_call_ns"]))
    for label, values in results.items():
        print(f"{label:28s} min {min(values):9.1f} median {statistics.median(values):9.1f}  "
              + " ".join(f"{v:.0f}" for v in values))


if __name__ == "__main__":
    main()
