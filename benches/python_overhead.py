"""The Python package's overhead against the CLI on the same job (docs/src/python.md).

    python benches/python_overhead.py [--rounds N] [--scene scenes/model_d.toml]

Run with the Python that has the package installed (e.g. the venv of scripts/test-python). The
two commands alternate, N rounds each (the machine's speed drifts), and the medians are
compared:

- cli:     `jetflex run SCENE --no-render --out DIR` (a process: simulate, analyse, write
           summary.json and trace.csv);
- python:  a process running `jetflex.run(Scene.load(SCENE)).save(DIR)` (the same work and
           files, plus the interpreter's start and `import jetflex`, numpy included);
- in-process: `jetflex.run(scene)` alone, timed inside the interpreter (no files), against the
           CLI process.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def cli_path() -> Path:
    meta = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"], cwd=ROOT, check=True, capture_output=True, text=True
    )
    return Path(json.loads(meta.stdout)["target_directory"]) / "release" / "jetflex"


def timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "model_d.toml"))
    args = ap.parse_args()
    cli = cli_path()
    tmp = Path(tempfile.mkdtemp())
    py_job = (
        "import sys, jetflex; jetflex.run(jetflex.Scene.load(sys.argv[1])).save(sys.argv[2])"
    )
    in_process = (
        "import sys, time, jetflex; s = jetflex.Scene.load(sys.argv[1]); t0 = time.perf_counter();"
        " jetflex.run(s); print(time.perf_counter() - t0)"
    )
    c, p, i = [], [], []
    for k in range(args.rounds):
        c.append(timed([str(cli), "run", args.scene, "--no-render", "--out", str(tmp / f"cli{k}")]))
        p.append(timed([sys.executable, "-c", py_job, args.scene, str(tmp / f"py{k}")]))
        out = subprocess.run([sys.executable, "-c", in_process, args.scene], check=True, capture_output=True, text=True)
        i.append(float(out.stdout.strip()))
    mc, mp, mi = statistics.median(c), statistics.median(p), statistics.median(i)
    print(f"{Path(args.scene).name}, {args.rounds} rounds alternated, medians:")
    print(f"  cli process              {mc:.3f} s  (all: {', '.join(f'{x:.3f}' for x in c)})")
    print(f"  python process + save    {mp:.3f} s  ({mp / mc:.2f}× the CLI)")
    print(f"  jetflex.run in-process   {mi:.3f} s  ({mi / mc:.2f}× the CLI process)")


if __name__ == "__main__":
    main()
