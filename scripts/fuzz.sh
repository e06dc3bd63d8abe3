#!/usr/bin/env bash
# Runs looming's fuzz targets (fuzz/fuzz_targets/, bodies in
# crates/looming-fuzz) under libFuzzer with cargo-fuzz, each for SECONDS.
# Needs the nightly toolchain and cargo-fuzz:
#   rustup toolchain install nightly && cargo install cargo-fuzz --locked
#
# Each target reads fuzz/seeds/TARGET/ and the checked-in fuzz/corpus/TARGET/
# (and, for scenario_toml, scenarios/ and examples/) and writes what it finds
# into fuzz/work/TARGET/ (not committed); after a clean run corpus/TARGET
# is rebuilt as a smallest set of inputs covering every edge reached so far
# (commit it).
# Limits per input: 10 s (-timeout; 60 s for sequence_image), 2 GiB of
# resident memory (-rss_limit_mb). A crash, panic, timeout or memory blow-up stops the
# target, its input lands in fuzz/artifacts/TARGET/, and this script fails:
# fix the bug, add a unit test beside the code and copy the input into
# fuzz/regressions/TARGET/ (the stable replay test runs it on every CI run).
#
# Built in release mode with debug assertions (overflow checks on) and no
# sanitizer by default; FUZZ_SANITIZER=address adds AddressSanitizer
# (2–3× slower; looming itself has no unsafe code).
#
# Usage: scripts/fuzz.sh SECONDS [TARGET...]   (default: every target)
#        scripts/fuzz.sh --build               build them all, run none
#        scripts/fuzz.sh --minimize [TARGET...] only rebuild the corpus
#        scripts/fuzz.sh --list
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
cd "$repo/fuzz"
sanitizer="${FUZZ_SANITIZER:-none}"
fuzz=(cargo +nightly fuzz)
build_flags=(--release --debug-assertions --sanitizer "$sanitizer")
targets_all=(measurements_csv imu_csv frames_csv scenario_toml sequence_image pipeline_process)

case "${1:-}" in
    --build) "${fuzz[@]}" build "${build_flags[@]}" </dev/null; exit 0 ;;
    --minimize) minimize_only=1 ;;
    --list) printf '%s\n' "${targets_all[@]}"; exit 0 ;;
    '' | -*) sed -n '2,/^set -e/p' "$repo/scripts/fuzz.sh" | sed '$d; s/^# \{0,1\}//' >&2; exit 2 ;;
esac
seconds="$1"
shift
if (($# > 0)); then targets=("$@"); else targets=("${targets_all[@]}"); fi

# Rebuilds corpus/TARGET as a smallest set of inputs that covers every edge
# reached by corpus/TARGET and work/TARGET (libFuzzer's set-cover merge on
# edges alone: hit counts would keep hundreds of near-copies).
minimize() {
    local target="$1" fresh="work/$1.minimized"
    rm -rf "$fresh"
    mkdir -p "$fresh" "work/$1" "corpus/$1"
    "${fuzz[@]}" run "${build_flags[@]}" "$target" "$fresh" "corpus/$target" "work/$target" -- \
        -set_cover_merge=1 -use_counters=0 -timeout="$(timeout_of "$target")" -rss_limit_mb=2048 \
        -max_len="$(max_len_of "$target")" </dev/null >"work/$target.merge.log" 2>&1
    rm -rf "corpus/$target"
    mv "$fresh" "corpus/$target"
    echo "fuzz.sh: $target: corpus/$target has $(find "corpus/$target" -type f | wc -l) inputs ($(grep -o '[0-9]* new features' "work/$target.merge.log" | tail -n 1 | cut -d' ' -f1) edges)"
}

# Seconds one input may take: the largest frame looming decodes (8192² px,
# MAX_FRAME_PIXELS) takes 7.4 s of CPU through `looming divergence` here, so
# sequence_image gets more than the others.
timeout_of() {
    case "$1" in
        sequence_image) echo 60 ;;
        *) echo 10 ;;
    esac
}

max_len_of() {
    case "$1" in
        frames_csv) echo 4096 ;;
        sequence_image) echo 262144 ;;
        pipeline_process) echo 65536 ;;
        *) echo 16384 ;;
    esac
}

mkdir -p work
"${fuzz[@]}" build "${build_flags[@]}" </dev/null >work/build.log 2>&1 || {
    tail -n 20 work/build.log >&2
    echo "fuzz.sh: the build failed (log fuzz/work/build.log)" >&2
    exit 1
}
if [[ -n "${minimize_only:-}" ]]; then
    for target in "${targets[@]}"; do minimize "$target"; done
    exit 0
fi
for target in "${targets[@]}"; do
    work="work/$target"
    mkdir -p "$work" "corpus/$target"
    inputs=("$work" "corpus/$target")
    [[ -d "seeds/$target" ]] && inputs+=("seeds/$target")
    if [[ "$target" == scenario_toml ]]; then inputs+=("$repo/scenarios" "$repo/examples"); fi
    if [[ "$target" == measurements_csv ]]; then inputs+=("$repo/examples"); fi
    log="work/$target.log"
    echo "fuzz.sh: $target for $seconds s ($(date -u +%FT%TZ), sanitizer $sanitizer, log fuzz/$log)"
    status=0
    "${fuzz[@]}" run "${build_flags[@]}" "$target" "${inputs[@]}" -- \
        -max_total_time="$seconds" -timeout="$(timeout_of "$target")" -rss_limit_mb=2048 \
        -max_len="$(max_len_of "$target")" -print_final_stats=1 </dev/null >"$log" 2>&1 || status=$?
    grep -E "^(#[0-9]+ +DONE|stat::number_of_executed_units|stat::peak_rss_mb|==[0-9]+==|SUMMARY|thread '.*' panicked)" "$log" || true
    if ((status != 0)); then
        echo "fuzz.sh: $target FAILED (exit $status): input in fuzz/artifacts/$target/, log fuzz/$log" >&2
        exit 1
    fi
    minimize "$target"
done
