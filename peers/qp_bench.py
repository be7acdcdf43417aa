"""The peers of the QP comparison: OSQP, PIQP and Clarabel on the seeded OCP QPs that
`cargo run --release -p costate-examples --bin qp_bench -- --out DIR` wrote to DIR/<case>.json.

    python peers/qp_bench.py --out OUT --problems DIR [--cases ocp_T100,ocp_T1000] [--quick]

Each problem becomes one sparse QP over z = [x_0, u_0, x_1, u_1, ..., x_T] (interleaved, so
the KKT matrix is banded): the cost blocks [[Q, S'], [S, R]] per stage and Q_T, the
equalities x_0 = x0 and A x_t + B u_t - x_{t+1} = -f_t, the state and control boxes (the fixed
x_0's excepted) and the general rows D x + E u (D x_T at the last knot). Every solver gets it in
its own form (OSQP: l <= A z <= u; PIQP: equalities, two-sided general rows and variable
bounds; Clarabel: a zero cone and a nonnegative cone) with tight tolerances (1e-10, OSQP with
polishing), and is timed as setup + solve (the data of an SQP's QP change at every
iteration, so no solver keeps its factorisation), median of repeated calls, after the sparse
matrices are built. Writes OUT/qp_peers.json (per case and solver: status, objective,
controls, time) and ends with the PEER line.
"""

import json
from pathlib import Path

import bench_io

import numpy as np
import scipy.sparse as sp

import clarabel
import osqp
import piqp

TOL = 1e-10


def arr(v):
    """A JSON vector with null for an infinite bound, as the Rust side writes it."""
    return np.array([np.nan if e is None else e for e in v], dtype=float)


def bound(v, sign):
    a = arr(v)
    a[np.isnan(a)] = sign * np.inf
    return a


def build(prob):
    """(P, q, Aeq, beq, G, gl, gu, xl, xu, n, controls index) of one problem."""
    nx, nu, T = prob["nx"], prob["nu"], prob["horizon"]
    knots = prob["knots"]
    stride = nx + nu
    n = T * stride + nx
    ix = lambda t: t * stride  # noqa: E731
    iu = lambda t: t * stride + nx  # noqa: E731
    P = sp.lil_matrix((n, n))
    q = np.zeros(n)
    Aeq = sp.lil_matrix(((T + 1) * nx, n))
    beq = np.zeros((T + 1) * nx)
    x0 = arr(prob["x0"])
    Aeq[0:nx, 0:nx] = np.eye(nx)
    beq[0:nx] = x0
    xl, xu = np.full(n, -np.inf), np.full(n, np.inf)
    grows, gl, gu = [], [], []
    for t, k in enumerate(knots):
        lxx = np.array(k["lxx"])
        P[ix(t):ix(t) + nx, ix(t):ix(t) + nx] = lxx
        q[ix(t):ix(t) + nx] = arr(k["lx"])
        if t > 0:
            xl[ix(t):ix(t) + nx] = bound(k["x_lower"], -1)
            xu[ix(t):ix(t) + nx] = bound(k["x_upper"], 1)
        d = np.array(k["d"]).reshape(-1, nx)
        lo, hi = bound(k["g_lower"], -1), bound(k["g_upper"], 1)
        e = np.array(k["e"]).reshape(-1, nu) if t < T else None
        for i in range(d.shape[0]):
            if np.isfinite(lo[i]) or np.isfinite(hi[i]):
                row = np.zeros(n)
                row[ix(t):ix(t) + nx] = d[i]
                if t < T:
                    row[iu(t):iu(t) + nu] = e[i]
                grows.append(row)
                gl.append(lo[i])
                gu.append(hi[i])
        if t == T:
            break
        lux = np.array(k["lux"])
        P[iu(t):iu(t) + nu, ix(t):ix(t) + nx] = lux
        P[ix(t):ix(t) + nx, iu(t):iu(t) + nu] = lux.T
        P[iu(t):iu(t) + nu, iu(t):iu(t) + nu] = np.array(k["luu"])
        q[iu(t):iu(t) + nu] = arr(k["lu"])
        xl[iu(t):iu(t) + nu] = bound(k["u_lower"], -1)
        xu[iu(t):iu(t) + nu] = bound(k["u_upper"], 1)
        r = (t + 1) * nx
        Aeq[r:r + nx, ix(t):ix(t) + nx] = np.array(k["a"])
        Aeq[r:r + nx, iu(t):iu(t) + nu] = np.array(k["b"])
        Aeq[r:r + nx, ix(t + 1):ix(t + 1) + nx] = -np.eye(nx)
        beq[r:r + nx] = -arr(k["f"])
    G = sp.csc_matrix(np.array(grows)) if grows else sp.csc_matrix((0, n))
    controls = np.concatenate([np.arange(iu(t), iu(t) + nu) for t in range(T)])
    return dict(P=sp.csc_matrix(P), q=q, Aeq=sp.csc_matrix(Aeq), beq=beq, G=G, gl=np.array(gl),
                gu=np.array(gu), xl=xl, xu=xu, n=n, controls=controls, nu=nu)


