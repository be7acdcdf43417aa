#!/usr/bin/env bash
# The macro's fuzzing at scale: `model-dsl`'s fuzz test (random declarations from
# `costate-fuzz`, each checked as written and in 9 mutated forms, through the expansion as a
# library) over TOTAL generated declarations (10 cases each), in chunks of CHUNK, one process each (proc-macro2 keeps
# every parsed input's text per thread), JOBS at a time. Prints each chunk's FUZZ line and the
# total time; exits non-zero on the first failing chunk.
#   bash scripts/fuzz_macro.sh [TOTAL=100000] [CHUNK=5000] [JOBS=1]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
total=${1:-100000}
chunk=${2:-5000}
jobs=${3:-1}
cargo test -p costate-model-dsl --release --lib --no-run -q
start=$(date +%s)
seq 0 "$chunk" $((total - 1)) | xargs -P "$jobs" -I{} sh -c \
  "FUZZ_SEED={} FUZZ_CASES=$chunk cargo test -p costate-model-dsl --release --lib -q \
     fuzz:: -- --nocapture 2>&1 | grep -E '^FUZZ|panicked|failures' || exit 255"
echo "fuzz_macro: $total declarations ($((total * 10)) cases) in $(( $(date +%s) - start )) s"
