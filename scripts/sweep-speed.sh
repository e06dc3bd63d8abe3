#!/usr/bin/env bash
# Landings per second of `looming sweep`, two builds side by side under the
# same load: each build flies the same sweep in turn, ROUNDS times, and the
# script prints wall time, CPU time (user + sys), landings per wall second
# and per CPU second, and the load average before each run.
#
#   scripts/sweep-speed.sh BASELINE_LOOMING NEW_LOOMING [SCENARIO] [RUNS] [ROUNDS]
#
# e.g. a build of main in another target dir against this one:
#   git worktree add /tmp/main-src main && cargo build --release -p looming \
#     --manifest-path /tmp/main-src/Cargo.toml --target-dir /tmp/main-target
#   scripts/sweep-speed.sh /tmp/main-target/release/looming target/release/looming \
#     scenarios/fig7-ideal.toml 20000 3
#
# Threads: 2 (this machine's cores). Outputs go to a temporary folder that
# is removed at the end. Needs GNU time (/usr/bin/time).
set -euo pipefail
if [[ $# -lt 2 ]]; then
    sed -n '2,16p' "$0" >&2
    exit 2
fi
baseline=$1
new=$2
scenario=${3:-scenarios/fig7-ideal.toml}
runs=${4:-20000}
rounds=${5:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf '%-8s %-5s %9s %9s %12s %12s %s\n' build round wall_s cpu_s landings/s landings/cpu-s load
for round in $(seq 1 "$rounds"); do
    for build in baseline new; do
        binary=$baseline
        [[ $build == new ]] && binary=$new
        load=$(cut -d' ' -f1 /proc/loadavg)
        /usr/bin/time -f '%e %U %S' -o "$work/time" \
            "$binary" sweep "$scenario" --runs "$runs" --seed 1 --threads 2 \
            -o "$work/$build-$round" >/dev/null 2>&1
        read -r wall user sys <"$work/time"
        awk -v b="$build" -v r="$round" -v w="$wall" -v u="$user" -v s="$sys" -v n="$runs" -v l="$load" \
            'BEGIN { printf "%-8s %-5s %9.2f %9.2f %12.0f %12.0f %s\n", b, r, w, u + s, n / w, n / (u + s), l }'
    done
done
