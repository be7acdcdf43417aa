#!/usr/bin/env bash
# The peak stack of the no_std MPC binary: the smallest `ulimit -s` (KiB) under which it still
# exits 0, found by bisection, with an empty environment (the kernel counts the arguments and
# environment strings, and the dynamic loader's and libc startup's frames, against the same
# limit). The same bisection on an empty C `main` gives that baseline (not to subtract: the
# loader's deepest frames come before `main`). The kernel grows the stack by 4 KiB pages, so
# both are page multiples; with valgrind installed, massif's sampled peak in bytes
# follows. Usage: bash embedded/stack.sh [--no-build]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
if [[ "${1:-}" != "--no-build" ]]; then
  cargo build -q -p costate-embedded --features bare-main --profile embedded
fi
bin=target/embedded/costate-embedded
"$bin" || { echo "the binary itself fails (exit $?)" >&2; exit 1; }

# smallest limit in [lo, hi] KiB under which `$@` exits 0
smallest() {
  local lo=1 hi=8192 mid
  while ((lo < hi)); do
    mid=$(((lo + hi) / 2))
    if (ulimit -s "$mid" && env -i "$@") >/dev/null 2>&1; then hi=$mid; else lo=$((mid + 1)); fi
  done
  echo "$lo"
}

empty=$(mktemp -d)
trap 'rm -rf "$empty"' EXIT
printf 'int main(void) { return 0; }\n' >"$empty/main.c"
cc -O2 -o "$empty/main" "$empty/main.c"

mpc=$(smallest "$bin")
base=$(smallest "$empty/main")
sizes=$(cargo test -q -p costate-embedded --lib -- --exact tests::workspace_size --nocapture 2>/dev/null)
ws=$(sed -n 's/^workspace bytes: //p' <<<"$sizes")
cws=$(sed -n 's/^constrained workspace bytes: //p' <<<"$sizes")
rws=$(sed -n 's/^robot workspace bytes: //p' <<<"$sizes")
echo "peak stack of the MPC binary: ${mpc} KiB (ulimit -s bisection)"
echo "peak stack of an empty C main: ${base} KiB"
echo "the workspace (size_of::<Controller>, in its own frame): ${ws:-?} bytes"
echo "the constrained workspace (size_of::<ConstrainedController>, in the next frame): ${cws:-?} bytes"
echo "the robot's workspace (size_of::<RobotController>, in the last frame): ${rws:-?} bytes"
echo "(page granularity, and the kernel randomises where the stack starts: repeated runs vary by a few KiB)"
# byte-exact where valgrind is installed: massif's largest sampled stack size
if command -v valgrind >/dev/null; then
  massif() {
    env -i "$(command -v valgrind)" -q --tool=massif --stacks=yes \
      --massif-out-file="$empty/massif.out" "$1" >/dev/null 2>&1
    sed -n 's/^mem_stacks_B=//p' "$empty/massif.out" | sort -n | tail -n 1
  }
  echo "valgrind massif --stacks=yes: MPC binary $(massif "$bin") B, empty C main $(massif "$empty/main") B"
fi
