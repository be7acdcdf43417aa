#!/usr/bin/env python3
"""costate's forward dynamics and their derivatives vs Pinocchio 4.0.0, per call, side by side
in one run, single-threaded, on the committed panda (7 DoF) and ur5 (6 DoF) URDFs at the same
20 fixture states.

Ours: `Ode::rate` (forward dynamics, CRBA + L D L' emitted by `#[costate::model]` from the
URDF) and `Ode::rate_jacobians` (its exact Jacobians in q, v, tau) of
`costate_examples::models::{panda, ur5}`, timed by the release binary `peer_pinocchio`
(examples/src/bin/peer_pinocchio.rs). Pinocchio's: `pin.aba` and `pin.computeABADerivatives`
(ddq_dq, ddq_dv, Minv) through its Python bindings (peers/pinocchio_bench.py in the crocoddyl
venv), whose every call includes the binding's overhead; `call_overhead_ns` (the time of
`pin.neutral(model)`) estimates it, and the table gives Pinocchio's time raw and less that
estimate. Runs: ours, Pinocchio, ours again; our figure is the median of our two runs.

    python3 scripts/compare_pinocchio.py [--quick]

--quick   short rounds on both sides: checks that everything runs; the timings mean nothing

Writes out/compare_pinocchio/compare.json and compare.md.
"""

import json
import statistics
import subprocess
import sys
import time

import peers

ROOT = peers.ROOT
OUT = ROOT / "out" / "compare_pinocchio"


def ours(quick):
    res = subprocess.run([str(ROOT / "target" / "release" / "peer_pinocchio")] + (["--quick"] if quick else []),
                         cwd=ROOT, check=True, capture_output=True, text=True)
    print(res.stdout, end="")
    line = [ln for ln in res.stdout.splitlines() if ln.startswith("OURS ")][-1]
    return json.loads(line[5:])


def main():
    quick = "--quick" in sys.argv
    subprocess.run(["cargo", "build", "-q", "--release", "-p", "costate-examples", "--bin", "peer_pinocchio"],
                   cwd=ROOT, check=True)
    first = ours(quick)
    theirs = peers.run("crocoddyl", "pinocchio_bench.py", *(["--quick"] if quick else []))
    runs = [first, ours(quick)]
    table = []
    for robot in ("panda", "ur5"):
        t = theirs[robot]
        for what, label in (("aba_ns", "forward dynamics (aba)"),
                            ("aba_derivatives_ns", "its derivatives (computeABADerivatives)")):
            mine = statistics.median(r[robot][what] for r in runs)
            net = t[what] - t["call_overhead_ns"]
            table.append({
                "robot": robot, "dof": t["dof"], "what": label,
                "ours_ns": mine, "pinocchio_ns": t[what], "pinocchio_less_overhead_ns": net,
                "ratio": mine / t[what], "ratio_less_overhead": mine / net if net > 0 else float("nan"),
            })
    meta = {"when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "quick": quick,
            "max_abs_diff_vs_pinocchio_aba": {r: first[r]["max_abs_diff_vs_pinocchio_aba"] for r in ("panda", "ur5")}}
    lines = [f"costate vs Pinocchio 4.0.0 (Python bindings), per call, one thread ({meta['when']}, quick={quick}). "
             "Goal: ratio at most 0.5.", "",
             "| robot | DoF | what | ours (ns) | Pinocchio (ns) | Pinocchio less binding overhead (ns) | ratio | ratio less overhead |",
             "|---|---|---|---|---|---|---|---|"]
    for r in table:
        lines.append(f"| {r['robot']} | {r['dof']} | {r['what']} | {r['ours_ns']:.0f} | {r['pinocchio_ns']:.0f} | "
                     f"{r['pinocchio_less_overhead_ns']:.0f} | {r['ratio']:.2f} | {r['ratio_less_overhead']:.2f} |")
    md = "\n".join(lines) + "\n"
    print(md)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "compare.json").write_text(json.dumps({"meta": meta, "rows": table, "ours": runs, "pinocchio": theirs}, indent=1))
    (OUT / "compare.md").write_text(md)
    print(f"wrote {(OUT / 'compare.md').relative_to(ROOT)}")


if __name__ == "__main__":
    main()
