#!/usr/bin/env python3
"""Crocoddyl's own arm benchmark (its `benchmark/factory/arm.hpp`: TALOS's left arm, the gripper
to a placement, FDDP) solved by costate and by Crocoddyl 3.2.1 in one run, side by side.

The problem is the `talos_arm` example's (examples/examples/talos_arm.rs) and
peers/crocoddyl_arm_bench.py's, whose docs say it exactly; both sides single-threaded (Crocoddyl's
`nthreads = 1`, OMP/BLAS threads 1; ours has no threads). Runs, in turn: peers/talos_arm_urdf.py
when examples/robots/talos_left_arm.urdf is missing (the URDF may not be committed), the release
build of the example (feature `talos`), our example with `--repeat N`, Crocoddyl's side, ours
again. Prints the two costs and their relative difference, the iteration counts (Crocoddyl's
count on both sides: our steps + the final backward pass) and the time per iteration (median
solve / iterations) with the ratio ours / Crocoddyl's: ours the median over our runs of each
run's median of N solves, Crocoddyl's the median of its solves over about 3 s.

    python3 scripts/compare_crocoddyl_arm.py [--quick] [--repeat N]

--quick    N = 3 and Crocoddyl's few repetitions: checks that everything runs; timings mean little
--repeat N our solves per run (default 30)

Writes out/compare_crocoddyl_arm/compare.json and compare.md. Needs `bash peers/setup.sh
crocoddyl`; CARGO_TARGET_DIR is honoured.
"""

import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import peers

ROOT = peers.ROOT
OUT = ROOT / "out" / "compare_crocoddyl_arm"
URDF = ROOT / "examples" / "robots" / "talos_left_arm.urdf"


def target_dir():
    return Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target")


def build_ours():
    subprocess.run(["cargo", "build", "-q", "--release", "-p", "costate-examples", "--features", "talos",
                    "--example", "talos_arm"], cwd=ROOT, check=True)


def ours(repeat):
    exe = target_dir() / "release" / "examples" / "talos_arm"
    res = subprocess.run([str(exe), "--repeat", str(repeat)], cwd=ROOT, check=True, capture_output=True, text=True)
    line = [ln for ln in res.stdout.splitlines() if ln.startswith("RESULT ")][-1]
    return json.loads(line[len("RESULT "):])


def main():
    quick = "--quick" in sys.argv
    repeat = 3 if quick else 30
    if "--repeat" in sys.argv:
        repeat = int(sys.argv[sys.argv.index("--repeat") + 1])
    py = peers.python("crocoddyl")
    if not URDF.is_file():
        subprocess.run([str(py), str(peers.PROGRAMS / "talos_arm_urdf.py")], check=True)
    OUT.mkdir(parents=True, exist_ok=True)
    build_ours()
    runs = [ours(repeat)]
    theirs = peers.run("crocoddyl", "crocoddyl_arm_bench.py", *(["--quick"] if quick else []))["talos_arm"]["fddp"]
    runs.append(ours(repeat))
    first = runs[0]
    if any(r["cost"] != first["cost"] or r["iterations"] != first["iterations"] or not r["repeats_agree"]
           for r in runs):
        sys.exit(f"our solves differ between runs: {runs}")
    per_iter = statistics.median(r["per_iter_us"] for r in runs)
    solve_ms = statistics.median(r["median_solve_ms"] for r in runs)
    rel = abs(first["cost"] - theirs["cost"]) / abs(theirs["cost"])
    row = {
        "cost_ours": first["cost"], "cost_crocoddyl": theirs["cost"], "cost_rel_diff": rel,
        "iters_ours": first["crocoddyl_iterations"], "iters_crocoddyl": theirs["iters"],
        "converged_ours": first["converged"], "converged_crocoddyl": theirs["converged"],
        "solve_ms_ours": solve_ms, "solve_ms_crocoddyl": theirs["solve_us"] / 1e3,
        "per_iter_us_ours": per_iter, "per_iter_us_crocoddyl": theirs["per_iter_us"],
        "per_iter_ratio": per_iter / theirs["per_iter_us"],
        "position_error_ours": first["position_error"], "position_error_crocoddyl": theirs["position_error"],
    }
    meta = {"crocoddyl_version": "3.2.1", "quick": quick, "repeat": repeat, "our_runs": len(runs),
            "when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "load_average": os.getloadavg()}
    md = "\n".join([
        f"TALOS arm benchmark (Crocoddyl's `arm.hpp`, FDDP), costate vs Crocoddyl {meta['crocoddyl_version']}, "
        f"single-threaded ({meta['when']}; quick={quick}; load {meta['load_average'][0]:.2f}). Iterations in "
        "Crocoddyl's count on both sides; time per iteration = median solve / iterations.", "",
        "| | cost | iterations | converged | solve (ms) | µs / iteration | gripper miss (m) |",
        "|---|---|---|---|---|---|---|",
        f"| costate | {row['cost_ours']:.15g} | {row['iters_ours']} | {row['converged_ours']} | "
        f"{row['solve_ms_ours']:.1f} | {row['per_iter_us_ours']:.0f} | {row['position_error_ours']:.2e} |",
        f"| Crocoddyl | {row['cost_crocoddyl']:.15g} | {row['iters_crocoddyl']} | {row['converged_crocoddyl']} | "
        f"{row['solve_ms_crocoddyl']:.1f} | {row['per_iter_us_crocoddyl']:.0f} | "
        f"{row['position_error_crocoddyl']:.2e} |", "",
        f"cost relative difference {rel:.1e}; iterations {row['iters_ours']} vs {row['iters_crocoddyl']}; "
        f"time per iteration ours / Crocoddyl's = {row['per_iter_ratio']:.2f}x", ""])
    print(md)
    (OUT / "compare.json").write_text(json.dumps({"meta": meta, "row": row, "ours": runs, "crocoddyl": theirs},
                                                 indent=1) + "\n")
    (OUT / "compare.md").write_text(md)
    print(f"wrote {OUT / 'compare.json'} and {OUT / 'compare.md'}")


if __name__ == "__main__":
    main()
