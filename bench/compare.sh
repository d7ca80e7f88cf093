#!/usr/bin/env bash
# Side-by-side speed and accuracy of trackride against an independent scipy
# implementation of the same model. Usage: bash bench/compare.sh [compare.py options]
# Writes bench/results.md. Needs python3 (3.11+, for tomllib), cargo and PyPI access
# the first time (numpy and scipy go into bench/peer/.venv, reused afterwards).
set -euo pipefail

bench="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$bench/.." && pwd)"
venv="$bench/peer/.venv"

if ! "$venv/bin/python" -c 'import numpy, scipy' 2>/dev/null; then
    echo "== creating $venv with numpy and scipy"
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check numpy scipy
fi

echo "== cargo build --release -p trackride-cli"
(cd "$root" && cargo build --release -p trackride-cli)
target="${CARGO_TARGET_DIR:-target}"
[[ "$target" = /* ]] || target="$root/$target"
bin="$target/release/trackride"

exec "$venv/bin/python" "$bench/compare.py" --trackride "$bin" "$@"
