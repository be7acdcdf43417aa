"""Pinocchio's `log6` at placements for `codegen/tests/placement_log.rs` (the SE(3) log of
`costate_codegen::rigid::placement_error`, the DSL's `placement_error`).

Run in the Crocoddyl venv (Pinocchio 4.0.0):

    ~/.cache/costate-peers/venv-crocoddyl/bin/python peers/log6_fixtures.py
        [--out codegen/tests/fixtures/log6.json]

Each case is a placement `M = (R, p)` with `R = pin.exp3(w)` for a chosen `w = theta a` (a a
seeded random unit axis, p standard normal) and Pinocchio's `pin.log6(M)` (linear, angular).
The angles: 40 uniform in (0, pi); tiny ones 1e-9 .. 1e-4 and small ones up to 3e-2 (around
the Taylor branch's threshold, theta about 1e-2); near pi, pi - 1e-3 .. pi - 1e-9 (around the
symmetric-part branch's); and the identity. `w` is recorded too: the angular part's exact value
(`R` is `exp3(w)` rounded), which near pi Pinocchio's `acos` matches less closely than it
matches us (about 6e-13 relative at pi - 1e-2; that angle is not in the cases).
"""

import argparse
import json

import numpy as np
import pinocchio as pin

SEED = 6


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="codegen/tests/fixtures/log6.json")
    args = ap.parse_args()
    rng = np.random.default_rng(SEED)
    thetas = list(rng.uniform(0.0, np.pi, 40))
    thetas += [10.0**e for e in np.arange(-9.0, -3.9, 0.5)]
    thetas += [1e-3, 5e-3, 9e-3, 9.9e-3, 1.0e-2, 1.01e-2, 1.1e-2, 2e-2, 3e-2]
    thetas += [np.pi - 10.0**e for e in np.arange(-3.0, -9.1, -1.0)]
    thetas += [0.0]
    cases = []
    for theta in thetas:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        w = theta * axis
        p = rng.normal(size=3)
        m = pin.SE3(pin.exp3(w), p)
        cases.append(
            {
                "theta": float(theta),
                "w": w.tolist(),
                "rotation": m.rotation.tolist(),
                "translation": m.translation.tolist(),
                "log6": pin.log6(m).vector.tolist(),
            }
        )
    with open(args.out, "w") as f:
        json.dump({"pinocchio": pin.__version__, "seed": SEED, "cases": cases}, f, indent=1)
        f.write("\n")
    print(f"{len(cases)} placements -> {args.out}")


if __name__ == "__main__":
    main()
