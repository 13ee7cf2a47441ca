#!/usr/bin/env python3
"""An experiment on emitted code, not part of the toolchain: rewrites every chain of additions
`t1 = a + b; t2 = t1 + c; t3 = t2 + d; ...` (each link used once) of length >= 4 in
`closed_loop_into` of a generated module as a balanced tree of additions over the same terms.
The chain's latency grows with N (one dependent addition per term); the tree's with log N.
Rounding changes at the 1e-16 level (the terms are added in another order).

    python3 tree_sums.py path/to/model.rs     # edits in place; run after sink_stores.py

RESULTS.md reports the outcome (the elastic torque sums are the two long chains).
"""

import re
import sys

ADD = re.compile(r"(\s*)let (t\d+) = (t\d+) \+ (\w+(?:\[\d+\])?|self\.c\[\d+\]);$")


def main():
    path = sys.argv[1]
    with open(path) as f:
        text = f.read()
    start = text.index("pub fn closed_loop_into")
    body_start = text.index("{", start) + 1
    end = text.index("\n    }\n", body_start)
    body = text[body_start:end].split("\n")

    uses = {}
    for line in body:
        rhs = line.split("=", 1)[1] if "=" in line else ""
        for name in re.findall(r"\bt\d+\b", rhs):
            uses[name] = uses.get(name, 0) + 1
    adds = {}
    for i, line in enumerate(body):
        m = ADD.match(line)
        if m:
            adds[m.group(2)] = (i, m.group(3), m.group(4), m.group(1))

    def is_link(name):
        return name in adds and uses.get(name, 0) == 1

    interior = {a for (_, a, _, _) in adds.values() if is_link(a)}
    removed, replaced, chains = set(), {}, 0
    for name, (i, left, right, indent) in adds.items():
        if name in interior:
            continue
        leaves, links, cur = [right], [], left
        while is_link(cur):
            links.append(cur)
            _, cur_left, cur_right, _ = adds[cur]
            leaves.append(cur_right)
            cur = cur_left
        leaves.append(cur)
        leaves.reverse()
        if len(leaves) < 4:
            continue
        chains += 1
        lines, count = [], [0]

        def tree(terms):
            if len(terms) == 1:
                return terms[0]
            mid = len(terms) // 2
            a, b = tree(terms[:mid]), tree(terms[mid:])
            count[0] += 1
            node = f"{name}_s{count[0]}"
            lines.append(f"{indent}let {node} = {a} + {b};")
            return node

        root = tree(leaves)
        lines[-1] = lines[-1].replace(f"let {root} =", f"let {name} =")
        replaced[i] = lines
        removed.update(adds[link][0] for link in links)
    out = []
    for i, line in enumerate(body):
        if i not in removed:
            out += replaced.get(i, [line])
    with open(path, "w") as f:
        f.write(text[:body_start] + "\n".join(out) + text[end:])
    print(f"{chains} chains rewritten", file=sys.stderr)


if __name__ == "__main__":
    main()
