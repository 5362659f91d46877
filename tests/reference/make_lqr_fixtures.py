"""LQR gains from scipy's DARE solver for the Rust tests (tests/thesis_numbers.rs).

Run from the repository root with scipy (pip install scipy; made with scipy 1.17.1, numpy
2.4.6):

    target/release/pendulab linearize --set controller.mode=pid --json > tests/reference/plant_linearization.json
    python3 tests/reference/make_lqr_fixtures.py

It reads the plant's continuous linearization (A, B of `pendulab linearize`), samples it with
a zero-order hold at T_s = 10 ms (scipy.signal.cont2discrete), solves the discrete algebraic
Riccati equation with scipy.linalg.solve_discrete_are for three sets of weights, and writes
K = (R + B' P B)^-1 B' P A to tests/reference/lqr_scipy.json. The Rust code iterates the
Riccati difference equation instead (src/control/lqr.rs); scipy solves the DARE by its
generalized Schur decomposition, an independent route.
"""

import json

import numpy as np
from scipy.linalg import solve_discrete_are
from scipy.signal import cont2discrete

SAMPLE_TIME_SECS = 0.01

# (position 1/m^2, velocity s^2/m^2, angle 1/rad^2, angular velocity s^2/rad^2, voltage 1/V^2):
# the defaults of src/control/lqr.rs first, then a cheaper and a dearer design.
WEIGHTS = [
    (5.0, 0.0, 400.0, 0.0, 5.0),
    (1.0, 0.0, 100.0, 0.0, 1.0),
    (20.0, 1.0, 1000.0, 10.0, 0.5),
]

with open("tests/reference/plant_linearization.json") as f:
    plant = json.load(f)
A = np.array(plant["A"])
B = np.array(plant["B"])
Ad, Bd, _, _, _ = cont2discrete((A, B, np.eye(4), np.zeros((4, 1))), SAMPLE_TIME_SECS, "zoh")

cases = []
for q_x, q_v, q_phi, q_omega, r in WEIGHTS:
    Q = np.diag([q_x, q_v, q_phi, q_omega])
    R = np.array([[r]])
    P = solve_discrete_are(Ad, Bd, Q, R)
    K = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    closed = np.linalg.eigvals(Ad - Bd @ K)
    cases.append(
        {
            "weights": {
                "position_weight_per_m2": q_x,
                "velocity_weight": q_v,
                "angle_weight_per_rad2": q_phi,
                "angular_velocity_weight": q_omega,
                "voltage_weight_per_v2": r,
            },
            "gain": K[0].tolist(),
            "closed_loop_pole_magnitudes": sorted(float(abs(z)) for z in closed),
        }
    )

with open("tests/reference/lqr_scipy.json", "w") as f:
    json.dump(
        {"sample_time_secs": SAMPLE_TIME_SECS, "Ad": Ad.tolist(), "Bd": Bd.tolist(), "cases": cases},
        f,
        indent=1,
    )
    f.write("\n")
