"""The same work in the tools a student would otherwise use: python-control and scipy.

Run by scripts/bench (which installs python-control 0.10.2, scipy and numpy from PyPI into
.tools/pyvenv). Usage: peers.py RECORD.csv OUT.json

Workloads, each timed as the best of a few repeats (seconds):
  closed_loop_10s   python-control input_output_response of the nonlinear cart (eq. 4.1, 4.2
                    with the DC motor of eq. 4.8 to 4.12; no switching effects) under
                    continuous PID on the angle plus PD on the position, 10 s at 10 ms outputs
  root_locus_1000   python-control root_locus_map of the PID angle loop, 1000 gains
  compare_20s       python-control forced_response of the linear model (eq. 4.15) to the
                    record's 20 s of control voltage
  fit_white_box_20s scipy least_squares of K_c, J and f of the same nonlinear model to the
                    record's k-step prediction (0.5 s restarts from smoothed states, batch RK4
                    at 3 steps a sample, vectorized over the segments in numpy)
"""

import json
import math
import sys
import time

import control as ct
import numpy as np
from scipy.optimize import least_squares

# Defaults of src/params.rs.
m_c = 0.45
m_p = math.pi * (0.005**2 - 0.004**2) * 2700.0 * 1.0
l = 0.5
g = 9.81
K_m = 6.57e-3
R_m = 2.25
G = 1.0 / 19.0
r_w = 0.13 / (2.0 * math.pi)
J0, f0, K_c0 = 1.3e-6, 1e-6, 8.0
kp, ki, kd, tau_d = 25.0, 5.0, 2.0, 0.02
kx, kxd = 1.5, 1.2


def cart_derivative(x, u, K_c, J, f):
    """x = (pos, vel, phi, phi_dot) (arrays of any shape in the last axis); u in V."""
    pos, vel, phi, phi_dot = x[..., 0], x[..., 1], x[..., 2], x[..., 3]
    s = G * r_w
    force = K_m * K_c * u / (R_m * s) - (K_m * K_m / (R_m * s * s) + f / (s * s)) * vel
    m_eff = m_c + J / (s * s)
    c, sn = np.cos(phi), np.sin(phi)
    # (m_eff + m_p) a + m_p l (c α - sn ω²) = F;  (4/3) m_p l² α + m_p l c a - m_p g l sn = 0
    a11, a12 = m_eff + m_p, m_p * l * c
    a21, a22 = m_p * l * c, 4.0 / 3.0 * m_p * l * l
    b1 = force + m_p * l * sn * phi_dot**2
    b2 = m_p * g * l * sn
    det = a11 * a22 - a12 * a21
    acc = (b1 * a22 - a12 * b2) / det
    alpha = (a11 * b2 - a21 * b1) / det
    return np.stack([vel, acc, phi_dot, alpha], axis=-1)


def best_of(repeats, work):
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - start)
    return best


def closed_loop():
    # States: cart (4), angle integral, filtered derivative state, filtered velocity.
    def update(t, x, u, params):
        phi, phi_dot = x[2], x[3]
        deriv = (phi - x[5]) / tau_d
        v = kp * phi + ki * x[4] + kd * deriv + kx * x[0] + kxd * x[1]
        v = max(-1.5, min(1.5, v))
        dx = cart_derivative(x[:4], v, K_c0, J0, f0)
        return np.concatenate([dx, [phi, deriv, 0.0]])

    sys_cl = ct.nlsys(update, None, states=7, inputs=0, outputs=7)
    t = np.arange(0.0, 10.0 + 1e-9, 0.01)
    x0 = [0.0, 0.0, 0.05, 0.0, 0.0, 0.05, 0.0]
    result = ct.input_output_response(sys_cl, t, 0, x0)
    return result


