#!/usr/bin/env bash
# Fuzzes every target in fuzz/ for SECONDS each (default 60), one after the other:
#   scripts/fuzz.sh 600
# Needs cargo-fuzz (`cargo install cargo-fuzz`). Uses the nightly toolchain with the
# address sanitizer where it is installed, else stable without a sanitizer (-s none).
# The corpus grows in fuzz/corpus/<target>/ (seeded from fuzz/seeds/<target>/); a crash
# is saved in fuzz/artifacts/<target>/ and stops the script with a non-zero status.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
seconds="${1:-60}"
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -eq 0 ]; then
    echo "usage: scripts/fuzz.sh SECONDS (a whole number > 0 of seconds per target)" >&2
    exit 2
fi
if rustup toolchain list 2>/dev/null | grep -q '^nightly'; then
    toolchain=(+nightly)
    sanitizer=()
else
    toolchain=()
    sanitizer=(-s none)
fi
targets=$(cargo "${toolchain[@]}" fuzz list)
for target in $targets; do
    mkdir -p "corpus/$target"
    echo "== $target: ${seconds}s"
    # Inputs are bounded in the entry points; -max_len keeps mutations near real sizes.
    # A rig record's series fit can take seconds under the sanitizer (a fuzzed record
    # in crates/trackride-cli/tests/data/ takes 10 s): -timeout catches hangs, not those.
    cargo "${toolchain[@]}" fuzz run "${sanitizer[@]}" -O "$target" "corpus/$target" "seeds/$target" -- \
        -max_total_time="$seconds" -max_len=65536 -timeout=60 -rss_limit_mb=2048 -print_final_stats=1
done
