#!/usr/bin/env bash
# Makes examples/flight.csv, the measurements log the README's `looming
# estimate` commands read: the first 12 s of `looming demo`'s flight (the
# paper's Fig. 8 with the camera in the loop), as columns t, divergence
# (measured by the vision pipeline on the rendered frames; empty where a
# frame was not measured), accel (the commanded acceleration, m/s²), and
# the true height and velocity, which `looming estimate` ignores.
#
# Usage: scripts/make-example-log.sh [LOOMING_BINARY]  (default: looming on PATH)
set -euo pipefail
cd "$(dirname "$0")/.."
looming="${1:-looming}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$looming" demo -o "$work/demo" >/dev/null
awk -F, '
    NR == 1 { for (i = 1; i <= NF; i++) column[$i] = i; print "t,divergence,accel,height,velocity"; next }
    $column["t"] + 0 <= 12.0 {
        printf "%s,%s,%s,%s,%s\n", $column["t"], $column["divergence_measured"], $column["accel_cmd"],
            $column["height"], $column["velocity"]
    }' "$work/demo/trace.csv" >examples/flight.csv
echo "wrote examples/flight.csv ($(($(wc -l <examples/flight.csv) - 1)) rows)"
