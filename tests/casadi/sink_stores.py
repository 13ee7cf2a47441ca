#!/usr/bin/env python3
"""An experiment on emitted code, not part of the toolchain: rewrites `closed_loop_into` of a
generated module so that every `dx[i] = tK;` follows the definition of `tK` (copies
`dx[i] = x[j];` go first), instead of all stores at the end of the function. At large grids
the emitted order keeps every output live until the end, and the compiler spills them.

    python3 sink_stores.py target/scratch/bench-paper-20x20/src/model.rs   # edits in place

Run it on a copy of a scratch crate (rename the package), build that crate in release and
time it with interleave.py next to the original; RESULTS.md reports the outcome.
"""

import re
import sys


def main():
    path = sys.argv[1]
    with open(path) as f:
        text = f.read()
    start = text.index("pub fn closed_loop_into")
    body_start = text.index("{", start) + 1
    end = text.index("\n    }\n", body_start)
    body = text[body_start:end].split("\n")
    stores = [line for line in body if line.strip().startswith("dx[")]
    others = [line for line in body if not line.strip().startswith("dx[")]
    after, first = {}, []
    for line in stores:
        m = re.match(r"\s*dx\[\d+\] = (t\d+);", line)
        if m:
            after.setdefault(m.group(1), []).append(line)
        else:
            first.append(line)
    out = []
    for line in others:
        out.append(line)
        m = re.match(r"\s*let (t\d+) =", line)
        if m and m.group(1) in after:
            out += after.pop(m.group(1))
    if after:
        sys.exit("some stores name values that are never defined")
    with open(path, "w") as f:
        f.write(text[:body_start] + "\n".join(first + out) + text[end:])


if __name__ == "__main__":
    main()
