"""Pinocchio's side of the rigid-body engine's tests (`codegen/tests/rigid_body.rs`).

Run in the Crocoddyl venv (Pinocchio 4.0.0):

    ~/.cache/costate-peers/venv-crocoddyl/bin/python peers/pinocchio_fixtures.py
        [--states 20] [--out codegen/tests/fixtures/robots] [--no-urdf]

The URDFs come from example-robot-data 6.0.0's wheel, fetched once by
`pip download --no-deps` into `${COSTATE_PEERS:-~/.cache/costate-peers}/example-robot-data-6.0.0`
and unpacked there; the venv keeps the 5.0.0 that Crocoddyl 3.2.1's
example-robot-data-loaders 5.0.0 pins (`requirements-crocoddyl.txt` says why).

For panda, ur5 and talos_left_arm (and `branched`, a synthetic tree with two branches,
unaligned and negative axes, prismatic joints and fixed joints carrying mass) it
1. writes the URDF the tests read, `<name>.urdf`: example-robot-data's file with visuals,
   collisions, Gazebo and transmission blocks dropped (kinematics, inertias, limits and
   `<dynamics>` kept). Panda's two finger joints (the second a `<mimic>` of the first, which the
   engine rejects) become fixed: the committed panda is the 7-DoF arm with its hand rigid;
2. loads that very file with `pinocchio.buildModelFromUrdf` (a fixed base), so both sides
   read the same bytes, and dumps Pinocchio's model as `<name>.json` (`tree`): per joint its
   parent, kind and axis, placement, the merged body inertia, damping, friction and limits;
   per frame its parent joint and placement;
3. at `--states` seeded random states (q uniform within the position limits, v, a, tau
   standard normal) records every frame's placement `data.oMf`, its spatial velocity LOCAL and
   LOCAL_WORLD_ALIGNED (`getFrameVelocity`) and the SO(3) log of its rotation (`log3`),
   `M(q)` (crba, both triangles), RNEA and its derivatives (`computeRNEADerivatives`), the
   gravity torques (`computeGeneralizedGravity`), ABA and its derivatives
   (`computeABADerivatives`: `ddq_dq`, `ddq_dv`, `Minv`).

Matrices are row-major lists of rows; spatial vectors are (linear, angular), Pinocchio's order;
gravity is Pinocchio's default (0, 0, -9.81). The committed fixtures hold 20 states; the
ignored test `pinocchio_100_states` reads `--states 100 --out DIR` through
`COSTATE_PINOCCHIO_FIXTURES=DIR`. talos_left_arm is never written into the committed folder
(its URDF's header says CC BY-NC-ND 3.0): its URDF and JSON go only to an explicit `--out DIR`,
which the ignored talos tests read through `COSTATE_PINOCCHIO_FIXTURES=DIR`.
"""

import argparse
import json
import os
import re
import shutil
import xml.etree.ElementTree as ET

import glob
import subprocess
import sys
import zipfile

import numpy as np
import pinocchio as pin

