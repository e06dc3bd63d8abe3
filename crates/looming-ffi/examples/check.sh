#!/usr/bin/env bash
# The C API gives the divergence of `looming divergence`: renders a small
# sequence with `looming render`, builds examples/divergence.c with the
# system C compiler against the static library, runs both, and fails unless
# every row agrees (same times; divergences both empty or within 1e-12 1/s).
#
# Needs `cargo build --release -p looming-ffi -p looming` first, a C
# compiler (cc) and libpng's headers (Debian: libpng-dev).
# Usage: crates/looming-ffi/examples/check.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
release="${CARGO_TARGET_DIR:-$root/target}/release"
for needed in "$release/looming" "$release/liblooming_ffi.a"; do
    [[ -e "$needed" ]] || { echo "check.sh: $needed is missing: run cargo build --release -p looming-ffi -p looming" >&2; exit 1; }
done
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

cc -std=c11 -O2 -Wall -Wextra -Werror -pedantic -I"$root/crates/looming-ffi/include" \
    "$here/divergence.c" "$release/liblooming_ffi.a" \
    $(pkg-config --libs libpng 2>/dev/null || echo -lpng) -lgcc_s -lpthread -lm -ldl \
    -o "$work/divergence"

# The docs' minimal program, linked with the one command docs/c-api.md gives.
cc -std=c11 -O2 -Wall -Wextra -Werror -pedantic "$here/minimal.c" -I"$root/crates/looming-ffi/include" \
    "$release/liblooming_ffi.a" -lgcc_s -lpthread -lm -ldl -o "$work/minimal"
"$work/minimal" >"$work/minimal.txt"
echo "minimal.c: $(wc -l <"$work/minimal.txt") frames, last: $(tail -1 "$work/minimal.txt")"

compare() { # name, then `looming render` options
    local name="$1"; shift
    "$release/looming" render "$work/$name" "$@" >/dev/null
    "$work/divergence" "$work/$name" >"$work/$name-c.csv"
    "$release/looming" divergence "$work/$name" -o "$work/$name-cli.csv"
    awk -F, -v name="$name" '
        NR == FNR { if (FNR > 1) { t[FNR] = $1; d[FNR] = $2 }; cli_rows = FNR; next }
        FNR == 1 { next }
        {
            rows++
            if ($1 + 0 != t[FNR] + 0) { printf "%s row %d: t %s (C) vs %s (CLI)\n", name, FNR, $1, t[FNR]; bad++ }
            if (($2 == "") != (d[FNR] == "")) { printf "%s row %d: divergence \"%s\" (C) vs \"%s\" (CLI)\n", name, FNR, $2, d[FNR]; bad++ }
            else if ($2 != "") {
                diff = $2 - d[FNR]; if (diff < 0) diff = -diff
                if (diff > max) max = diff
                if (diff > 1e-12) { printf "%s row %d: divergence %s (C) vs %s (CLI)\n", name, FNR, $2, d[FNR]; bad++ }
                measured++
            }
        }
        END {
            if (rows != cli_rows - 1) { printf "%s: %d rows (C) vs %d (CLI)\n", name, rows, cli_rows - 1; bad++ }
            if (rows == 0) { printf "%s: no rows\n", name; bad++ }
            printf "%s: %d rows, %d measured, max |C - CLI| = %g 1/s\n", name, rows, measured, max + 0
            exit bad > 0
        }' "$work/$name-cli.csv" "$work/$name-c.csv"
}

compare approach --trajectory constant-divergence --divergence -0.3 --frames 30 --texture coarse --noise 1
# Low-contrast, noisy ground at a low rate: some frames may go unmeasured.
compare oscillation --trajectory oscillation --frames 20 --fps 10 --texture low-contrast --noise 3 \
    --width 160 --height-px 120
# Pure noise over a featureless tile: no frame is measured (empty cells).
compare noise --frames 8 --texture low-contrast --texture-px 16 --noise 30 --width 160 --height-px 120
echo "C example agrees with looming divergence"