def objective(m, z):
    return float(0.5 * z @ (m["P"] @ z) + m["q"] @ z)


def osqp_solve(m):
    n = m["n"]
    box = np.isfinite(m["xl"]) | np.isfinite(m["xu"])
    I = sp.identity(n, format="csc")[box]
    A = sp.vstack([m["Aeq"], m["G"], I], format="csc")
    lo = np.concatenate([m["beq"], m["gl"], m["xl"][box]])
    hi = np.concatenate([m["beq"], m["gu"], m["xu"][box]])
    s = osqp.OSQP()
    s.setup(sp.triu(m["P"], format="csc"), m["q"], A, lo, hi, eps_abs=TOL, eps_rel=TOL,
            max_iter=1_000_000, polishing=True, polish_refine_iter=20, verbose=False)
    r = s.solve()
    return r.info.status, r.x


def piqp_solve(m, kkt=None):
    s = piqp.SparseSolver()
    s.settings.eps_abs = TOL
    s.settings.eps_rel = TOL
    s.settings.eps_duality_gap_abs = TOL
    s.settings.eps_duality_gap_rel = TOL
    s.settings.verbose = False
    if kkt is not None:
        s.settings.kkt_solver = kkt
    s.setup(sp.triu(m["P"], format="csc"), m["q"], m["Aeq"], m["beq"], m["G"], m["gl"], m["gu"],
            m["xl"], m["xu"])
    status = s.solve()
    return str(status), np.array(s.result.x)


def clarabel_solve(m):
    n = m["n"]
    eye = sp.identity(n, format="csc")
    blocks, rhs = [m["Aeq"]], [m["beq"]]
    for C, lo, hi in ((m["G"], m["gl"], m["gu"]), (eye, m["xl"], m["xu"])):
        up, dn = np.isfinite(hi), np.isfinite(lo)
        blocks += [C[up], -C[dn]]
        rhs += [hi[up], -lo[dn]]
    A = sp.vstack(blocks, format="csc")
    b = np.concatenate(rhs)
    nineq = A.shape[0] - m["Aeq"].shape[0]
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = st.tol_ktratio = TOL
    st.max_iter = 200
    s = clarabel.DefaultSolver(sp.triu(m["P"], format="csc"), m["q"], A, b,
                               [clarabel.ZeroConeT(m["Aeq"].shape[0]), clarabel.NonnegativeConeT(nineq)], st)
    r = s.solve()
    return str(r.status), np.array(r.x)


SOLVERS = {
    "OSQP": osqp_solve,
    "PIQP": piqp_solve,
    "PIQP multistage": lambda m: piqp_solve(m, piqp.KKTSolver.sparse_multistage),
    "Clarabel": clarabel_solve,
}


def main():
    import argparse
    import sys

    p = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--problems", type=Path, required=True)
    p.add_argument("--cases", default="ocp_T100,ocp_T1000")
    p.add_argument("--quick", action="store_true")
    args = p.parse_args()
    # bench_io reads --out and --quick itself (and sets its --quick repetitions)
    sys.argv = [sys.argv[0], "--out", str(args.out)] + (["--quick"] if args.quick else [])
    bench_io.parse_args(__doc__)
    results = {}
    for case in args.cases.split(","):
        prob = json.loads((args.problems / f"{case}.json").read_text())
        m = build(prob)
        results[case] = {}
        for name, solve in SOLVERS.items():
            try:
                status, z = solve(m)
            except Exception as e:  # a solver that refuses a problem is a row, not a crash
                results[case][name] = {"status": f"error: {e}"}
                print(f"{case} {name}: error {e}", flush=True)
                continue
            big = prob["horizon"] >= 1000
            t = bench_io.bench(lambda: solve(m), 3.0 if big else 2.0, 3, 51, 1)
            u = z[m["controls"]].reshape(-1, m["nu"])
            results[case][name] = {"status": status, "cost": objective(m, z), "time_us": t,
                                   "controls": u.tolist()}
            print(f"{case} {name}: {status}, cost {objective(m, z):.12e}, {t:.0f} us", flush=True)
    bench_io.write_json(args.out / "qp_peers.json", results)
    bench_io.peer_line("qp", {c: {s: {k: v for k, v in r.items() if k != "controls"}
                                  for s, r in res.items()} for c, res in results.items()})


if __name__ == "__main__":
    main()
