#!/usr/bin/env bash
# Runs README.md's commands exactly as written, as a newcomer would: in a
# fresh clone of the committed repository, every ```sh block in order, each
# with `bash -euo pipefail` from the clone's root, the first being the
# install step (`cargo install --path crates/looming --locked`). A block
# right after a line `<!-- readme-check: skip (WHY) -->` is not run (WHY
# names where it is checked instead). Then: every relative link of the
# README and docs/ points into the repository, and the commands left
# nothing in the clone but what .gitignore ignores (out/, target/).
#
# Speed: the clone's target/ is a link to this repository's, so what was
# built here is reused (the workspace crates rebuild, their paths differ);
# the install goes to a temporary root put first on PATH.
#
# Usage: scripts/readme-check.sh
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
clone="$work/looming"
git clone --quiet --no-hardlinks "$root" "$clone"
mkdir -p "$root/target"
ln -s "$root/target" "$clone/target"
export CARGO_INSTALL_ROOT="$work/cargo-home"
export PATH="$CARGO_INSTALL_ROOT/bin:$PATH"
cd "$clone"

# The ```sh blocks, one file each, with the line they start on.
python3 - "$work/blocks" <<'PY'
import os, re, sys
out = sys.argv[1]
os.makedirs(out)
lines = open("README.md", encoding="utf-8").read().split("\n")
count, skip, block, start = 0, False, None, 0
for number, line in enumerate(lines, 1):
    if block is None:
        if re.match(r"<!-- readme-check: skip \(.+\) -->", line):
            skip = True
        elif line.strip() == "```sh":
            block, start = [], number
        elif line.strip():
            skip = False
    elif line.strip() == "```":
        if not skip:
            count += 1
            with open(f"{out}/{count:02d}-line{start}.sh", "w", encoding="utf-8") as f:
                f.write("\n".join(block) + "\n")
        block, skip = None, False
    else:
        block.append(line)
if count == 0:
    sys.exit("README.md has no ```sh block")
PY

first="$(ls "$work/blocks" | head -1)"
grep -q '^cargo install --path crates/looming --locked' "$work/blocks/$first" \
    || { echo "readme-check: the README's first command block is not the install step" >&2; exit 1; }
for block in "$work/blocks"/*.sh; do
    name="$(basename "$block" .sh)"
    echo "readme-check: block ${name#*-} of README.md"
    start_s=$SECONDS
    bash -euo pipefail "$block" >"$work/$name.log" 2>&1 || {
        echo "readme-check: README.md block ${name#*-} failed; its output:" >&2
        tail -30 "$work/$name.log" >&2
        exit 1
    }
    echo "readme-check: block ${name#*-} passed in $((SECONDS - start_s)) s"
done

# Relative links of the README and docs/ stay inside the repository.
python3 - <<'PY'
import os, re, sys
root = os.path.realpath(".")
bad = []
files = ["README.md"] + [os.path.join("docs", f) for f in os.listdir("docs") if f.endswith(".md")]
for name in files:
    text = open(name, encoding="utf-8").read()
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if target.startswith("#"):
            continue
        if re.match(r"[a-z]+:", target):
            bad.append(f"{name}: {target} (outside the repository)")
            continue
        path = os.path.realpath(os.path.join(os.path.dirname(name), target.split("#")[0]))
        if not (path == root or path.startswith(root + os.sep)):
            bad.append(f"{name}: {target} (outside the repository)")
        elif not os.path.exists(path):
            bad.append(f"{name}: {target} (no such file)")
if bad:
    sys.exit("readme-check: " + "; ".join(bad))
PY

# Nothing written outside what git ignores.
left="$(git status --porcelain)"
if [[ -n "$left" ]]; then
    echo "readme-check: the README's commands left files git does not ignore:" >&2
    echo "$left" >&2
    exit 1
fi
echo "readme-check: every README command ran as written"
