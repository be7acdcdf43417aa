//! `Graph::lagrange` against closed forms nobody derived through it (the cart-pole of
//! `models::cartpole_ode`, written from the textbook equations), and its argument checks.

use costate_codegen::{Error, Graph, models};

/// The cart-pole's energies (cart at `p`, the pole's point mass at `(p + l sin theta, -l cos
/// theta)`), with the force on the cart, give `models::cartpole_ode`'s accelerations.
#[test]
fn the_cartpole_by_its_energies_is_the_closed_form() {
    let (mc, mp, l, g0, _) = models::CARTPOLE;
    let g = Graph::new();
    let x = g.symbols("x", 4);
    let u = g.symbols("u", 1);
    let (th, v, om) = (x[1], x[2], x[3]);
    let (vx, vy) = (v + l * th.cos() * om, l * th.sin() * om);
    let kinetic = 0.5 * mc * v * v + 0.5 * mp * (vx * vx + vy * vy);
    let potential = -mp * g0 * l * th.cos();
    let zero = g.constant(0.0);
    let eom = g
        .lagrange(&x[..2], &x[2..], kinetic, potential, &[u[0], zero])
        .unwrap();
    let closed = models::cartpole_ode(&x, &u);
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = |lo: f64, hi: f64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        lo + (hi - lo) * ((state >> 11) as f64 / (1u64 << 53) as f64)
    };
    for _ in 0..100 {
        let mut at: Vec<_> = x.iter().map(|&s| (s, uniform(-3.0, 3.0))).collect();
        at.push((u[0], uniform(-10.0, 10.0)));
        let ours = g.eval(&eom.accelerations, &at).unwrap();
        let want = g.eval(&closed[2..], &at).unwrap();
        for (a, b) in ours.iter().zip(&want) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
        }
        // M qdd + bias = Q, the equations the accelerations solve
        let mq = eom.mass.mul_vec(&eom.accelerations).unwrap();
        let residual: Vec<_> = (0..2).map(|i| mq[i] + eom.bias[i]).collect();
        let r = g.eval(&residual, &at).unwrap();
        assert!(
            (r[0] - at[4].1).abs() < 1e-10 && r[1].abs() < 1e-10,
            "{r:?}"
        );
    }
}

#[test]
fn lagrange_checks_its_arguments() {
    let g = Graph::new();
    let q = g.symbols("q", 2);
    let qd = g.symbols("qd", 2);
    let t = 0.5 * (qd[0] * qd[0] + qd[1] * qd[1]);
    let v = q[0].sin();
    assert!(matches!(
        g.lagrange(&q, &qd[..1], t, v, &q),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(matches!(
        g.lagrange(&q, &qd, t, v, &q[..1]),
        Err(Error::LengthMismatch { .. })
    ));
    let not_symbols = [q[0] + 1.0, q[1]];
    assert!(matches!(
        g.lagrange(&not_symbols, &qd, t, v, &q),
        Err(Error::NotASymbol { .. })
    ));
    assert!(matches!(
        g.depends_on(&[t], &[t]),
        Err(Error::NotASymbol { .. })
    ));
    assert!(g.depends_on(&[t], &qd).unwrap());
    assert!(!g.depends_on(&[v], &qd).unwrap());
}