ROBOTS = {
    "panda": "panda_description/urdf/panda.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "talos_left_arm": "talos_data/robots/talos_left_arm.urdf",
}
# not committed: talos_left_arm.urdf's own header says CC BY-NC-ND 3.0 (no derivatives), so its
# stripped copy and fixture go only to an explicit `--out DIR` (read by the ignored tests through
# COSTATE_PINOCCHIO_FIXTURES=DIR), never into the committed fixtures folder
NOT_COMMITTED = {"talos_left_arm"}
# a synthetic tree (not a chain): two branches off the second body, a third off the first,
# unaligned and negative axes, prismatic joints, fixed joints carrying mass into a movable
# body and into the base, a massless link passed through; written by this script
BRANCHED = """<?xml version="1.0"?>
<!-- branched: a synthetic kinematic tree written by peers/pinocchio_fixtures.py (public domain). -->
<robot name="branched">
  <link name="base"><inertial><mass value="3"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="a"><inertial><origin xyz="0.05 0.01 0.2" rpy="0.1 0.2 0.3"/><mass value="2.0"/><inertia ixx="0.05" ixy="0.001" ixz="0.002" iyy="0.04" iyz="0.003" izz="0.03"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.0 0.02 0.15"/><mass value="1.5"/><inertia ixx="0.02" ixy="0" ixz="0.001" iyy="0.025" iyz="0" izz="0.01"/></inertial></link>
  <link name="b_plate"><inertial><origin xyz="0.1 0 0" rpy="0 0.5 0"/><mass value="0.4"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/></inertial></link>
  <link name="c1"><inertial><origin xyz="0.1 0 0.05"/><mass value="0.8"/><inertia ixx="0.004" ixy="0.0002" ixz="0" iyy="0.006" iyz="0" izz="0.005"/></inertial></link>
  <link name="c2_hub"/>
  <link name="c2"><inertial><origin xyz="0 -0.08 0.02" rpy="-0.3 0 0.2"/><mass value="0.7"/><inertia ixx="0.003" ixy="0" ixz="0.0001" iyy="0.002" iyz="0" izz="0.004"/></inertial></link>
  <link name="d"><inertial><origin xyz="0.02 0.03 0.04"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0009"/></inertial></link>
  <link name="e"><inertial><origin xyz="0 0 0.1"/><mass value="0.9"/><inertia ixx="0.007" ixy="0" ixz="0" iyy="0.007" iyz="0" izz="0.002"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0 0.03"/><mass value="0.2"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial></link>
  <link name="mount"><inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="mount_joint" type="fixed"><origin xyz="0 0 -0.1"/><parent link="base"/><child link="mount"/></joint>
  <joint name="ja" type="revolute"><origin xyz="0 0 0.1" rpy="0 0 0.3"/><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="50" velocity="3"/><dynamics damping="0.1" friction="0.05"/></joint>
  <joint name="jb" type="revolute"><origin xyz="0.1 0 0.3" rpy="0.2 -0.1 0"/><parent link="a"/><child link="b"/><axis xyz="0 0.6 0.8"/><limit lower="-2" upper="2" effort="40" velocity="3"/></joint>
  <joint name="b_plate_joint" type="fixed"><origin xyz="0 0.05 0.2" rpy="0.3 0 0.1"/><parent link="b"/><child link="b_plate"/></joint>
  <joint name="jc1" type="revolute"><origin xyz="0 0.1 0.25"/><parent link="b"/><child link="c1"/><axis xyz="-1 0 0"/><limit lower="-1.5" upper="1.5" effort="20" velocity="4"/></joint>
  <joint name="c2_hub_joint" type="fixed"><origin xyz="0 -0.1 0.25" rpy="0 0.4 0"/><parent link="b"/><child link="c2_hub"/></joint>
  <joint name="jc2" type="prismatic"><origin xyz="0.02 0 0.05"/><parent link="c2_hub"/><child link="c2"/><axis xyz="0 0 1"/><limit lower="-0.1" upper="0.2" effort="100" velocity="0.5"/></joint>
  <joint name="jd" type="prismatic"><origin xyz="0.05 0.05 0" rpy="0.1 0.2 0.3"/><parent link="c1"/><child link="d"/><axis xyz="1 1 0"/><limit lower="-0.05" upper="0.05" effort="100" velocity="0.5"/></joint>
  <joint name="je" type="revolute"><origin xyz="-0.1 0 0.2"/><parent link="a"/><child link="e"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="30" velocity="3"/></joint>
  <joint name="tool_joint" type="fixed"><origin xyz="0 0 0.2" rpy="0 0 1.0"/><parent link="e"/><child link="tool"/></joint>
</robot>
"""
# a small tree for the DSL's robot tests (its expansion snapshot, the payload, the no_std build):
# a revolute joint with damping and friction, a prismatic joint with damping, unaligned
# placements and a fixed joint carrying the tool's mass and frame; written by this script
SLIDER = """<?xml version="1.0"?>
<!-- slider: a small synthetic tree written by peers/pinocchio_fixtures.py (public domain). -->
<robot name="slider">
  <link name="base"><inertial><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="arm"><inertial><origin xyz="0.2 0 0.05" rpy="0 0.1 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.03" iyz="0" izz="0.025"/></inertial></link>
  <link name="carriage"><inertial><origin xyz="0 0.02 -0.05"/><mass value="0.6"/><inertia ixx="0.004" ixy="0" ixz="0.0005" iyy="0.003" iyz="0" izz="0.002"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0 0.03"/><mass value="0.2"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/></inertial></link>
  <joint name="shoulder" type="revolute"><origin xyz="0 0 0.3"/><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="40" velocity="3"/><dynamics damping="0.05" friction="0.02"/></joint>
  <joint name="slide" type="prismatic"><origin xyz="0.4 0 0" rpy="0 0 0.2"/><parent link="arm"/><child link="carriage"/><axis xyz="1 0 0"/><limit lower="-0.1" upper="0.2" effort="80" velocity="0.5"/><dynamics damping="0.5"/></joint>
  <joint name="tool_joint" type="fixed"><origin xyz="0.05 0 -0.1" rpy="0.3 0 0.5"/><parent link="carriage"/><child link="tool"/></joint>
</robot>
"""
SYNTHETIC = {"branched": BRANCHED, "slider": SLIDER}
# robots added after the first fixtures draw their states from a generator of their own
# (SEED + k), so adding one never moves another's states
OWN_SEED = {"slider": 1}
# a payload (point mass, centre of mass in the frame's coordinates) at a named frame, for the
# DSL's `#[robot(.., payload = "frame")]`: Pinocchio's model with the body appended to the
# frame's parent joint (`appendBodyToJoint` at the frame's placement), `<name>_payload.json`,
# each with a generator of its own (SEED + k)
PAYLOADS = {
    "panda": ("panda_hand_tcp", 0.75, [0.01, -0.02, 0.05], 2),
    "slider": ("tool", 0.5, [0.02, -0.01, 0.04], 3),
}
# the mimic pair of panda's hand, made rigid (see the module docs)
MADE_FIXED = {"panda": {"panda_finger_joint1", "panda_finger_joint2"}}
SEED = 19


