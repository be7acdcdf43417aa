"""Crocoddyl 3.2.1's SolverFDDP on its own arm benchmark (`benchmark/factory/arm.hpp` of its
repository), the Crocoddyl side of scripts/compare_crocoddyl_arm.py: iterations, cost, solve
time and time per iteration, single-threaded.

    <venv-crocoddyl>/bin/python peers/crocoddyl_arm_bench.py --out DIR [--quick] [--urdf PATH]

The problem, as costate's `talos_arm` example has it (examples/src/models/talos_arm.rs):
talos_left_arm of example-robot-data 6.0.0 as `peers/talos_arm_urdf.py` writes it (default
`examples/robots/talos_left_arm.urdf`; its `<dynamics>` dropped, which Pinocchio's ABA ignores
anyway), a fixed base, `StateMultibody`, `ActuationModelFull`, `DifferentialActionModelFree
FwdDynamics`, `IntegratedActionModelEuler` with dt = 1e-2, T = 100. Costs, each a
`CostModelResidual` with the default `ActivationModelQuad` (0.5 |r|^2): running `gripperPose`
(`ResidualModelFramePlacement` of `gripper_left_joint` to SE3(identity, (0, 0, 0.4))) weight 1,
`xReg` (`ResidualModelState`, reference `state.zero()`) 1e-1, `uReg` (`ResidualModelControl`,
reference 0) 1e-1; terminal `gripperPose` 1e3 (a terminal model of its own, dt = 0: the C++
factory passes the running model to its terminal `IntegratedActionModelEuler`, leaving its
terminal cost model unused, which its Python benchmark and the issue's statement do not).
Start: x0 = (the SRDF's `half_sitting`, v = 0) (`arm_up`, the benchmark's, is not in example-robot-
data 6.0.0's talos.srdf), xs = [x0] * (T + 1), us = the quasi-static controls at x0, not
feasible, maxiter 200, init_reg 0.1 (the benchmark's), nthreads 1, th_stop 1e-9 (the default).

iters = the iterations Crocoddyl runs (a callback's count; on convergence solver.iter + 1).
per_iter_us = median solve / iters; bench_io.bench times the solves for about 3 s (at least 5).
Writes DIR/crocoddyl_arm.json; the PEER line's figures are {"talos_arm": {"fddp": {iters, cost,
solve_us, per_iter_us, converged, final_placement_error}}}.
"""

import argparse
import os
import sys
from pathlib import Path

import bench_io

import crocoddyl  # noqa: E402  (after bench_io: single-threaded BLAS)
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

HERE = Path(__file__).resolve().parent
HALF_SITTING = np.array([0.173046, -0.0002, -0.525366, 0.0, 0.0, 0.1, 0.0])
HORIZON, DT = 100, 1e-2


class IterationCounter(crocoddyl.CallbackAbstract):
    """Crocoddyl calls it once per iteration it runs, the converging one included."""

    def __init__(self):
        crocoddyl.CallbackAbstract.__init__(self)
        self.calls = 0

    def __call__(self, solver):
        self.calls += 1


def problem(urdf):
    model = pin.buildModelFromUrdf(str(urdf))
    state = crocoddyl.StateMultibody(model)
    actuation = crocoddyl.ActuationModelFull(state)
    target = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.4]))
    frame = model.getFrameId("gripper_left_joint")
    placement = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelFramePlacement(state, frame, target))
    x_reg = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelState(state))
    u_reg = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelControl(state))
    running_costs = crocoddyl.CostModelSum(state)
    running_costs.addCost("gripperPose", placement, 1.0)
    running_costs.addCost("xReg", x_reg, 1e-1)
    running_costs.addCost("uReg", u_reg, 1e-1)
    terminal_costs = crocoddyl.CostModelSum(state)
    terminal_costs.addCost("gripperPose", placement, 1e3)
    running = crocoddyl.IntegratedActionModelEuler(
        crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, running_costs), DT)
    terminal = crocoddyl.IntegratedActionModelEuler(
        crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, terminal_costs), 0.0)
    x0 = np.concatenate([HALF_SITTING, np.zeros(model.nv)])
    p = crocoddyl.ShootingProblem(x0, [running] * HORIZON, terminal)
    p.nthreads = 1
    us0 = [m.quasiStatic(d, x0) for m, d in zip(p.runningModels, p.runningDatas)]
    return p, x0, us0, model, frame, target


def main():
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--urdf", type=Path, default=HERE.parent / "examples" / "robots" / "talos_left_arm.urdf")
    args = ap.parse_args()
    sys.argv = [sys.argv[0], "--out", str(args.out)] + (["--quick"] if args.quick else [])
    bench_io.parse_args(__doc__)
    if not args.urdf.is_file():
        sys.exit(f"no {args.urdf}: run peers/talos_arm_urdf.py first")
    p, x0, us0, model, frame, target = problem(args.urdf)
    solver = crocoddyl.SolverFDDP(p)
    xs0, us0v = type(solver.xs)(), type(solver.us)()
    for _ in range(HORIZON + 1):
        xs0.append(x0.copy())
    for u in us0:
        us0v.append(np.asarray(u, dtype=float))
    counter = IterationCounter()
    solver.setCallbacks([counter])
    converged = solver.solve(xs0, us0v, 200, False, 0.1)
    solver.setCallbacks([])
    cost, iters = float(solver.cost), counter.calls
    xs = [np.array(x) for x in solver.xs]
    data = model.createData()
    pin.framesForwardKinematics(model, data, xs[-1][: model.nq])
    err = pin.log6(target.actInv(data.oMf[frame])).vector
    solve_us = bench_io.bench(lambda: solver.solve(xs0, us0v, 200, False, 0.1), target_s=3.0, min_reps=5,
                              max_reps=200, warmup=1)
    if abs(solver.cost - cost) > 1e-12 * abs(cost):
        sys.exit("a timed solve did not repeat the counted one")
    figures = {"talos_arm": {"fddp": {
        "iters": iters, "cost": cost, "converged": bool(converged), "solve_us": solve_us,
        "per_iter_us": solve_us / iters, "position_error": float(np.linalg.norm(data.oMf[frame].translation - target.translation)),
        "final_placement_error": err.tolist(), "final_state": xs[-1].tolist(),
        "threads": int(p.nthreads), "omp_num_threads": os.environ.get("OMP_NUM_THREADS")}}}
    f = figures["talos_arm"]["fddp"]
    print(f"[talos_arm] FDDP: {iters} iterations, converged {converged}, cost {cost!r}, solve {solve_us:.0f} us, "
          f"{f['per_iter_us']:.1f} us per iteration", flush=True)
    bench_io.write_json(args.out / "crocoddyl_arm.json", {"crocoddyl": crocoddyl.__version__, "figures": figures})
    bench_io.peer_line("crocoddyl_arm", figures)


if __name__ == "__main__":
    main()
