#!/usr/bin/env python3
"""OpenCV baseline for the looming vision benchmark (not part of the tests).

Runs OpenCV's FAST + pyramidal Lucas-Kanade with the settings of looming's
default pipeline on the frames written by

    cargo run --release -p looming-vision --example dump_frames -- DIR [W H]

and prints the median time per frame (one thread) and the divergence error.

Same work per frame as `Pipeline::process`:
  * FAST-9 with non-maximum suppression at the threshold looming's adaptive
    controller used on that frame (column `fast_threshold` of frames.csv),
    keeping the 50 strongest corners (OpenCV has no minimum-distance/grid
    selection; looming's is extra work on its side);
  * calcOpticalFlowPyrLK of the previous frame's corners into this frame,
    window 11x11, maxLevel 2 (3 levels), 10 iterations, epsilon 0.01 px,
    then backwards for a 0.5 px forward-backward check;
  * divergence: median over corner pairs >= 20 px apart of
    (d_prev - d_curr) / d_prev / dt (Eq. 14, looming's default estimator).

Two variants of the backward track are timed: a second full pyramidal
calcOpticalFlowPyrLK from scratch (the usual forward-backward recipe), and
one at full resolution only (maxLevel 0) started from the original points
with OPTFLOW_USE_INITIAL_FLOW, which is what looming does by default
(LkConfig::backward_from_start). OpenCV builds the pyramids inside each call
(its Python binding does not take prebuilt pyramids).

With --components, also times OpenCV's FAST detect alone (at the last
frame's, settled, threshold) and one forward
calcOpticalFlowPyrLK alone (frames 0 -> 1, 50 corners), median of 300 runs.

Requires: pip install opencv-python-headless numpy
Usage:    python3 scripts/opencv_compare.py DIR [--passes N] [--components]
"""

import argparse
import csv
import os
import statistics
import sys
import time

import cv2
import numpy as np

WINDOW = (11, 11)
MAX_LEVEL = 2
CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 10, 0.01)
MAX_CORNERS = 50
FB_THRESHOLD_PX = 0.5
MIN_BASELINE_PX = 20.0
FPS = 30.0