ERD = "example-robot-data==6.0.0"


def robots_dir():
    peers = os.path.expanduser(os.environ.get("COSTATE_PEERS", "~/.cache/costate-peers"))
    root = os.path.join(peers, "example-robot-data-6.0.0")
    robots = os.path.join(root, "cmeel.prefix", "share", "example-robot-data", "robots")
    if not os.path.isdir(robots):
        wheels = os.path.join(root, "wheel")
        pip = [sys.executable, "-m", "pip", "download", "--no-deps", "--only-binary=:all:"]
        subprocess.run(pip + [ERD, "-d", wheels], check=True)
        (wheel,) = glob.glob(os.path.join(wheels, "example_robot_data-6.0.0-*.whl"))
        with zipfile.ZipFile(wheel) as z:
            z.extractall(root)
        shutil.rmtree(wheels)
    return robots


def notices(src):
    """The source's comments before `<robot>` that state a copyright or licence, kept verbatim."""
    with open(src) as f:
        head = f.read().split("<robot", 1)[0]
    comments = re.findall(r"<!--.*?-->", head, flags=re.S)
    return [c for c in comments if re.search(r"copyright|licen[cs]e", c, flags=re.I)]


def stripped_urdf(name, src):
    root = ET.parse(src).getroot()
    for child in list(root):
        if child.tag not in ("link", "joint"):
            root.remove(child)
    for link in root.findall("link"):
        for sub in list(link):
            if sub.tag != "inertial":
                link.remove(sub)
    for joint in root.findall("joint"):
        if joint.get("name") in MADE_FIXED.get(name, ()):
            joint.set("type", "fixed")
            for sub in list(joint):
                if sub.tag not in ("origin", "parent", "child"):
                    joint.remove(sub)
        for sub in list(joint):
            if sub.tag not in ("origin", "parent", "child", "axis", "limit", "dynamics", "mimic"):
                joint.remove(sub)
    ET.indent(root, space="  ")
    header = (
        "<?xml version=\"1.0\"?>\n"
        f"<!-- {name}: example-robot-data 6.0.0 `{ROBOTS[name]}`, written by\n"
        "     peers/pinocchio_fixtures.py: meshes, collisions, Gazebo and transmissions removed"
        + ("; panda_finger_joint1/2 made fixed" if name in MADE_FIXED else "")
        + ".\n     Licence: see LICENSE.md next to this file. -->\n"
        + "".join(c + "\n" for c in notices(src))
    )
    return header + ET.tostring(root, encoding="unicode") + "\n"


