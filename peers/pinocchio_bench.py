"""Pinocchio's side of scripts/compare_pinocchio.py: per call, single-threaded, `aba` and
`computeABADerivatives` of the committed panda and ur5 URDFs at the 20 states of their
fixtures (codegen/tests/fixtures/robots/<robot>.json), timed as examples/src/bin/peer_pinocchio.rs
times ours: 7 rounds (after one untimed) of the states called in turn for about 0.1 s each,
the median round's time per call in nanoseconds.

These are Python calls: each includes the binding's overhead (argument conversion, the result's
numpy array). `call_overhead_ns` times `pin.neutral(model)` the same way, a call that does
almost no work, as an estimate of that overhead; the script reports both raw figures and
figures less the overhead.

    ~/.cache/costate-peers/venv-crocoddyl/bin/python peers/pinocchio_bench.py [--quick] [--out DIR]

Prints `PEER {json}`.
"""

import argparse
import json
import os
import time

import numpy as np
import pinocchio as pin

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
FIXTURES = os.path.join(ROOT, "codegen", "tests", "fixtures", "robots")


def per_call_ns(points, budget_s, f):
    def round_(calls):
        n = len(points)
        start = time.perf_counter()
        for k in range(calls):
            f(*points[k % n])
        return time.perf_counter() - start

    probe = len(points) * 10
    calls = max(probe, int(budget_s / max(round_(probe), 1e-9) * probe))
    times = sorted(round_(calls) / calls * 1e9 for _ in range(7))
    return times[len(times) // 2]


def robot(name, budget_s):
    model = pin.buildModelFromUrdf(os.path.join(FIXTURES, f"{name}.urdf"))
    data = model.createData()
    with open(os.path.join(FIXTURES, f"{name}.json")) as f:
        states = json.load(f)["states"]
    points = [(np.array(s["q"]), np.array(s["v"]), np.array(s["tau"])) for s in states]
    worst = max(float(np.max(np.abs(pin.aba(model, data, q, v, tau) - np.array(s["aba"]))))
                for (q, v, tau), s in zip(points, states))
    return {
        "dof": model.nv,
        "states": len(points),
        "aba_ns": per_call_ns(points, budget_s, lambda q, v, tau: pin.aba(model, data, q, v, tau)),
        "aba_derivatives_ns": per_call_ns(
            points, budget_s, lambda q, v, tau: pin.computeABADerivatives(model, data, q, v, tau)),
        "call_overhead_ns": per_call_ns(points, budget_s, lambda q, v, tau: pin.neutral(model)),
        "max_abs_diff_vs_fixture": worst,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    budget = 0.005 if args.quick else 0.1
    figures = {name: robot(name, budget) for name in ("panda", "ur5")}
    for name, f in figures.items():
        print(f"{name}: aba {f['aba_ns']:.0f} ns, computeABADerivatives {f['aba_derivatives_ns']:.0f} ns, "
              f"binding overhead ~{f['call_overhead_ns']:.0f} ns")
    out = {"pinocchio": pin.__version__, "figures": figures}
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "pinocchio_bench.json"), "w") as f:
            json.dump(out, f, indent=1)
    print("PEER " + json.dumps(out))


if __name__ == "__main__":
    main()
