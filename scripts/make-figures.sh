#!/usr/bin/env bash
# Makes docs/images/*.png again: the plot.png of each built-in scenario's
# `looming simulate NAME` (fig3, fig5, fig6, fig7, fig8, fig9, fig7-real,
# fig8-real) and of `looming demo` (demo-fig8.png), in the paper's panel
# layout. The runs are deterministic: the same build gives the same images.
#
# Usage: scripts/make-figures.sh [LOOMING_BINARY]  (default: looming on PATH)
set -euo pipefail
cd "$(dirname "$0")/.."
looming="${1:-looming}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for name in fig3 fig5 fig6 fig7 fig8 fig9 fig7-real fig8-real; do
    "$looming" simulate "$name" -o "$work/$name" >/dev/null
    cp "$work/$name/plot.png" "docs/images/$name.png"
    echo "docs/images/$name.png: looming simulate $name"
done
"$looming" demo -o "$work/demo" >/dev/null
cp "$work/demo/plot.png" docs/images/demo-fig8.png
echo "docs/images/demo-fig8.png: looming demo"