def se3(m):
    return {"rotation": m.rotation.tolist(), "translation": m.translation.tolist()}


def joint_kind(jm):
    short = jm.shortname()
    table = {
        "JointModelRX": ("revolute", [1.0, 0.0, 0.0]),
        "JointModelRY": ("revolute", [0.0, 1.0, 0.0]),
        "JointModelRZ": ("revolute", [0.0, 0.0, 1.0]),
        "JointModelPX": ("prismatic", [1.0, 0.0, 0.0]),
        "JointModelPY": ("prismatic", [0.0, 1.0, 0.0]),
        "JointModelPZ": ("prismatic", [0.0, 0.0, 1.0]),
    }
    if short in table:
        return table[short]
    if short == "JointModelRevoluteUnaligned":
        return "revolute", jm.extract().axis.tolist()
    if short == "JointModelPrismaticUnaligned":
        return "prismatic", jm.extract().axis.tolist()
    raise SystemExit(f"joint model {short} has no counterpart in the engine")


def tree_of(model):
    joints = []
    for i in range(1, model.njoints):
        jm = model.joints[i]
        kind, axis = joint_kind(jm)
        inertia = model.inertias[i]
        k = jm.idx_v
        joints.append(
            {
                "name": model.names[i],
                "parent": model.parents[i] - 1,  # -1: the world
                "kind": kind,
                "axis": axis,
                "placement": se3(model.jointPlacements[i]),
                "mass": inertia.mass,
                "com": inertia.lever.tolist(),
                "inertia_com": inertia.inertia.tolist(),
                "damping": float(model.damping[k]),
                "friction": float(model.friction[k]),
                "lower": float(model.lowerPositionLimit[jm.idx_q]),
                "upper": float(model.upperPositionLimit[jm.idx_q]),
                "velocity": float(model.velocityLimit[k]),
                "effort": float(model.effortLimit[k]),
            }
        )
    frames = [
        {
            "name": f.name,
            "type": str(f.type).rsplit(".", 1)[-1],
            "parent": f.parentJoint - 1,
            "placement": se3(f.placement),
        }
        for f in model.frames
    ]
    return {"joints": joints, "frames": frames}


def sym(m):
    m = np.array(m)
    return np.triu(m) + np.triu(m, 1).T


def states_of(model, n, rng):
    data = model.createData()
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    out = []
    for _ in range(n):
        q = rng.uniform(lo, hi)
        v, a, tau = (rng.standard_normal(model.nv) for _ in range(3))
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        frames = []
        for fid in range(model.nframes):
            vel = pin.getFrameVelocity(model, data, fid, pin.LOCAL)
            aligned = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            frames.append(
                {
                    **se3(data.oMf[fid]),
                    "velocity": vel.vector.tolist(),
                    "velocity_world_aligned": aligned.vector.tolist(),
                    "log3": pin.log3(data.oMf[fid].rotation).tolist(),
                }
            )
        mass = sym(pin.crba(model, data, q))
        rnea = pin.rnea(model, data, q, v, a).copy()
        dtau_dq, dtau_dv, _ = pin.computeRNEADerivatives(model, data, q, v, a)
        dtau_dq, dtau_dv = np.array(dtau_dq), np.array(dtau_dv)
        gravity = pin.computeGeneralizedGravity(model, data, q).copy()
        aba = pin.aba(model, data, q, v, tau).copy()
        ddq_dq, ddq_dv, minv = pin.computeABADerivatives(model, data, q, v, tau)
        out.append(
            {
                "q": q.tolist(),
                "v": v.tolist(),
                "a": a.tolist(),
                "tau": tau.tolist(),
                "frames": frames,
                "mass": mass.tolist(),
                "rnea": rnea.tolist(),
                "rnea_dq": dtau_dq.tolist(),
                "rnea_dv": dtau_dv.tolist(),
                "gravity": gravity.tolist(),
                "aba": aba.tolist(),
                "aba_dq": np.array(ddq_dq).tolist(),
                "aba_dv": np.array(ddq_dv).tolist(),
                "minv": sym(minv).tolist(),
            }
        )
    return out


