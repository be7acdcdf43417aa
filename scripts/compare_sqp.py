#!/usr/bin/env python3
"""The cart-pole swing-up on a track (`examples/examples/cartpole_track.rs`, costate's SQP)
against CasADi + Ipopt on the same multiple-shooting NLP (`peers/cartpole_track_ipopt.py`), in
one run.

Usage (from the repository root, after `bash peers/setup.sh casadi`):

    python3 scripts/compare_sqp.py [--runs N]

Runs the example in --release (its RESULT line: cost, iterations, violation, median solve
time), then the peer with the example's track and force limits and the same start (the
straight line of states, zero forces), and prints both optima, their relative difference,
both violations and the time ratio. Exits non-zero unless the optima agree to 1e-6 relative
and costate's violation is at most 1e-9. Writes out/compare_sqp/result.json.
"""

import argparse
import json
import subprocess
import sys

import peers

ROOT = peers.ROOT
OUT = ROOT / "out" / "compare_sqp"
P_MAX, U_MAX = 0.5, 6.0  # examples/src/sqp_problems.rs: SWING_UP_TRACK, SWING_UP_FORCE


def costate_result():
    out = subprocess.run(
        ["cargo", "run", "--release", "-q", "-p", "costate-examples", "--example", "cartpole_track"],
        cwd=ROOT, check=True, capture_output=True, text=True).stdout
    line = [s for s in out.splitlines() if s.startswith("RESULT ")][-1]
    return json.loads(line[len("RESULT "):])


def ipopt_result(runs):
    out = subprocess.run(
        [str(peers.python("casadi")), str(peers.PROGRAMS / "cartpole_track_ipopt.py"),
         "--runs", str(runs), "--p-max", str(P_MAX), "--u-max", str(U_MAX)],
        cwd=ROOT, check=True, capture_output=True, text=True).stdout
    line = [s for s in out.splitlines() if s.startswith("PEER ")][-1]
    return json.loads(line[len("PEER "):])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    ours = costate_result()
    peer = ipopt_result(args.runs)
    rel = abs(ours["cost"] - peer["cost"]) / abs(peer["cost"])
    ratio = ours["solve_ms"] / peer["solve_ms"]
    print(f"CasADi {peer['casadi']} + Ipopt: {peer['status']}, {peer['iterations']} iterations, "
          f"cost {peer['cost']:.12g}, violation {peer['violation']:.1e}, "
          f"median solve {peer['solve_ms']:.2f} ms over {args.runs}")
    print(f"costate SQP: converged {ours['converged']}, {ours['iterations']} iterations "
          f"({ours['qp_iterations']} QP iterations), cost {ours['cost']:.12g}, "
          f"violation {ours['violation']:.1e}, median solve {ours['solve_ms']:.3f} ms")
    print(f"relative cost difference {rel:.1e}; time ratio costate / Ipopt {ratio:.4f}")
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / "result.json"
    peer_summary = {k: v for k, v in peer.items() if k not in ("states", "controls")}
    path.write_text(json.dumps({"ipopt": peer_summary, "costate": ours,
                                "rel_cost_diff": rel, "ratio_to_ipopt": ratio}, indent=2))
    print(f"wrote {path.relative_to(ROOT)}")
    sys.exit(0 if rel <= 1e-6 and ours["violation"] <= 1e-9 and ours["converged"] else 1)


if __name__ == "__main__":
    main()
