#!/usr/bin/env python3
"""Regenerate the Riccati / LQR test fixtures of runtime/tests/fixtures/ from the SciPy peer.

Usage (from the repository root; the peer venv is made by ../shared/peers/casadi/setup.sh):

    ~/.cache/costate-peers/venv-casadi/bin/python scripts/gen_riccati_fixtures.py [--peers-out DIR]

1. Runs ../shared/peers/casadi/riccati.py --quick --out DIR (SciPy 1.17 / python-control; the
   timings of --quick are not used) unless --peers-out points at an existing run.
2. Copies riccati_n{4,16,64,256}.json (A, B, Q, R and SciPy's P_dare, P_care) and power_plant.json
   as compact JSON into runtime/tests/fixtures/, and the scalar table of seed 000.
3. Writes finite_horizon.json: a random time-varying LQR with affine dynamics, cross terms and a
   terminal cost (n = 4, m = 2, N = 12), solved by numpy as one dense KKT system (an oracle
   independent of any Riccati recursion).
Floats are written with Python's repr, which reads back as the same double.
"""

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
FIX = ROOT / "runtime" / "tests" / "fixtures"
PEER = ROOT.parent / "shared" / "peers" / "casadi" / "riccati.py"


def dump(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f, separators=(",", ":"))
        f.write("\n")
    print(f"wrote {path.relative_to(ROOT)} ({path.stat().st_size} bytes)")


def finite_horizon(n=4, m=2, N=12, seed=2024):
    rng = np.random.default_rng(seed)
    stages = []
    for _ in range(N):
        A = np.eye(n) + 0.2 * rng.standard_normal((n, n))
        B = rng.standard_normal((n, m))
        f = 0.1 * rng.standard_normal(n)
        L = rng.standard_normal((n + m, n + m)) / np.sqrt(n + m)
        C = L @ L.T + 0.1 * np.eye(n + m)
        c = rng.standard_normal(n + m)
        stages.append({"A": A, "B": B, "f": f, "C": C, "c": c})
    L = rng.standard_normal((n, n))
    VN = L @ L.T / n + np.eye(n)
    vN = rng.standard_normal(n)
    x0 = rng.standard_normal(n)
    # variables: x_1..x_N (n each), u_0..u_{N-1} (m each); x_0 fixed
    nz = N * n + N * m
    xi = lambda t: slice((t - 1) * n, t * n)  # t = 1..N
    ui = lambda t: slice(N * n + t * m, N * n + (t + 1) * m)
    H = np.zeros((nz, nz))
    g = np.zeros(nz)
    const = 0.0
    for t, s in enumerate(stages):
        C, c = s["C"], s["c"]
        Cxx, Cxu, Cuu = C[:n, :n], C[:n, n:], C[n:, n:]
        cx, cu = c[:n], c[n:]
        H[ui(t), ui(t)] += Cuu
        g[ui(t)] += cu
        if t == 0:
            const += 0.5 * x0 @ Cxx @ x0 + cx @ x0
            g[ui(t)] += Cxu.T @ x0
        else:
            H[xi(t), xi(t)] += Cxx
            H[xi(t), ui(t)] += Cxu
            H[ui(t), xi(t)] += Cxu.T
            g[xi(t)] += cx
    H[xi(N), xi(N)] += VN
    g[xi(N)] += vN
    E = np.zeros((N * n, nz))
    e = np.zeros(N * n)
    for t, s in enumerate(stages):  # x_{t+1} - A x_t - B u_t = f_t
        row = slice(t * n, (t + 1) * n)
        E[row, xi(t + 1)] = np.eye(n)
        E[row, ui(t)] = -s["B"]
        if t == 0:
            e[row] = s["f"] + s["A"] @ x0
        else:
            E[row, xi(t)] = -s["A"]
            e[row] = s["f"]
    K = np.block([[H, E.T], [E, np.zeros((N * n, N * n))]])
    sol = np.linalg.solve(K, np.concatenate([-g, e]))
    z = sol[:nz]
    cost = 0.5 * z @ H @ z + g @ z + const
    xs = [x0] + [z[xi(t)] for t in range(1, N + 1)]
    us = [z[ui(t)] for t in range(N)]
    tolist = lambda a: np.asarray(a).tolist()
    return {"n": n, "m": m, "N": N, "seed": seed, "method": "numpy dense KKT solve",
            "stages": [{k: tolist(v) for k, v in s.items()} for s in stages],
            "VN": tolist(VN), "vN": tolist(vN), "x0": tolist(x0),
            "cost": float(cost), "xs": [tolist(x) for x in xs], "us": [tolist(u) for u in us]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--peers-out", type=Path, help="an existing riccati.py output folder")
    args = ap.parse_args()
    FIX.mkdir(parents=True, exist_ok=True)
    out = args.peers_out
    if out is None:
        out = Path(tempfile.mkdtemp(prefix="costate-riccati-"))
        subprocess.run([sys.executable, str(PEER), "--quick", "--out", str(out)], check=True)
    keep = ["n", "m", "seed", "dare_rel_residual", "care_rel_residual", "A", "B", "Q", "R", "P_dare", "P_care"]
    for n in (4, 16, 64, 256):
        d = json.load(open(out / f"riccati_n{n}.json"))
        dump(FIX / f"riccati_n{n}.json", {k: d[k] for k in keep})
    dump(FIX / "power_plant.json", json.load(open(out / "power_plant.json")))
    r = json.load(open(out / "riccati.json"))
    dump(FIX / "scalar_lqr.json", r["scalar_lqr"])
    dump(FIX / "finite_horizon.json", finite_horizon())


if __name__ == "__main__":
    main()
