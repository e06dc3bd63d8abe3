#!/usr/bin/env bash
# Runs the fuzz targets (fuzz_targets/*.rs) with cargo-fuzz (libFuzzer and
# AddressSanitizer), each for SECONDS, starting from the seeds in seeds/
# and the corpus of earlier runs (corpus/, not committed). A crash, a panic,
# a timeout (10 s for one input) or an allocation over 2 GiB stops the
# target: its input is written to artifacts/TARGET/ and this script fails.
# docs/fuzzing.md records the runs and what they found.
#
# Needs `cargo install cargo-fuzz`. On a stable toolchain RUSTC_BOOTSTRAP=1
# (set here) lets it pass the nightly-only flags it uses.
#
# Usage: fuzz/run.sh [SECONDS_PER_TARGET (default 300)] [TARGET...]
#        fuzz/run.sh --build     build every target, run none (CI)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here"
export RUSTC_BOOTSTRAP=1
command -v cargo-fuzz >/dev/null || { echo "run.sh: cargo-fuzz is missing: cargo install cargo-fuzz --locked" >&2; exit 1; }
if [[ "${1:-}" == "--build" ]]; then
    cargo fuzz build --release </dev/null
    exit 0
fi
seconds="${1:-300}"
shift || true
if (($# > 0)); then targets=("$@"); else mapfile -t targets < <(cargo fuzz list); fi
for target in "${targets[@]}"; do
    corpus="corpus/$target"
    mkdir -p "$corpus"
    [[ -d "seeds/$target" ]] && cp -n "seeds/$target"/* "$corpus"/
    if [[ "$target" == scenario_toml ]]; then cp -n ../scenarios/*.toml ../examples/*.toml "$corpus"/; fi
    max_len=16384
    [[ "$target" == sequence_image ]] && max_len=262144
    echo "run.sh: $target for $seconds s"
    start_s=$SECONDS
    status=0
    cargo fuzz run --release "$target" "$corpus" -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 \
        -max_len="$max_len" -print_final_stats=1 </dev/null >"corpus/$target.log" 2>&1 || status=$?
    grep -E "^(#[0-9]+ +DONE|stat::number_of_executed_units|stat::peak_rss_mb|==[0-9]+==|SUMMARY|thread '.*' panicked)" "corpus/$target.log" || true
    echo "run.sh: $target: exit $status after $((SECONDS - start_s)) s, corpus $(ls "$corpus" | wc -l) inputs"
    ((status == 0)) || { echo "run.sh: $target failed; input in artifacts/$target/, log corpus/$target.log" >&2; exit 1; }
done
