#!/usr/bin/env python3
"""How honest is `looming estimate FLIGHT --imu` about its height?

Renders seven flights as a real vehicle flies them (±5° attitude wobble,
0.3 m/s sideways drift, an IMU log with a 0.05 m/s² accelerometer bias) over
five ground textures: two strong oscillating hovers, two weak ones, two
constant-divergence descents and a constant-velocity descent. Runs each
estimator on each flight from a 50 % high initial guess with σ = 50 % of the
true height, and prints a markdown table of the height error (relative RMS)
and the NEES (error² / var_height; 1 for an honest filter) from t = 2 s on,
while the true height is above 0.3 m.

    python3 scripts/estimate_honesty.py [--looming target/release/looming] [--dir out/honesty]

Standard library only. The flights are rendered once and kept in --dir.
"""
import argparse
import bisect
import csv
import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

FLIGHTS = {
    # name: (true start height (m), render options)
    "osc-fine": (2.0, "--trajectory oscillate --height0 2 --amplitude 0.25 --period 2 --duration 20 --texture fine --seed 1"),
    "osc-gravel": (2.0, "--trajectory oscillate --height0 2 --amplitude 0.25 --period 2 --duration 20 --texture coarse --seed 2"),
    "weak-fine": (3.0, "--trajectory oscillate --height0 3 --amplitude 0.1 --period 4 --duration 20 --texture fine --seed 3"),
    "weak-grass": (1.5, "--trajectory oscillate --height0 1.5 --amplitude 0.05 --period 3 --duration 20 --texture grass --seed 4"),
    "cd-fine": (3.0, "--trajectory constant-divergence --height0 3 --divergence -0.3 --duration 6 --texture fine --seed 5"),
    "cd-low-contrast": (4.0, "--trajectory constant-divergence --height0 4 --divergence -0.1 --duration 12 --texture low-contrast --seed 6"),
    "cv-checker": (3.0, "--trajectory constant-velocity --height0 3 --velocity -0.2 --duration 10 --texture checker --seed 7"),
}
REAL_VEHICLE = "--wobble-deg 5 --drift-mps 0.3 --imu --accel-bias 0.05"
FILTERS = ["ekf", "ekf-bias", "inverse-depth", "inverse-depth-bias"]


def render(looming, directory, name, options):
    path = os.path.join(directory, name)
    if not os.path.isdir(path):
        subprocess.run([looming, "render", path, *options.split(), *REAL_VEHICLE.split()],
                       check=True, stdout=subprocess.DEVNULL)
    return path


def evaluate(looming, path, height0_m, filter_name):
    truth = [(float(r["t"]), float(r["height"])) for r in csv.DictReader(open(os.path.join(path, "frames.csv")))]
    times = [t for t, _ in truth]
    run = subprocess.run(
        [looming, "estimate", path, "--imu", os.path.join(path, "imu.csv"), "--hfov-deg", "60",
         "--filter", filter_name, "--height0", str(1.5 * height0_m),
         "--var-height0", str((0.5 * height0_m) ** 2)],
        capture_output=True, text=True)
    if run.returncode != 0:
        return None
    nees, errors = [], []
    for row in csv.DictReader(run.stdout.splitlines()):
        t = float(row["t"])
        k = min(max(bisect.bisect_left(times, t), 1), len(times) - 1)
        (t0, z0), (t1, z1) = truth[k - 1], truth[k]
        true_m = z0 + (z1 - z0) * (t - t0) / (t1 - t0)
        if t < 2.0 or true_m < 0.3:
            continue
        error_m = float(row["height"]) - true_m
        nees.append(error_m ** 2 / float(row["var_height"]))
        errors.append((error_m / true_m) ** 2)
    return math.sqrt(sum(errors) / len(errors)), sum(nees) / len(nees)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--looming", default="target/release/looming")
    parser.add_argument("--dir", default="out/honesty")
    args = parser.parse_args()
    os.makedirs(args.dir, exist_ok=True)
    with ThreadPoolExecutor(max_workers=os.cpu_count()) as pool:
        paths = dict(zip(FLIGHTS, pool.map(
            lambda item: render(args.looming, args.dir, item[0], item[1][1]), FLIGHTS.items())))
    print("| flight | " + " | ".join(f"`{f}` error, NEES" for f in FILTERS) + " |")
    print("| --- |" + " --- |" * len(FILTERS))
    means = {f: [] for f in FILTERS}
    for name, (height0_m, _) in FLIGHTS.items():
        cells = []
        for filter_name in FILTERS:
            result = evaluate(args.looming, paths[name], height0_m, filter_name)
            if result is None:
                cells.append("refused")
                continue
            rms, nees = result
            means[filter_name].append(nees)
            cells.append(f"{100 * rms:.1f} %, {nees:.2f}")
        print(f"| {name} | " + " | ".join(cells) + " |")
    print("| mean NEES | " + " | ".join(
        f"{sum(v) / len(v):.2f} ({len(v)} flights)" if v else "–" for v in means.values()) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
