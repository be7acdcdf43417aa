"""The cart-pole of examples/src/models/cartpole.rs and its swing-up task, in CasADi, for the
peer side of every cart-pole comparison (scripts/compare_cartpole_ipopt.py,
peers/cartpole_track_ipopt.py): mc = 1, mp = 0.3, l = 0.5, g = 9.81, theta = 0 hanging down;
one classical RK4 step of dt = 0.05 with the force held, T = 80; running cost 0.5 r u^2
(r = 0.01), terminal cost 0.5 sum qf_i (x_i - target_i)^2."""

import casadi as ca
import numpy as np

MC, MP, L, G = 1.0, 0.3, 0.5, 9.81
DT, T = 0.05, 80
TARGET = np.array([0.0, np.pi, 0.0, 0.0])
QF = np.array([1000.0, 1000.0, 100.0, 100.0])
R = 0.01


def ode(x, u):
    s, c = ca.sin(x[1]), ca.cos(x[1])
    den = MC + MP * s**2
    pdd = (u + MP * s * (L * x[3] ** 2 + G * c)) / den
    thdd = (-u * c - MP * L * x[3] ** 2 * c * s - (MC + MP) * G * s) / (L * den)
    return ca.vertcat(x[2], x[3], pdd, thdd)


def rk4(x, u):
    k1 = ode(x, u)
    k2 = ode(x + DT / 2 * k1, u)
    k3 = ode(x + DT / 2 * k2, u)
    k4 = ode(x + DT * k3, u)
    return x + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
