"""Reference figures from python-control for the Rust tests (tests/reference_python_control.rs).

Run from the repository root with python-control 0.10.2 (pip install control==0.10.2):

    target/release/pendulab linearize --set controller.mode=pid --json > tests/reference/plant_linearization.json
    python3 tests/reference/make_fixtures.py

It writes tests/reference/python_control.json. The Rust tests do not need Python: they read
the JSON. Two models are checked:

1. eq. 4.15 built here from the physical parameters (the defaults of src/params.rs), so that
   the Rust analytic model is checked against an independent computation;
2. the plant's own linearization (A, B from `pendulab linearize`), from which python-control
   computes transfer functions, poles, zeros, step responses and the root locus of the PID
   angle loop independently of the Rust code.

It also times python-control's root_locus_map for 1000 gains on the same loop, for
BENCHMARKS.md.
"""

import json
import math
import time

import control as ct
import numpy as np

# Defaults of src/params.rs.
m_c = 0.45
m_p = math.pi * (0.005**2 - 0.004**2) * 2700.0 * 1.0
l = 0.5
g = 9.81
K_m = 6.57e-3
K_b = K_m
K_c = 8.0
R_m = 2.25
G = 1.0 / 19.0
r_w = 0.13 / (2.0 * math.pi)
kp, ki, kd, tau_d = 25.0, 5.0, 2.0, 0.02

d = 4.0 * m_c + m_p
damping = K_m * K_b / (R_m * G**2 * r_w**2)
gain = K_m * K_c / (R_m * G * r_w)
A415 = np.array(
    [
        [0, 1, 0, 0],
        [0, -4 * damping / d, -3 * g * m_p / d, 0],
        [0, 0, 0, 1],
        [0, 3 * damping / (l * d), 3 * g * (m_c + m_p) / (l * d), 0],
    ]
)
B415 = np.array([[0], [4 * gain / d], [0], [-3 * gain / (l * d)]])


def pairs(values):
    return [[float(np.real(v)), float(np.imag(v))] for v in values]


def describe(A, B):
    C = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]])
    sys = ct.ss(A, B, C, np.zeros((2, 1)))
    position = ct.ss2tf(ct.ss(A, B, C[0:1], 0))
    angle = ct.ss2tf(ct.ss(A, B, C[1:2], 0))
    t = np.arange(0, 1.0 + 1e-9, 0.01)
    _, y_step = ct.step_response(sys, T=t)
    return {
        "A": A.tolist(),
        "B": B.tolist(),
        "poles": pairs(np.sort_complex(sys.poles())),
        "angle_tf": {"num": angle.num[0][0].tolist(), "den": angle.den[0][0].tolist()},
        "position_tf": {"num": position.num[0][0].tolist(), "den": position.den[0][0].tolist()},
        "angle_zeros": pairs(np.sort_complex(angle.zeros())),
        "step_time_secs": t.tolist(),
        "step_position_m": y_step[0, 0, :].tolist(),
        "step_angle_rad": y_step[1, 0, :].tolist(),
    }


with open("tests/reference/plant_linearization.json") as f:
    plant = json.load(f)
A_plant = np.array(plant["A"])
B_plant = np.array(plant["B"])

# The PID angle loop: u = C(s) φ with C = kp + ki/s + kd s/(τ s + 1); the loop broken at the
# plant input is L = -P_φ C, and root_locus_map gives the roots of den(L) + k num(L).
angle_plant = ct.ss2tf(ct.ss(A_plant, B_plant, np.array([[0, 0, 1.0, 0]]), 0))
s = ct.tf("s")
controller = kp + ki / s + kd * s / (tau_d * s + 1)
loop = -angle_plant * controller
gains = np.linspace(0.0, 3.0, 31)
locus = ct.root_locus_map(loop, gains)
roots = [pairs(np.sort_complex(locus.loci[k, :])) for k in range(len(gains))]

many = np.linspace(0.0, 3.0, 1000)
ct.root_locus_map(loop, many)
repeats = 20
start = time.perf_counter()
for _ in range(repeats):
    ct.root_locus_map(loop, many)
elapsed = (time.perf_counter() - start) / repeats

fixture = {
    "generator": "tests/reference/make_fixtures.py, python-control " + ct.__version__,
    "eq_4_15": describe(A415, B415),
    "plant": describe(A_plant, B_plant),
    "pid": {"kp": kp, "ki": ki, "kd": kd, "tau_d": tau_d},
    "rlocus_gains": gains.tolist(),
    "rlocus_roots": roots,
    "root_locus_map_1000_secs": elapsed,
}
with open("tests/reference/python_control.json", "w") as f:
    json.dump(fixture, f, indent=1)
print(f"root_locus_map, 1000 gains: {elapsed * 1e3:.2f} ms")
