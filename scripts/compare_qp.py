#!/usr/bin/env python3
"""costate::qp against OSQP, PIQP and Clarabel on the same seeded OCP QPs, in one run.

Usage (from the repository root, after `bash peers/setup.sh casadi`; runs in that venv):

    python3 scripts/compare_qp.py [--quick] [--runs 2]
    python3 scripts/compare_qp.py --fixture     # rewrites runtime/tests/fixtures/qp_peers.json

The problems (nx = 12, nu = 4, four polytopic rows per stage, T = 100 and 1000; boxes on
states and controls, terminal state box; see runtime/src/qp/seeded.rs) are generated once, in
Rust, by our timing binary (`cargo run --release -p costate-examples --bin qp_bench`), which
writes them to JSON with our solution; peers/qp_bench.py builds each as a sparse QP and
solves it with OSQP, PIQP (its default sparse LDL' and its multistage KKT solver for
block-tridiagonal problems) and Clarabel at tolerance 1e-10. The table gives per case and
solver the status, the objective, its relative difference to ours, the largest control
difference, the median time (setup + solve for the peers, a whole cold solve for us) and our
time as a fraction of it. The machine is shared: ours runs before and after the peers
(--runs pairs), and the table uses the median of our runs. Draws docs/figures/qp.png
(out/figures/ with --quick).

--fixture solves the small cases (nx = 4, nu = 2, two rows, T = 20, seeds 1-3) with every
peer and writes their objectives and controls, which `cargo test -p costate --test qp` checks
ours against without Python.
"""

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

import peers

peers.use_venv("casadi")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "out" / "compare_qp"
CASES = ["ocp_T100", "ocp_T1000"]
FIXTURES = ["fixture_seed1", "fixture_seed2", "fixture_seed3"]


def ours(quick):
    cmd = ["cargo", "run", "--release", "-q", "-p", "costate-examples", "--bin", "qp_bench", "--",
           "--out", str(OUT / "problems")] + (["--quick"] if quick else [])
    print("$", " ".join(cmd), flush=True)
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit(f"qp_bench failed:\n{res.stdout}{res.stderr}")
    for line in res.stdout.splitlines():
        if not line.startswith("OURS "):
            print("  " + line)
    line = [ln for ln in res.stdout.splitlines() if ln.startswith("OURS ")][-1]
    return {c["case"]: c for c in json.loads(line[len("OURS "):])["cases"]}


def peer_results(cases, quick):
    peers.run("casadi", "qp_bench.py", "--problems", OUT / "problems", "--cases", ",".join(cases),
              *(["--quick"] if quick else []))
    return json.loads((peers.out_dir("casadi") / "qp_peers.json").read_text())


def our_solution(case):
    return json.loads((OUT / "problems" / f"{case}.ours.json").read_text())


def fixture():
    ours(quick=True)
    res = peer_results(FIXTURES, quick=True)
    fix = {}
    for case in FIXTURES:
        fix[case] = {"seed": int(case[-1]), "horizon": 20,
                     "peers": {s: {"status": r["status"], "cost": r["cost"], "controls": r["controls"]}
                               for s, r in res[case].items() if "cost" in r}}
        mine = our_solution(case)["cost"]
        for s, r in fix[case]["peers"].items():
            print(f"{case} {s:16} {r['status']:28} {r['cost']:.12e}  rel diff to ours {abs(r['cost'] - mine) / abs(mine):.1e}")
    path = ROOT / "runtime" / "tests" / "fixtures" / "qp_peers.json"
    path.write_text(json.dumps(fix, indent=1) + "\n")
    print(f"wrote {path.relative_to(ROOT)}")


def main():
    p = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    p.add_argument("--quick", action="store_true", help="few repetitions: a smoke test, timings mean nothing")
    p.add_argument("--runs", type=int, default=2, help="our runs (the peers run once, between them)")
    p.add_argument("--fixture", action="store_true", help="rewrite the test fixture of peer optima")
    args = p.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    if args.fixture:
        return fixture()
    runs = [ours(args.quick)]
    res = peer_results(CASES, args.quick)
    for _ in range(max(args.runs - 1, 1)):
        runs.append(ours(args.quick))
    rows, table = [], []
    header = f"{'case':10} {'solver':16} {'status':24} {'objective':>20} {'rel. diff':>9} {'max |du|':>9} {'time ms':>9} {'ours / it':>9}"
    print("\n" + header + "\n" + "-" * len(header))
    for case in CASES:
        mine = our_solution(case)
        t_ours = statistics.median(r[case]["time_us"] for r in runs)
        u_ours = np.array(mine["controls"])
        per_run = ", ".join("%.3f" % (r[case]["time_us"] / 1e3) for r in runs)
        status = "Solved" if mine["solved"] else "NOT SOLVED"
        print(f"{case:10} {'costate::qp':16} {status:24} {mine['cost']:20.12e} {'':>9} {'':>9} {t_ours / 1e3:9.3f} {'':>9}"
              f"   ({mine['iterations']} iterations; runs {per_run} ms)")
        fastest = None
        for solver, r in res[case].items():
            if "cost" not in r:
                print(f"{case:10} {solver:16} {r['status']}")
                continue
            rel = abs(r["cost"] - mine["cost"]) / abs(mine["cost"])
            du = float(np.max(np.abs(np.array(r["controls"]) - u_ours)))
            ratio = t_ours / r["time_us"]
            print(f"{case:10} {solver:16} {r['status']:24} {r['cost']:20.12e} {rel:9.1e} {du:9.1e} {r['time_us'] / 1e3:9.3f} {ratio:9.3f}")
            table.append({"case": case, "solver": solver, "status": r["status"], "cost": r["cost"],
                          "rel_diff": rel, "max_du": du, "time_us": r["time_us"], "ratio": ratio})
            if fastest is None or r["time_us"] < fastest[1]:
                fastest = (solver, r["time_us"])
        rows.append((case, t_ours, fastest))
        print(f"{case:10} fastest peer {fastest[0]}: ours is {t_ours / fastest[1]:.3f}x its time\n")
    (OUT / "table.json").write_text(json.dumps({"rows": table, "ours": runs}, indent=1) + "\n")
    solvers = list(res[CASES[0]].keys())
    series = [("costate::qp", [r[1] / 1e3 for r in rows])] + [
        (s, [res[c][s].get("time_us", float("nan")) / 1e3 for c in CASES]) for s in solvers]
    peers.plot_bars("qp", "OCP QP, nx = 12, nu = 4, 4 polytopic rows: solve time", ["T = 100", "T = 1000"],
                    series, args.quick, ylabel="time per solve (ms)")


if __name__ == "__main__":
    main()
