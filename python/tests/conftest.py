"""Fixtures: the repository, and the jetflex CLI the package is checked against.

The CLI is ``$JETFLEX_BIN`` if set, else the release binary in cargo's target directory (built
by ``cargo build --release``, which the README's test command does). A missing binary fails the
tests that need it: they compare the package with the CLI, and never pass without one."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import List

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _cli_path() -> Path:
    if os.environ.get("JETFLEX_BIN"):
        return Path(os.environ["JETFLEX_BIN"])
    meta = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    )
    return Path(json.loads(meta.stdout)["target_directory"]) / "release" / "jetflex"


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli() -> Path:
    path = _cli_path()
    assert path.is_file(), f"{path}: no jetflex binary: run `cargo build --release` first, or set JETFLEX_BIN"
    return path


def run_cli(cli: Path, args: List[str], cwd: Path, check: bool = True) -> subprocess.CompletedProcess:
    p = subprocess.run([str(cli), *args], cwd=cwd, capture_output=True, text=True)
    if check:
        assert p.returncode == 0, f"jetflex {' '.join(args)}: exit {p.returncode}: {p.stderr}"
    return p


def error_line(p: subprocess.CompletedProcess) -> str:
    """The CLI's one error line, without its ``error: `` prefix."""
    lines = [l for l in p.stderr.splitlines() if l.startswith("error: ")]
    assert len(lines) == 1, p.stderr
    return lines[0][len("error: "):]