def load(directory):
    with open(os.path.join(directory, "frames.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    frames = []
    for row in rows:
        image = cv2.imread(os.path.join(directory, row["file"]), cv2.IMREAD_GRAYSCALE)
        if image is None:
            sys.exit(f"cannot read {row['file']}")
        frames.append(image)
    truth = [float(r["divergence_truth"]) for r in rows]
    thresholds = [int(r["fast_threshold"]) for r in rows]
    return frames, truth, thresholds


def detect(image, threshold):
    fast = cv2.FastFeatureDetector_create(
        threshold=threshold, nonmaxSuppression=True, type=cv2.FAST_FEATURE_DETECTOR_TYPE_9_16
    )
    keypoints = fast.detect(image, None)
    keypoints = sorted(keypoints, key=lambda k: -k.response)[:MAX_CORNERS]
    return np.array([k.pt for k in keypoints], dtype=np.float32).reshape(-1, 1, 2)


_PAIRS = {}


def divergence(p0, p1, dt):
    a = p0.reshape(-1, 2).astype(np.float64)
    b = p1.reshape(-1, 2).astype(np.float64)
    if len(a) not in _PAIRS:
        _PAIRS[len(a)] = np.triu_indices(len(a), 1)
    i, j = _PAIRS[len(a)]
    d_prev = np.hypot(*(a[i] - a[j]).T)
    d_curr = np.hypot(*(b[i] - b[j]).T)
    keep = d_prev >= MIN_BASELINE_PX
    if not keep.any():
        return None
    return float(np.median((d_prev[keep] - d_curr[keep]) / d_prev[keep]) / dt)


def track(prev, curr, p0, backward_from_start):
    p1, st1, _ = cv2.calcOpticalFlowPyrLK(
        prev, curr, p0, None, winSize=WINDOW, maxLevel=MAX_LEVEL, criteria=CRITERIA
    )
    if backward_from_start:
        back, st2, _ = cv2.calcOpticalFlowPyrLK(
            curr, prev, p1, p0.copy(), winSize=WINDOW, maxLevel=0, criteria=CRITERIA,
            flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
        )
    else:
        back, st2, _ = cv2.calcOpticalFlowPyrLK(
            curr, prev, p1, None, winSize=WINDOW, maxLevel=MAX_LEVEL, criteria=CRITERIA
        )
    fb = np.hypot(*(back - p0).reshape(-1, 2).T)
    good = (st1.ravel() == 1) & (st2.ravel() == 1) & (fb <= FB_THRESHOLD_PX)
    return p1, good


def run(frames, truth, thresholds, order, backward_from_start):
    per_frame_ns = []
    errors = []
    previous = None
    for step, index in enumerate(order):
        image = frames[index]
        t = step / FPS
        start = time.perf_counter_ns()
        estimate = None
        if previous is not None:
            prev_image, prev_points, prev_t, _ = previous
            if len(prev_points) >= 8:
                p1, good = track(prev_image, image, prev_points, backward_from_start)
                if good.sum() >= 6:
                    estimate = divergence(prev_points[good], p1[good], t - prev_t)
        points = detect(image, thresholds[index])
        elapsed = time.perf_counter_ns() - start
        if previous is not None:
            per_frame_ns.append(elapsed)
            # Ground truth holds for the forward steps of the ping-pong.
            if estimate is not None and index == previous[3] + 1:
                errors.append(estimate - truth[index])
        previous = (image, points, t, index)
    return per_frame_ns, errors


def median_us(function, runs=300):
    times = []
    for _ in range(runs):
        start = time.perf_counter_ns()
        function()
        times.append(time.perf_counter_ns() - start)
    return statistics.median(times) / 1e3


def components(frames, thresholds):
    a, b = frames[0], frames[1]
    threshold = thresholds[-1]  # settled by the adaptive controller
    fast = cv2.FastFeatureDetector_create(
        threshold=threshold, nonmaxSuppression=True, type=cv2.FAST_FEATURE_DETECTOR_TYPE_9_16
    )
    keypoints = fast.detect(a, None)
    p0 = detect(a, threshold)
    p1, _, _ = cv2.calcOpticalFlowPyrLK(
        a, b, p0, None, winSize=WINDOW, maxLevel=MAX_LEVEL, criteria=CRITERIA
    )
    timings = {
        f"FAST detect ({len(keypoints)} corners)": lambda: fast.detect(a, None),
        "keypoints -> 50 strongest array (Python)": lambda: np.array(
            [k.pt for k in sorted(keypoints, key=lambda k: -k.response)[:MAX_CORNERS]],
            dtype=np.float32,
        ),
        "forward calcOpticalFlowPyrLK": lambda: cv2.calcOpticalFlowPyrLK(
            a, b, p0, None, winSize=WINDOW, maxLevel=MAX_LEVEL, criteria=CRITERIA
        ),
        "backward, level 0, from the start points": lambda: cv2.calcOpticalFlowPyrLK(
            b, a, p1, p0.copy(), winSize=WINDOW, maxLevel=0, criteria=CRITERIA,
            flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
        ),
        "median Eq. 14 (NumPy)": lambda: divergence(p0, p1, 1.0 / FPS),
    }
    print(f"components at threshold {threshold}, median of 300 runs:")
    for name, function in timings.items():
        print(f"  {name}: {median_us(function):.1f} us")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("directory")
    parser.add_argument("--passes", type=int, default=10)
    parser.add_argument("--components", action="store_true")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    frames, truth, thresholds = load(args.directory)
    n = len(frames)
    ping_pong = list(range(n)) + list(range(n - 2, 0, -1))
    order = ping_pong * args.passes
    h, w = frames[0].shape
    print(f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} thread, {w}x{h}, "
          f"{len(order)} frames per variant")
    if args.components:
        components(frames, thresholds)
    for backward_from_start in (False, True):
        run(frames, truth, thresholds, ping_pong, backward_from_start)  # warm-up
        per_frame, errors = run(frames, truth, thresholds, order, backward_from_start)
        label = ("backward at level 0 from the start points" if backward_from_start
                 else "full pyramidal backward track")
        rms = (sum(e * e for e in errors) / len(errors)) ** 0.5 if errors else float("nan")
        print(f"{label}: median {statistics.median(per_frame) / 1e3:.1f} us/frame "
              f"(p10 {np.percentile(per_frame, 10) / 1e3:.1f}, "
              f"p90 {np.percentile(per_frame, 90) / 1e3:.1f}); "
              f"divergence RMS error {rms:.4f} 1/s over {len(errors)} frame pairs")


if __name__ == "__main__":
    main()
