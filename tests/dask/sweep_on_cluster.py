"""A design study run as shards on a Dask cluster, checked against the same study run locally.

Each Dask task runs one shard of `cargo xtask sweep` (the xtask binary with `--shard I/N`) in
its own worker process; `cargo xtask sweep merge` joins the shards' outputs. The merged
`sweep.csv` must equal the local run's row for row, and every other file byte for byte.
This is the recipe of the README's "Beyond one machine", on a LocalCluster with two worker
processes instead of a real cluster.

    python tests/dask/sweep_on_cluster.py target/release/xtask
"""

import filecmp
import pathlib
import subprocess
import sys
import tempfile

from dask.distributed import Client, LocalCluster

STUDY = [
    "sweep",
    "--vary", "k=0.5:10:40:log",
    "--vary", "alpha=0.5:2:5",
    "--samples", "2",
    "--perturb", "plate-*.stiffness=normal(1, 0.05)",
]
SHARDS = 4


def shard(xtask: str, repo: str, i: int, out: str) -> str:
    """Runs shard i of SHARDS into out; returns out (raises if the command fails)."""
    subprocess.run(
        [xtask, *STUDY, "--shard", f"{i}/{SHARDS}", "--threads", "1", "--out", out],
        cwd=repo, check=True, capture_output=True,
    )
    return out


def main() -> int:
    xtask = str(pathlib.Path(sys.argv[1]).resolve())
    repo = str(pathlib.Path(__file__).resolve().parents[2])
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            futures = [client.submit(shard, xtask, repo, i, str(tmp / f"shard-{i}"), pure=False)
                       for i in range(1, SHARDS + 1)]
            dirs = client.gather(futures)
            workers = {w for w in client.who_has(futures).values() for w in w}
        subprocess.run([xtask, "sweep", "merge", *dirs, "--out", str(tmp / "merged")],
                       cwd=repo, check=True, capture_output=True)
        subprocess.run([xtask, *STUDY, "--out", str(tmp / "local")],
                       cwd=repo, check=True, capture_output=True)
        local = (tmp / "local" / "sweep.csv").read_text().splitlines()
        merged = (tmp / "merged" / "sweep.csv").read_text().splitlines()
        if len(local) != len(merged):
            print(f"FAIL: {len(merged)} merged rows, {len(local)} local", file=sys.stderr)
            return 1
        for n, (a, b) in enumerate(zip(local, merged)):
            if a != b:
                print(f"FAIL: row {n} differs:\n  local  {a}\n  merged {b}", file=sys.stderr)
                return 1
        names = sorted(p.name for p in (tmp / "local").iterdir())
        _, mismatch, errors = filecmp.cmpfiles(tmp / "local", tmp / "merged", names, shallow=False)
        if mismatch or errors:
            print(f"FAIL: files differ: {mismatch + errors}", file=sys.stderr)
            return 1
        print(f"ok: {len(local) - 1} rows in {SHARDS} shards on {len(workers)} Dask worker "
              f"process(es) equal the local run; {len(names)} files identical")
    return 0


if __name__ == "__main__":
    sys.exit(main())
