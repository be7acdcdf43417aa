"""Writes `examples/robots/talos_left_arm.urdf`, the plant of the `talos_arm` example (cargo
feature `talos` of costate-examples) and of `scripts/compare_crocoddyl_arm.py`, on this
machine only.

Run in the Crocoddyl venv:

    ~/.cache/costate-peers/venv-crocoddyl/bin/python peers/talos_arm_urdf.py [--out PATH]

It is example-robot-data 6.0.0's `talos_data/robots/talos_left_arm.urdf` stripped as
`pinocchio_fixtures.py` strips every robot (visuals, collisions, Gazebo and transmissions
removed; kinematics, inertias and limits kept) and, in addition, without the joints'
`<dynamics damping="1.0" friction="1.0">`: Crocoddyl's `DifferentialActionModelFreeFwdDynamics`
(Pinocchio's ABA) ignores them, and the DSL's robot form would subtract `damping v + friction
tanh(v / 0.01)` from the torques, so with them the two solvers would not solve the same
problem. The file is not committed (its header says CC BY-NC-ND 3.0, so a stripped copy is a
derivative it forbids; `codegen/tests/fixtures/robots/LICENSE.md`); `examples/robots/.gitignore`
keeps it out. The SRDF's `half_sitting` (the benchmark's start here, `arm_up` not being in
example-robot-data 6.0.0's `talos.srdf`) is printed for the record.
"""

import argparse
import os
import re

import sys

import pinocchio as pin

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pinocchio_fixtures import ROBOTS, robots_dir, stripped_urdf  # noqa: E402


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    default = os.path.join(here, "..", "examples", "robots", "talos_left_arm.urdf")
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=default)
    args = ap.parse_args()
    src = os.path.join(robots_dir(), ROBOTS["talos_left_arm"])
    text = stripped_urdf("talos_left_arm", src)
    text, dropped = re.subn(r"\s*<dynamics [^>]*/>", "", text)
    text = text.replace(
        "Gazebo and transmissions removed.",
        "Gazebo and transmissions removed;\n     the joints' <dynamics> removed by peers/talos_arm_urdf.py (Crocoddyl's ABA ignores them).",
    ).replace(
        "Licence: see LICENSE.md next to this file.",
        "Licence: the header below (CC BY-NC-ND 3.0): written on this machine, never committed\n     (codegen/tests/fixtures/robots/LICENSE.md).",
    )
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        f.write(text)
    model = pin.buildModelFromUrdf(args.out)
    srdf = os.path.join(robots_dir(), "talos_data", "srdf", "talos.srdf")
    pin.loadReferenceConfigurations(model, srdf, False)
    half = model.referenceConfigurations["half_sitting"]
    print(f"{args.out}: nq {model.nq}, {dropped} <dynamics> dropped, half_sitting {half.tolist()}")


if __name__ == "__main__":
    main()
