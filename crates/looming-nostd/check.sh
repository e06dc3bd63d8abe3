#!/usr/bin/env bash
# Builds the no_std static library (its own workspace, panic = "abort"),
# links it into harness.c with the system C compiler, runs the harness
# (divergence of a generated frame pair, heap and stack used), and prints
# the library's size and what it adds to a linked program.
# Usage: crates/looming-nostd/check.sh
#
# Not --locked: this crate has its own Cargo.lock (its own workspace), which
# a dependency change in looming-core or looming-vision would make stale;
# cargo then updates it (the lock is checked in for reproducibility).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}/nostd"
cargo fmt --check --manifest-path "$here/Cargo.toml"
cargo clippy --release --manifest-path "$here/Cargo.toml" --target-dir "$target" -- -D warnings
cargo clippy --all-targets --manifest-path "$here/Cargo.toml" --target-dir "$target" -- -D warnings
cargo test --manifest-path "$here/Cargo.toml" --target-dir "$target"
cargo build --release --manifest-path "$here/Cargo.toml" --target-dir "$target"
lib="$target/release/liblooming_nostd.a"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cc -std=c11 -O2 -Wall -Wextra -Werror -c "$here/harness.c" -o "$work/harness.o"
cc "$work/harness.o" -o "$work/harness-empty" -Wl,--unresolved-symbols=ignore-all -lpthread -lm
cc "$work/harness.o" "$lib" -Wl,--gc-sections -lpthread -lm -o "$work/harness"
"$work/harness"
echo "library file: $(stat -c %s "$lib") bytes ($lib, with core, alloc and compiler_builtins)"
text() { size -A "$1" | awk '$1 == ".text" || $1 == ".rodata" || $1 == ".data" { s += $2 } END { print s }'; }
echo "linked into the harness: +$(( $(text "$work/harness") - $(text "$work/harness-empty") )) bytes of code and read-only data (.text+.rodata+.data, --gc-sections); the arena is .bss"
