#!/usr/bin/env bash
# Compile time of one emitted function against its size and the emitter's statement bound.
# For each STEPS (size) and bound, emits the Jacobian of STEPS composed RK4 steps of the 2-link
# arm and times `rustc --crate-type lib -C opt-level=3` on it (and opt-level=0 with debuginfo=2,
# the default debug build). Prints: ops, bound, seconds (release), seconds (debug).
#   bash scripts/compile_time.sh [STEPS...]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build -q --release -p costate-codegen --example emit_large
tmp=$(mktemp -d)
steps=("${@:-1 10 40}")
printf '%8s %10s %12s %12s\n' ops bound release_s debug_s
for s in ${steps[@]}; do
  for bound in 250 1000 4000 1000000; do
    ops=$(target/release/examples/emit_large "$s" "$bound" "$tmp/f.rs" | cut -d' ' -f1)
    t0=$(date +%s.%N)
    rustc --edition 2024 --crate-type lib -C opt-level=3 "$tmp/f.rs" -o "$tmp/lib.rlib" 2>/dev/null || echo "(release build failed)"
    t1=$(date +%s.%N)
    if rustc --edition 2024 --crate-type lib -C opt-level=0 -C debuginfo=2 "$tmp/f.rs" -o "$tmp/libd.rlib" 2>/dev/null; then
      t2=$(date +%s.%N); debug=$(printf "%.2f" "$(echo "$t2 - $t1" | bc)")
    else
      debug="crashed"
    fi
    printf '%8s %10s %12.2f %12s\n' "$ops" "$bound" "$(echo "$t1 - $t0" | bc)" "$debug"
  done
done
rm -rf "$tmp"