def payload_states(model, n, rng):
    """RNEA, M(q) and ABA at `n` seeded states (as `states_of` draws them)."""
    data = model.createData()
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    out = []
    for _ in range(n):
        q = rng.uniform(lo, hi)
        v, a, tau = (rng.standard_normal(model.nv) for _ in range(3))
        out.append(
            {
                "q": q.tolist(),
                "v": v.tolist(),
                "a": a.tolist(),
                "tau": tau.tolist(),
                "rnea": pin.rnea(model, data, q, v, a).tolist(),
                "mass": sym(pin.crba(model, data, q)).tolist(),
                "aba": pin.aba(model, data, q, v, tau).tolist(),
            }
        )
    return out


def payload_fixture(name, urdf, states):
    frame, mass, com, seed = PAYLOADS[name]
    model = pin.buildModelFromUrdf(urdf)
    f = model.frames[model.getFrameId(frame)]
    # a point mass: no rotational inertia about its own centre
    body = pin.Inertia(mass, np.array(com), np.zeros((3, 3)))
    model.appendBodyToJoint(f.parentJoint, body, f.placement)
    return {
        "robot": name,
        "pinocchio": pin.__version__,
        "frame": frame,
        "mass": mass,
        "com": com,
        "gravity": model.gravity.linear.tolist(),
        "states": payload_states(model, states, np.random.default_rng(SEED + seed)),
    }


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    default_out = os.path.join(here, "..", "codegen", "tests", "fixtures", "robots")
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--states", type=int, default=20)
    ap.add_argument("--out", default=default_out)
    ap.add_argument("--no-urdf", action="store_true", help="read the committed URDFs, write none")
    ap.add_argument("--only", nargs="+", help="write these robots' files alone")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rng = np.random.default_rng(SEED)
    for name, rel in [*ROBOTS.items(), *((n, None) for n in SYNTHETIC)]:
        if args.only and name not in args.only:
            continue
        local = name in NOT_COMMITTED
        if local and os.path.abspath(args.out) == os.path.abspath(default_out):
            print(f"{name}: not committed (licence); written only with --out DIR")
            continue
        urdf = os.path.join(args.out if local else default_out, f"{name}.urdf")
        if not args.no_urdf:
            with open(urdf, "w") as f:
                if rel is None:
                    f.write(SYNTHETIC[name])
                else:
                    f.write(stripped_urdf(name, os.path.join(robots_dir(), rel)))
        model = pin.buildModelFromUrdf(urdf)
        fixture = {
            "robot": name,
            "source": f"example-robot-data 6.0.0 {rel}" if rel else "pinocchio_fixtures.py",
            "pinocchio": pin.__version__,
            "gravity": model.gravity.linear.tolist(),
            "tree": tree_of(model),
            "states": states_of(
                model,
                args.states,
                np.random.default_rng(SEED + OWN_SEED[name]) if name in OWN_SEED else rng,
            ),
        }
        path = os.path.join(args.out, f"{name}.json")
        with open(path, "w") as f:
            json.dump(fixture, f, separators=(",", ":"))
        print(f"{name}: nq {model.nq}, {model.nframes} frames, {args.states} states -> {path}")
        if name in PAYLOADS:
            path = os.path.join(args.out, f"{name}_payload.json")
            with open(path, "w") as f:
                json.dump(payload_fixture(name, urdf, args.states), f, separators=(",", ":"))
            print(f"{name}: payload at {PAYLOADS[name][0]} -> {path}")


if __name__ == "__main__":
    main()
