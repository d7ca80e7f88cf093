#!/usr/bin/env bash
# Work against precision of trackride's adaptive methods and of its peers (scipy,
# numbalsoda, diffrax) on the seed model over the 30 mm sine road.
# Usage: bash bench/peers_work_precision.sh [peers_work_precision.py options]
# Writes bench/peers_work_precision.md and .svg. Needs python3 (3.11+, for tomllib),
# cargo and PyPI access the first time: the peers, matplotlib and maturin go into
# bench/peer/.venv-wp, which is reused afterwards; the trackride wheel is rebuilt and
# reinstalled there on every call, so that it is the checkout's.
set -euo pipefail

bench="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$bench/.." && pwd)"
venv="$bench/peer/.venv-wp"
py="$venv/bin/python"
pip=("$py" -m pip install --quiet --disable-pip-version-check)

if ! "$py" -c 'import numpy, scipy, numba, jax, diffrax, numbalsoda, matplotlib' 2>/dev/null; then
    # numbalsoda has no wheel for every platform; its source build needs a Fortran compiler.
    if ! command -v gfortran > /dev/null; then
        echo "== installing gfortran (for a source build of numbalsoda)"
        apt-get install -y -qq gfortran > /dev/null \
            || { apt-get update -qq && apt-get install -y -qq gfortran > /dev/null; }
    fi
    echo "== creating $venv with the peers"
    python3 -m venv "$venv"
    "${pip[@]}" numpy scipy numba "jax[cpu]" diffrax numbalsoda matplotlib maturin
fi

target="${CARGO_TARGET_DIR:-target}"
[[ "$target" = /* ]] || target="$root/$target"

echo "== cargo build --release -p trackride-cli"
# The benchmark does not pack FMUs, so the CLI is built without the nested FMU build.
(cd "$root" && TRACKRIDE_NO_FMU_BUNDLE="${TRACKRIDE_NO_FMU_BUNDLE:-1}" cargo build --release -p trackride-cli)

echo "== the trackride wheel (maturin) into $venv"
wheels="$target/peers-wheel"
rm -rf "$wheels"
(cd "$root/crates/trackride-py" && "$venv/bin/maturin" build --release --quiet --out "$wheels")
"${pip[@]}" --force-reinstall --no-deps "$wheels"/trackride-*.whl

exec "$py" "$bench/peers_work_precision.py" --trackride "$target/release/trackride" "$@"
