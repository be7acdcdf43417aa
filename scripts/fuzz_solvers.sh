#!/usr/bin/env bash
# The solvers' fuzzing at scale: `tests/tests/fuzz_solvers.rs` (iLQR, DDP, MPC and the augmented
# Lagrangian on the random models of `costate_tests::random`, the Riccati solvers on random
# systems) with CASES cases per
# property, in CHUNKS runs of different seeds (the first run's seed is FIRST). Prints each run's
# result and the total time; exits non-zero on the first failing run, whose output names the
# minimal failing input.
#   bash scripts/fuzz_solvers.sh [CASES=100000] [CHUNKS=10] [FIRST=1]
# PROFILE=test runs the test profile's binary (what `cargo test --workspace` already built)
# instead of a release build of the tests crate.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cases=${1:-100000}
chunks=${2:-10}
first=${3:-1}
per=$((cases / chunks))
profile=${PROFILE:-release}
cargo test --workspace --profile "$profile" --test fuzz_solvers --no-run -q
start=$(date +%s)
for ((k = 0; k < chunks; k++)); do
  seed=$((first + k))
  echo "--- seed $seed, $per cases per property"
  SOLVER_FUZZ_SEED=$seed SOLVER_FUZZ_CASES=$per \
    cargo test --workspace --profile "$profile" --test fuzz_solvers -q 2>&1 | grep -E "test result|minimal failing|Test failed"
done
echo "fuzz_solvers: $cases cases per property in $(( $(date +%s) - start )) s"
