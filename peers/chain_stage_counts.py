"""CasADi SX operation counts of the per-stage kernels of the planar N-link chain: the
continuous dynamics f(x, u), its Jacobian d f / d(x, u) (with f, as the stage-mode kernel
`rate_jacobians` returns both) and the Hessian of mu' f in (x, u), with CSE, counted as
`casadi_codegen.py` counts (instructions less inputs, outputs, constants, assignments).

The chain is built the way DESIGN.md's figures were: by its Lagrangian (point masses 1 at the
link ends, lengths 1, gravity 9.81 along -y, relative angles), M(q) = d2T/dqd2 and qdd by
CasADi's symbolic `solve`. Compared with the DSL's stage-mode kernels of the same chain
(`cargo test -p costate-model-dsl --release --lib -- --ignored --nocapture --exact
tests::chain_expansion_time`, COSTATE_CHAIN_LINKS=N) and the engine's chain by its Lagrangian
(`cargo run --release -p costate-codegen --example chain_counts`).

    ~/.cache/costate-peers/venv-casadi/bin/python peers/chain_stage_counts.py [N ...]
"""

import json
import sys

import casadi as ca

NOT_ARITHMETIC = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER, ca.OP_ASSIGN}


def arith_ops(f):
    return sum(f.instruction_id(k) not in NOT_ARITHMETIC for k in range(f.n_instructions()))


def chain_ode(n, m=1.0, length=1.0, g=9.81):
    q, qd, u = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("u", n)
    theta = ca.cumsum(q)
    px = ca.cumsum(length * ca.cos(theta))
    py = ca.cumsum(length * ca.sin(theta))
    vx = ca.jtimes(px, q, qd)
    vy = ca.jtimes(py, q, qd)
    kinetic = 0.5 * m * (ca.sumsqr(vx) + ca.sumsqr(vy))
    potential = m * g * ca.sum1(py)
    dt_dqd = ca.gradient(kinetic, qd)
    mass = ca.jacobian(dt_dqd, qd)
    rhs = u + ca.gradient(kinetic, q) - ca.gradient(potential, q) - ca.jtimes(dt_dqd, q, qd)
    qdd = ca.solve(mass, rhs)
    return ca.vertcat(q, qd), u, ca.vertcat(qd, qdd)


def counts(n):
    x, u, f = chain_ode(n)
    z = ca.vertcat(x, u)
    mu = ca.SX.sym("mu", 2 * n)
    opts = {"cse": True}
    rate = ca.Function("rate", [x, u], [f], opts)
    jac = ca.Function("rate_jacobians", [x, u], [f, ca.densify(ca.jacobian(f, z))], opts)
    hess = ca.Function(
        "rate_lambda_hessian", [x, u, mu], [ca.densify(ca.hessian(ca.dot(mu, f), z)[0])], opts
    )
    return {"rate": arith_ops(rate), "rate_jacobians": arith_ops(jac),
            "rate_lambda_hessian": arith_ops(hess)}


def main():
    ns = [int(a) for a in sys.argv[1:]] or [2, 3, 5, 7]
    result = {}
    for n in ns:
        result[n] = counts(n)
        print(f"N = {n}: CasADi SX {result[n]}")
    print("RESULT " + json.dumps(result))


if __name__ == "__main__":
    main()
