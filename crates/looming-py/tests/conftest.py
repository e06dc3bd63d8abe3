"""Shared fixtures: the `looming` CLI binary, sequences it renders, and
readers of its CSV output, so that the tests compare the Python package
with the command line on the same data."""

import csv
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


def _find_cli():
    """The `looming` binary: $LOOMING_BIN, else the workspace's release
    build (the simulator's camera loop is slow unoptimised), brought up to
    date first (a no-op when it is)."""
    explicit = os.environ.get("LOOMING_BIN")
    if explicit:
        return pathlib.Path(explicit)
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "looming", "--bin", "looming"], cwd=REPO, check=True
    )
    return REPO / "target" / "release" / "looming"


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI with the given arguments; returns the CompletedProcess."""
    binary = _find_cli()
    assert binary.is_file(), f"no looming binary at {binary}"

    def run(*args, check=True):
        done = subprocess.run(
            [str(binary), *map(str, args)], capture_output=True, text=True
        )
        if check and done.returncode != 0:
            raise AssertionError(f"looming {args} failed: {done.stderr}")
        return done

    return run


def cli_error(done):
    """The CLI's one error line without its `error: ` prefix."""
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    return lines[0][len("error: ") :]


def read_csv_columns(text):
    """A CSV text as {column: list of cells}."""
    rows = list(csv.DictReader(text.splitlines()))
    return {name: [row[name] for row in rows] for name in rows[0]}


def numbers(cells):
    """CSV cells as float64, NaN for an empty cell. Rust writes the
    shortest text that reads back as the same float, so this is exact."""
    return np.array([float(c) if c != "" else math.nan for c in cells])


@pytest.fixture(scope="session")
def descent_dir(tmp_path_factory, cli):
    """A 1-s constant-divergence descent from 2 m at D = -0.3 1/s, 30 fps,
    320×240, rendered by the CLI (frames.csv with ground truth)."""
    path = tmp_path_factory.mktemp("render") / "descent"
    cli("render", path, "--duration", "1")
    return path
