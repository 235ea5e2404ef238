#!/usr/bin/env python3
"""Executes a notebook afresh and checks that it showed what it says (scripts/test-python runs it
on python/examples/quickstart.ipynb, in the venv where the wheel is installed).

    python scripts/run-notebook.py [NOTEBOOK] [--timeout S] [--out EXECUTED.ipynb]

The committed notebook must be clean (no outputs, no execution counts): it is read, never
written. A copy is executed with nbclient in the notebook's folder (the cwd a user has), every
cell within --timeout seconds, and the run fails on:

- a cell that raises (the error and the cell are printed);
- any output on stderr (a warning, e.g. an actuator outside its measured envelope);
- a cell tagged ``expect-png`` without an ``image/png`` output (a matplotlib figure), or one
  tagged ``expect-mp4`` without an HTML ``<video`` output embedding ``data:video/mp4;base64,``;
  and a notebook without any such tags.

The executed copy goes to --out if given (never the notebook itself), else into a temporary
directory (with the kernel's sockets), removed when the run passes and kept, its path printed,
when it fails. Prints each cell's time and the whole execution's.
"""

from __future__ import annotations

import argparse
import re
import shutil
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path
from typing import Any, List

import nbformat
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError
from traitlets.config import Config

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "python" / "examples" / "quickstart.ipynb"
ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")
VIDEO = re.compile(r"<video\b[^>]*>.*?\bsrc=\"data:video/mp4;base64,[A-Za-z0-9+/=]{100,}", re.S)


def dirty_cells(nb: Any) -> List[int]:
    """The code cells (1-based) that carry outputs or an execution count."""
    return [
        i
        for i, c in enumerate(nb.cells, 1)
        if c.cell_type == "code" and (c.get("outputs") or c.get("execution_count") is not None)
    ]


def first_line(cell: Any) -> str:
    lines = [line for line in cell.source.splitlines() if line.strip()]
    return lines[0][:70] if lines else "(empty)"


def seconds(cell: Any) -> float:
    """The cell's execution time, from the timestamps nbclient records."""
    t = cell.get("metadata", {}).get("execution", {})
    try:
        start = datetime.fromisoformat(t["iopub.execute_input"].replace("Z", "+00:00"))
        end = datetime.fromisoformat(t["shell.execute_reply"].replace("Z", "+00:00"))
    except (KeyError, ValueError):
        return float("nan")
    return (end - start).total_seconds()


def check(nb: Any) -> List[str]:
    """What the executed notebook lacks, as messages (empty: all there)."""
    problems: List[str] = []
    tagged = 0
    for i, cell in enumerate(nb.cells, 1):
        if cell.cell_type != "code":
            continue
        where = f"cell {i} ({first_line(cell)!r})"
        outputs = cell.get("outputs", [])
        for o in outputs:
            if o.output_type == "error":
                problems.append(f"{where}: {o.ename}: {o.evalue}")
            if o.output_type == "stream" and o.name == "stderr":
                lines = [line for line in o.text.splitlines() if line.strip()]
                if lines:
                    problems.append(f"{where} wrote on stderr: {chr(10).join(lines)[:500]}")
        data = [o.get("data", {}) for o in outputs if o.output_type in ("display_data", "execute_result")]
        tags = cell.get("metadata", {}).get("tags", [])
        if "expect-png" in tags:
            tagged += 1
            if not any("image/png" in d for d in data):
                problems.append(f"{where}: no image/png output (the plot it should draw)")
        if "expect-mp4" in tags:
            tagged += 1
            if not any(VIDEO.search(d.get("text/html", "")) for d in data):
                problems.append(f"{where}: no <video> output with an embedded data:video/mp4;base64 source")
    if tagged == 0:
        problems.append("no cell is tagged expect-png or expect-mp4: nothing to check the outputs against")
    return problems


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("notebook", nargs="?", type=Path, default=DEFAULT)
    ap.add_argument("--timeout", type=int, default=300, help="seconds a cell may take (default 300)")
    ap.add_argument("--out", type=Path, help="where to write the executed copy (default: a temporary file)")
    args = ap.parse_args()

    source = args.notebook.resolve()
    nb = nbformat.read(source, as_version=4)
    nbformat.validate(nb)
    dirty = dirty_cells(nb)
    if dirty:
        print(
            f"{args.notebook}: code cells {dirty} carry outputs or execution counts: commit the notebook "
            "cleared (Jupyter: Edit > Clear Outputs of All Cells)",
            file=sys.stderr,
        )
        return 1
    out = args.out.resolve() if args.out else None
    if out == source:
        print(f"{args.out}: is the notebook itself: give another --out", file=sys.stderr)
        return 2
    tmp = Path(tempfile.mkdtemp(prefix="jetflex-notebook-"))
    out = out or tmp / source.name

    try:
        # A fresh matplotlib builds its font cache on first import and says so on stderr: build
        # it here, outside the notebook (the kernel is this Python, with the same cache).
        import matplotlib.font_manager  # noqa: F401
    except ImportError:
        pass
    # The kernel is ipykernel's python3, which jupyter_client starts with this very Python (the
    # venv's, with jetflex installed); over IPC sockets in the temporary directory rather than
    # TCP on localhost (ipykernel warns about unencrypted TCP).
    config = Config({"KernelManager": {"transport": "ipc", "ip": str(tmp / "kernel")}})
    client = NotebookClient(
        nb,
        config=config,
        timeout=args.timeout,
        kernel_name="python3",
        resources={"metadata": {"path": str(source.parent)}},
    )
    started = time.monotonic()
    failed = None
    try:
        client.execute()
    except (CellExecutionError, CellTimeoutError, DeadKernelError) as e:
        failed = e
    elapsed = time.monotonic() - started
    nbformat.write(nb, out)

    for i, cell in enumerate(nb.cells, 1):
        if cell.cell_type == "code":
            print(f"  cell {i:2d} {seconds(cell):6.2f} s  {first_line(cell)}")
    print(f"{args.notebook}: executed in {elapsed:.1f} s (kernel start included)")
    # nbclient's message holds the cell and IPython's coloured traceback: plain text for a log.
    problems = [f"a cell failed:\n{ANSI.sub('', str(failed))}"] if failed is not None else check(nb)
    for p in problems:
        print(f"{args.notebook}: {p}", file=sys.stderr)
    if problems and args.out is None:
        print(f"{args.notebook}: FAILED; the executed copy is {out}", file=sys.stderr)
        return 1
    shutil.rmtree(tmp)
    if problems:
        print(f"{args.notebook}: FAILED; the executed copy is {out}", file=sys.stderr)
        return 1
    print(
        f"{args.notebook}: ok: every cell ran, nothing on stderr, "
        "the tagged plots and the video are there" + (f"; executed copy: {out}" if args.out else "")
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
