"""What the Python call adds to the native vision time per frame.

Renders a 320×240 constant-divergence descent with the CLI, then in
alternating rounds (same frames, same machine, same process order):

- native: ``looming divergence SEQ --timing``, which times each
  ``Pipeline::process`` call in Rust (decoding excluded);
- Python: ``looming.Pipeline().process(frame, t)`` on the same decoded
  frames, each call timed with ``time.perf_counter`` (array checks, GIL
  release, the native work and the Measurement object included).

Prints the median per-frame time of each over all rounds and the ratio,
and an upper bound of the call's fixed cost: the whole Python call on a
16×16 blank frame (argument checks, GIL release and re-acquisition, the
result object, and the little native work such a frame needs).
Usage (from the repository root, after ``pip install ./crates/looming-py``):

    python3 crates/looming-py/benches/pipeline_overhead.py [--rounds N] [--seconds S]
"""

import argparse
import csv
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from PIL import Image

import looming

REPO = pathlib.Path(__file__).resolve().parents[3]
TIMING = re.compile(r"median ([0-9.]+) ms")


def native_median_ms(cli, sequence):
    """The CLI's own median vision time per frame of one pass (ms)."""
    done = subprocess.run(
        [str(cli), "divergence", str(sequence), "-o", "/dev/null", "--timing"],
        capture_output=True, text=True, check=True,
    )
    return float(TIMING.search(done.stderr).group(1))


def python_times_ms(frames, times):
    """Per-call times of one pass through a fresh Pipeline (ms)."""
    pipeline = looming.Pipeline()
    elapsed = []
    for frame, t in zip(frames, times):
        start = time.perf_counter()
        pipeline.process(frame, t)
        elapsed.append((time.perf_counter() - start) * 1e3)
    return elapsed


def fixed_cost_us(calls=20000):
    """Median time of a whole call on a 16×16 blank frame (µs)."""
    pipeline = looming.Pipeline()
    tiny = np.full((16, 16), 100, np.uint8)
    elapsed = []
    for k in range(calls):
        start = time.perf_counter()
        pipeline.process(tiny, k * 0.01)
        elapsed.append(time.perf_counter() - start)
    return statistics.median(elapsed) * 1e6


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--seconds", type=float, default=3.0, help="sequence length (30 fps)")
    parser.add_argument("--cli", default=str(REPO / "target" / "release" / "looming"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        sequence = pathlib.Path(scratch) / "seq"
        subprocess.run(
            [args.cli, "render", str(sequence), "--duration", str(args.seconds)],
            check=True, capture_output=True,
        )
        with open(sequence / "frames.csv", newline="") as handle:
            rows = list(csv.DictReader(handle))
        frames = [np.asarray(Image.open(sequence / row["file"])) for row in rows]
        times = [float(row["t"]) for row in rows]
        assert frames[0].shape == (240, 320) and frames[0].dtype == np.uint8
        native, python = [], []
        python_times_ms(frames, times)  # warm-up
        for _ in range(args.rounds):
            native.append(native_median_ms(args.cli, sequence))
            python.append(statistics.median(python_times_ms(frames, times)))
    native_ms, python_ms = statistics.median(native), statistics.median(python)
    print(f"frames per round: {len(frames)} (320×240), rounds: {args.rounds}")
    print(f"native Pipeline::process (CLI --timing): median {native_ms * 1e3:.1f} µs per frame")
    print(f"Python Pipeline.process (perf_counter):  median {python_ms * 1e3:.1f} µs per frame")
    print(f"Python adds {100 * (python_ms / native_ms - 1):+.1f} % "
          f"(rounds' medians: native {min(native) * 1e3:.0f}–{max(native) * 1e3:.0f} µs, "
          f"Python {min(python) * 1e3:.0f}–{max(python) * 1e3:.0f} µs)")
    fixed = fixed_cost_us()
    print(f"fixed cost of a call (16×16 blank frame, native work included): {fixed:.1f} µs "
          f"= {100 * fixed / (native_ms * 1e3):.1f} % of the native 320×240 time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
