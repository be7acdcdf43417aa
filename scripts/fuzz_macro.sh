#!/usr/bin/env bash
# The macro's fuzzing at scale: `model-dsl`'s fuzz test (random declarations from
# `costate-fuzz`, each checked as written and in 9 mutated forms, through the expansion as a
# library) over TOTAL generated declarations (10 cases each), in chunks of CHUNK, one process
# each (proc-macro2 keeps every parsed input's text per thread), JOBS at a time. Every
# FULL_EVERY-th declaration and its mutated forms are expanded in full (derivatives, emission,
# the expansion parsed as a file); the others are parsed, interpreted and checked, which is
# where every error a user can meet is made (`model-dsl/src/fuzz.rs`). Prints each chunk's
# FUZZ line and the total wall and CPU time; exits non-zero on the first failing chunk. The
# seeds are FIRST..FIRST+TOTAL, so a later run with FIRST at the last one's end goes on.
#   bash scripts/fuzz_macro.sh [TOTAL=1000000] [CHUNK=10000] [JOBS=1] [FULL_EVERY=10] [FIRST=0]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
total=${1:-1000000}
chunk=${2:-10000}
jobs=${3:-1}
full_every=${4:-10}
first=${5:-0}
# A proc-macro crate's unit tests link syn, proc-macro2 and the engine as build dependencies,
# which cargo compiles at the build-override profile (opt-level 0 by default): at opt-level 3
# a declaration costs a quarter of the CPU (1.29 against 5.33 s on seeds 0..200, every 10th
# in full). Set here, not in Cargo.toml, so that nobody else's release build slows down.
export CARGO_PROFILE_RELEASE_BUILD_OVERRIDE_OPT_LEVEL=3
cargo test -p costate-model-dsl --release --lib --no-run -q
start=$(date +%s)
# CPU time of this shell's waited-for children (the test processes), in clock ticks
cpu_start=$(awk '{print $16 + $17}' /proc/$$/stat)
seq "$first" "$chunk" $((first + total - 1)) | xargs -P "$jobs" -I{} sh -c \
  "FUZZ_SEED={} FUZZ_CASES=$chunk FUZZ_FULL_EVERY=$full_every cargo test -p costate-model-dsl --release --lib -q \
     fuzz:: -- --nocapture 2>&1 | grep -E '^FUZZ|panicked|failures' || exit 255"
cpu=$(($(awk '{print $16 + $17}' /proc/$$/stat) - cpu_start))
echo "fuzz_macro: $total declarations ($((total * 10)) cases, every $full_every expanded in full) in $(( $(date +%s) - start )) s wall, $((cpu / $(getconf CLK_TCK))) s CPU"
