"""The cart-pole swing-up on a track (examples/examples/cartpole_track.rs) as CasADi + Ipopt
see it: the same multiple-shooting NLP costate's SQP solves.

    python peers/cartpole_track_ipopt.py [--runs N] [--p-max P] [--u-max U] [--json PATH]

The model of examples/src/models/cartpole.rs (mc = 1, mp = 0.3, l = 0.5, g = 9.81, theta = 0
hanging down), one classical RK4 step of dt = 0.05 with the force held, T = 80, x0 = 0;
running cost 0.5 r u^2 (r = 0.01), terminal cost 0.5 sum qf_i (x_i - target_i)^2 with
qf = (1000, 1000, 100, 100), target (0, pi, 0, 0). Decision variables x_0 .. x_T and
u_0 .. u_{T-1}; constraints the RK4 defects, x_0 = x0, |p_t| <= p_max at t = 1 .. T and
|u_t| <= u_max. Exact Hessians (CasADi SX), tol 1e-10 and constr_viol_tol 1e-12 so that the
optimum is pinned to well below the 1e-6 relative of the comparison; started from the same
guess as the example: the states on the straight line from x0 to the target, the controls 0.

Prints one line `PEER {json}`: status, iterations, cost, the states and controls, and the
median wall time of --runs solves after a warm-up (the NLP is built once, untimed).
"""

import argparse
import json
import statistics
import time

import casadi as ca
import numpy as np

from cartpole_model import QF, R, T, TARGET, rk4


def build(p_max, u_max):
    """w = (x_0, u_0, x_1, ..., u_{T-1}, x_T); g = x_0 - x0 and the RK4 defects."""
    xs, us = ca.SX.sym("x", 4), ca.SX.sym("u")
    step = ca.Function("step", [xs, us], [rk4(xs, us)])
    X = [ca.SX.sym(f"x{t}", 4) for t in range(T + 1)]
    U = [ca.SX.sym(f"u{t}") for t in range(T)]
    w, g, cost = [X[0]], [X[0]], 0
    lbw, ubw = [-np.inf] * 4, [np.inf] * 4
    for t in range(T):
        w += [U[t], X[t + 1]]
        lbw += [-u_max, -p_max] + [-np.inf] * 3
        ubw += [u_max, p_max] + [np.inf] * 3
        cost += 0.5 * R * U[t] ** 2
        g.append(X[t + 1] - step(X[t], U[t]))
    e = X[T] - TARGET
    cost += 0.5 * ca.sumsqr(ca.sqrt(QF) * e)
    nlp = {"x": ca.vertcat(*w), "f": cost, "g": ca.vertcat(*g)}
    opts = {"print_time": False,
            "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-10, "constr_viol_tol": 1e-12}}
    solver = ca.nlpsol("track", "ipopt", nlp, opts)
    return solver, np.array(lbw), np.array(ubw), nlp["g"].numel()


def guess():
    """States on the straight line from x0 = 0 to the target, controls 0."""
    w = []
    for t in range(T + 1):
        w += list(TARGET * t / T)
        if t < T:
            w.append(0.0)
    return np.array(w)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--p-max", type=float, required=True)
    ap.add_argument("--u-max", type=float, required=True)
    args = ap.parse_args()
    solver, lbw, ubw, ng = build(args.p_max, args.u_max)
    walls, sol = [], None
    for _ in range(args.runs + 1):  # the first solve is a warm-up
        start = time.perf_counter()
        sol = solver(x0=guess(), lbx=lbw, ubx=ubw, lbg=np.zeros(ng), ubg=np.zeros(ng))
        walls.append((time.perf_counter() - start) * 1e3)
    w = np.array(sol["x"]).ravel()
    states = [w[5 * t:5 * t + 4].tolist() for t in range(T + 1)]
    controls = [float(w[5 * t + 4]) for t in range(T)]
    g = np.array(sol["g"]).ravel()
    p = np.array([x[0] for x in states[1:]])
    violation = max(float(np.max(np.abs(g))), float(np.max(np.abs(p)) - args.p_max),
                    float(np.max(np.abs(controls)) - args.u_max), 0.0)
    stats = solver.stats()
    print("PEER " + json.dumps({
        "casadi": ca.__version__, "status": stats["return_status"],
        "iterations": stats["iter_count"], "cost": float(sol["f"]), "violation": violation,
        "states": states, "controls": controls,
        "solve_ms": statistics.median(walls[1:]), "runs": args.runs}))


if __name__ == "__main__":
    main()