def root_locus():
    d = 4.0 * m_c + m_p
    damping = K_m * K_m / (R_m * G**2 * r_w**2)
    gain = K_m * K_c0 / (R_m * G * r_w)
    A = np.array([[0, 1, 0, 0], [0, -4 * damping / d, -3 * g * m_p / d, 0],
                  [0, 0, 0, 1], [0, 3 * damping / (l * d), 3 * g * (m_c + m_p) / (l * d), 0]])
    B = np.array([[0], [4 * gain / d], [0], [-3 * gain / (l * d)]])
    angle = ct.ss2tf(ct.ss(A, B, [[0, 0, 1, 0]], 0))
    s = ct.tf("s")
    pid = kp + ki / s + kd * s / (tau_d * s + 1)
    loop = -angle * pid
    gains = np.linspace(0.0, 3.0, 1000)
    ct.root_locus_map(loop, gains)
    return A, B


def load_record(path):
    facts, rows = {}, []
    with open(path) as handle:
        for line in handle:
            line = line.strip()
            if line.startswith("#"):
                key, _, value = line[1:].partition(":")
                facts[key.strip()] = value.strip()
            elif line and not line.startswith("t,"):
                rows.append([float(v) for v in line.split(",")[:4]])
    data = np.array(rows)
    return data[:, 0], data[:, 1], data[:, 2], data[:, 3]


def smoothed(y, k, half, ts):
    lo, hi = max(0, k - half), min(len(y), k + half + 1)
    tau = np.arange(lo, hi) - k
    coefficients = np.polyfit(tau, y[lo:hi], 2)
    return coefficients[2], coefficients[1] / ts


def k_step_residuals(theta, t, vc, x, phi, horizon=50, steps=3):
    K_c, J, f = np.exp(theta)
    ts = t[1] - t[0]
    starts = np.arange(0, len(t) - horizon, horizon)
    state = np.array([[*smoothed(x, k, 15, ts), *smoothed(phi, k, 5, ts)] for k in starts])
    predicted_x = np.empty((len(starts), horizon))
    predicted_phi = np.empty((len(starts), horizon))
    h = ts / steps
    for j in range(horizon):
        predicted_x[:, j], predicted_phi[:, j] = state[:, 0], state[:, 2]
        u = vc[starts + j]
        for _ in range(steps):
            k1 = cart_derivative(state, u, K_c, J, f)
            k2 = cart_derivative(state + 0.5 * h * k1, u, K_c, J, f)
            k3 = cart_derivative(state + 0.5 * h * k2, u, K_c, J, f)
            k4 = cart_derivative(state + h * k3, u, K_c, J, f)
            state = state + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    index = starts[:, None] + np.arange(horizon)[None, :]
    rx = (predicted_x - x[index]).ravel() / np.linalg.norm(x - x.mean())
    rphi = (predicted_phi - phi[index]).ravel() / np.linalg.norm(phi - phi.mean())
    return np.concatenate([rx, rphi])


def main():
    record, out = sys.argv[1], sys.argv[2]
    t, vc, x, phi = load_record(record)
    A, B = root_locus()
    sys_lin = ct.ss(A, B, [[1, 0, 0, 0], [0, 0, 1, 0]], np.zeros((2, 1)))
    theta0 = np.log([K_c0, J0, f0])
    # The bounds of Pendulab's fit (src/identify/fit.rs), in log p.
    bounds = (np.log([2.0, 2e-7, 1e-8]), np.log([30.0, 1e-5, 1e-4]))

    def fit_once():
        return least_squares(
            k_step_residuals, theta0, args=(t, vc, x, phi), method="trf", bounds=bounds
        )

    fit = fit_once()
    figures = {
        "closed_loop_10s": best_of(3, closed_loop),
        "root_locus_1000": best_of(5, root_locus),
        "compare_20s": best_of(5, lambda: ct.forced_response(sys_lin, t, vc)),
        "fit_white_box_20s": best_of(2, fit_once),
        "fit_white_box_cost": float(fit.cost),
        "fit_white_box_evaluations": int(fit.nfev),
        "fit_white_box_params": [float(v) for v in np.exp(fit.x)],
        "versions": {"control": ct.__version__, "numpy": np.__version__},
    }
    with open(out, "w") as handle:
        json.dump(figures, handle, indent=2)


if __name__ == "__main__":
    main()
