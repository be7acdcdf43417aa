#!/usr/bin/env python3
"""The cart-pole swing-up of `examples/examples/cartpole.rs`, solved by CasADi + Ipopt, side by
side with costate's DDP and iLQR in one run.

Usage (from the repository root, after `bash peers/setup.sh casadi`; runs in that venv):

    python3 scripts/compare_cartpole_ipopt.py [--runs N]

The same problem exactly: the model of examples/src/models/cartpole.rs (mc = 1, mp = 0.3,
l = 0.5, g = 9.81, theta = 0 hanging down), one classical RK4 step of dt = 0.05 with the force
held, T = 80 knots, x0 = 0, target (0, pi, 0, 0); running cost 0.5 r u^2 with r = 0.01 (the
running state weights are zero), terminal cost 0.5 sum qf_i (x_i - target_i)^2 with
qf = (1000, 1000, 100, 100). Ipopt sees the problem in multiple-shooting form, built with CasADi SX (the
states are decision variables, the RK4 steps are equality constraints), exact Hessians, its
default options (tol 1e-8), the controls started at 0 and the states at the rollout of u = 0
(= x0, at rest), which is what costate's solvers start from.

Prints both optima (cost, final state), their relative difference, Ipopt's iterations and the
median wall time of --runs solves after a warm-up (the NLP and its derivatives are built
once, outside the timing), costate's median solve times from the example's RESULT line (built with
--release), and the ratios. Writes out/compare_cartpole_ipopt/result.json and draws the solve
times as docs/figures/cartpole_ipopt.png.
"""

import argparse
import json
import statistics
import subprocess
import sys
import time

import peers

peers.use_venv("casadi")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

ROOT = peers.ROOT
OUT = ROOT / "out" / "compare_cartpole_ipopt"

sys.path.insert(0, str(peers.PROGRAMS))  # the peers' shared cart-pole
from cartpole_model import DT, QF, R, T, TARGET, rk4  # noqa: E402


def build():
    """The NLP in multiple-shooting form: w = (x_0, u_0, x_1, ..., u_{T-1}, x_T), g = the RK4
    defects and x_0 - x0. Built once; only the solve is timed."""
    xs, us = ca.SX.sym("x", 4), ca.SX.sym("u")
    step = ca.Function("step", [xs, us], [rk4(xs, us)])
    X = [ca.SX.sym(f"x{t}", 4) for t in range(T + 1)]
    U = [ca.SX.sym(f"u{t}") for t in range(T)]
    w, g, cost = [X[0]], [X[0]], 0
    for t in range(T):
        w += [U[t], X[t + 1]]
        cost += 0.5 * R * U[t] ** 2
        g.append(X[t + 1] - step(X[t], U[t]))
    e = X[T] - TARGET
    cost += 0.5 * ca.sumsqr(ca.sqrt(QF) * e)
    nlp = {"x": ca.vertcat(*w), "f": cost, "g": ca.vertcat(*g)}
    solver = ca.nlpsol("swing_up", "ipopt", nlp,
                       {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}})
    return solver, nlp["x"].numel(), nlp["g"].numel()


def ipopt_runs(runs):
    solver, nw, ng = build()
    walls, sol = [], None
    for _ in range(runs + 1):  # the first solve is a warm-up
        start = time.perf_counter()
        sol = solver(x0=np.zeros(nw), lbg=np.zeros(ng), ubg=np.zeros(ng))
        walls.append((time.perf_counter() - start) * 1e3)
    w = np.array(sol["x"]).ravel()
    x_final = w[-4:]
    return solver.stats(), float(sol["f"]), x_final, walls[1:]


def costate_result():
    out = subprocess.run(
        ["cargo", "run", "--release", "-q", "-p", "costate-examples", "--example", "cartpole"],
        cwd=ROOT, check=True, capture_output=True, text=True).stdout
    line = [s for s in out.splitlines() if s.startswith("RESULT ")][-1]
    return json.loads(line[len("RESULT "):])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()

    ours = costate_result()
    stats, peer_cost, peer_xT, walls = ipopt_runs(args.runs)
    ipopt_ms = statistics.median(walls)
    rows = []
    for name, r in [("DDP", ours), ("iLQR", ours["ilqr"])]:
        rows.append({
            "solver": name, "cost": r["cost"], "iterations": r["iterations"],
            "solve_ms": r["solve_ms"],
            "rel_cost_diff": abs(r["cost"] - peer_cost) / abs(peer_cost),
            "ratio_to_ipopt": r["solve_ms"] / ipopt_ms,
            "final_state_diff": float(np.max(np.abs(np.array(r["final_state"]) - peer_xT))),
        })
    print(f"CasADi {ca.__version__} + Ipopt: {stats['return_status']}, {stats['iter_count']} iterations, "
          f"cost {peer_cost:.12g}, median solve {ipopt_ms:.2f} ms over {args.runs} solves")
    print(f"{'solver':6} {'cost':>18} {'rel. diff':>10} {'iters':>6} {'solve ms':>9} {'ratio':>7} {'|x_T diff|':>10}")
    for r in rows:
        print(f"{r['solver']:6} {r['cost']:18.12g} {r['rel_cost_diff']:10.1e} {r['iterations']:6d} "
              f"{r['solve_ms']:9.3f} {r['ratio_to_ipopt']:7.4f} {r['final_state_diff']:10.1e}")
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / "result.json"
    path.write_text(json.dumps({
        "ipopt": {"casadi": ca.__version__, "status": stats["return_status"],
                  "iterations": stats["iter_count"], "cost": peer_cost, "final_state": peer_xT.tolist(),
                  "solve_ms": ipopt_ms, "runs": args.runs},
        "costate": rows}, indent=2))
    print(f"wrote {path.relative_to(ROOT)}")
    peers.plot_bars("cartpole_ipopt", f"Cart-pole swing-up (T = {T}, RK4, dt = {DT}): median solve time",
                    ["CasADi + Ipopt\n(exact Hessians)"] + [f"costate {r['solver']}" for r in rows],
                    [("solve time", [ipopt_ms] + [r["solve_ms"] for r in rows])], quick=False, ylabel="ms", log=False)
    worst = max(r["rel_cost_diff"] for r in rows)
    sys.exit(0 if worst < 1e-6 else 1)


if __name__ == "__main__":
    main()
