#!/usr/bin/env python3
"""An experiment on emitted code, not part of the toolchain: how much the speed of a model's
`closed_loop_into` depends on where the linker happens to place it. Builds copies of scratch
runners of `cargo xtask bench` with every function aligned to 64 bytes
(`-C llvm-args=-align-all-functions=6`) and 0, 16, 32 or 48 bytes of no-ops in front of the
body of `closed_loop_into`, times all copies alternately and prints, per runner and offset, the
lower decile of the batch times and the median over the rounds.

    python3 tests/casadi/alignment.py ROUNDS STATE_FILE target/scratch/bench-paper-10x10-tables-* ...

STATE_FILE holds the state, one number per line (see interleave.py). The copies are built
under target/alignment/. RESULTS.md and README.md ("Performance") report what it showed: the
straight-line stretches of the earlier table form ran 1.6x slower at two of the four offsets.
"""

import json
import os
import shutil
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MARKER = "pub fn closed_loop_into(&self, x: &[f64; DIM], dx: &mut [f64; DIM]) {"
OFFSETS = [0, 16, 32, 48]


def build(runner, offset, work):
    """A copy of `runner` with `offset` bytes of no-ops at the start of closed_loop_into."""
    name = f"{os.path.basename(runner.rstrip('/'))}-at{offset}"
    crate = os.path.join(work, name)
    shutil.rmtree(crate, ignore_errors=True)
    shutil.copytree(runner, crate, ignore=shutil.ignore_patterns("target"))
    model = os.path.join(crate, "src", "model.rs")
    with open(model) as f:
        text = f.read()
    if MARKER not in text:
        sys.exit(f"{model}: no `{MARKER}`")
    if offset:
        pad = f'unsafe {{ core::arch::asm!(".nops {offset}", options(nomem, nostack, preserves_flags)) }}'
        text = text.replace(MARKER, MARKER + pad, 1)
    with open(model, "w") as f:
        f.write(text)
    toml = os.path.join(crate, "Cargo.toml")
    with open(toml) as f:
        lines = [f'name = "{name}"' if line.startswith("name = ") else line
                 for line in f.read().splitlines()]
    with open(toml, "w") as f:
        f.write("\n".join(lines) + "\n")
    env = dict(os.environ, RUSTFLAGS="-C llvm-args=-align-all-functions=6")
    subprocess.run(["cargo", "build", "--release", "--quiet", "--target-dir",
                    os.path.join(work, "target")], cwd=crate, env=env, check=True)
    return name, os.path.join(work, "target", "release", name)


def main():
    rounds, state_file, runners = int(sys.argv[1]), sys.argv[2], sys.argv[3:]
    work = os.path.join(ROOT, "target", "alignment")
    os.makedirs(work, exist_ok=True)
    with open(state_file) as f:
        state = f.read()
    copies = [build(r, off, work) for r in runners for off in OFFSETS]
    times = {name: [] for name, _ in copies}
    for _ in range(rounds):
        for name, exe in copies:
            out = subprocess.run([exe, "consistent", "41", "2e6"], input=state,
                                 capture_output=True, text=True, check=True).stdout
            batches = sorted(json.loads(out)["per_call_ns"])
            times[name].append(batches[len(batches) // 10])
    for name, _ in copies:
        t = times[name]
        print(f"{name:60} lower decile {min(t):8.1f} ns   median {statistics.median(t):8.1f} ns")


if __name__ == "__main__":
    main()
