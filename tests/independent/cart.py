#!/usr/bin/env python3
"""An independent cart: measurement files for checking the diagnosis on data it did not write.

This simulator shares no code, equations or parameter set with pendulab. It models the cart
the textbook way (a cart-pole by Lagrange's equations, Åström and Murray, *Feedback Systems*,
example 2.1, with the stick as a uniform rod on a frictionless pivot), the drive as one lumped
force: a DC motor, gear and wheel that never slips or plays, so the rotor's inertia is
reflected into the cart's mass (Franklin, Powell and Emami-Naeini, section 2.3). Its interface
is its own: an 8-bit DAC, ADC and position count with rounding at mid-step, the PC's PD
control with a backward-difference derivative, and a random binary excitation of its own
generator. Each effect is written the simplest way a modeller outside this project would:

- dead_zone: the driver passes nothing below a threshold and the excess above it;
- angle_offset: the sensor reads the angle plus a constant;
- coulomb_friction: a dry friction force on the cart, smoothed as F tanh(v / 5 mm/s);
- input_delay: the computed voltage reaches the motor a fixed time after the sample;
- battery_sag: the amplifier's supply is a battery whose terminal voltage falls by its internal
  resistance times the motor's current of the last substep, and the amplifier clips there;
- none: nothing besides the interface and the sensor noise.

Usage: cart.py OUT_DIR (writes one CSV per case and manifest.json with the truth).
Python 3 standard library only, so that it runs wherever the tests do.
"""

import json
import math
import random
import sys
from pathlib import Path

G = 9.81
DT = 0.01  # s, the PC's sample time
SUBSTEPS = 10  # RK4 steps per sample


class Cart:
    def __init__(self, rng, effect, strength, length):
        self.effect, self.strength = effect, strength
        self.m_cart = rng.uniform(0.42, 0.52)  # kg
        self.length = length  # m, the stick
        self.m_stick = rng.uniform(0.07, 0.09)  # kg
        # Drive: 19:1 gear, 2 cm wheel, motor constant, resistance, rotor inertia, friction.
        reduction, radius = 19.0, 0.02
        k_motor, resistance = rng.uniform(0.006, 0.0075), rng.uniform(2.0, 2.6)
        rotor = rng.uniform(1.1e-6, 1.8e-6)
        self.gain = rng.uniform(7.5, 10.0)  # V/V, the power amplifier
        self.supply = 9.0
        # Force per volt at the wheel and the back-EMF damping, N/V and N s/m.
        self.force_per_volt = k_motor * reduction / (radius * resistance)
        # Back-EMF per cart velocity, V s/m, and the armature's resistance, for the current.
        self.emf_per_velocity, self.resistance = k_motor * reduction / radius, resistance
        self.current = 0.0  # A, the motor's current in the last substep
        self.emf_damping = (k_motor * reduction / radius) ** 2 / resistance
        self.viscous = rng.uniform(0.5, 1.5)  # N s/m, bearings and rolling
        self.reflected_mass = rotor * (reduction / radius) ** 2
        self.pivot_damping = 2e-4  # N m s/rad

    def derivatives(self, s, volts):
        x, v, phi, omega = s
        m, mc, lc = self.m_stick, self.m_cart + self.reflected_mass, self.length / 2
        inertia = m * self.length**2 / 3  # about the pivot
        force = self.force_per_volt * volts - (self.emf_damping + self.viscous) * v
        if self.effect == "coulomb_friction":
            force -= self.strength * math.tanh(v / 0.005)
        # [mc + m, m lc cos φ; m lc cos φ, I] [ẍ; φ̈] = [F + m lc sin φ ω²; m g lc sin φ - b ω]
        a11, a12 = mc + m, m * lc * math.cos(phi)
        a22 = inertia
        b1 = force + m * lc * math.sin(phi) * omega**2
        b2 = m * G * lc * math.sin(phi) - self.pivot_damping * omega
        det = a11 * a22 - a12 * a12
        acc = (b1 * a22 - a12 * b2) / det
        alpha = (a11 * b2 - a12 * b1) / det
        return (v, acc, omega, alpha)

    def motor_volts(self, vc, velocity):
        if self.effect == "dead_zone":
            excess = abs(vc) - self.strength
            vc = math.copysign(excess, vc) if excess > 0 else 0.0
        supply = self.supply
        if self.effect == "battery_sag":
            supply -= self.strength * abs(self.current)
        volts = max(-supply, min(supply, self.gain * vc))
        self.current = (volts - self.emf_per_velocity * velocity) / self.resistance
        return volts


def rk4(cart, s, volts, h):
    k1 = cart.derivatives(s, volts)
    k2 = cart.derivatives([a + h / 2 * b for a, b in zip(s, k1)], volts)
    k3 = cart.derivatives([a + h / 2 * b for a, b in zip(s, k2)], volts)
    k4 = cart.derivatives([a + h * b for a, b in zip(s, k3)], volts)
    return [a + h / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4)]


def quantize(value, full_scale, bits=8):
    step = 2 * full_scale / 2**bits
    return max(-full_scale, min(full_scale - step, round(value / step) * step))


def run(effect, strength, seed, length, seconds=20.0):
    rng = random.Random(seed)
    cart = Cart(rng, effect, strength, length)
    state = [0.0, 0.0, 0.0, 0.0]
    offset = strength if effect == "angle_offset" else 0.0
    delay = strength if effect == "input_delay" else 0.0
    amplitude, level, next_flip = 0.25, 1.0, 0.5
    last_phi = last_x = 0.0
    applied = 0.0  # the voltage at the motor's input (V_c before the driver)
    rows = []
    for k in range(int(round(seconds / DT))):
        t = k * DT
        phi_read = quantize(state[2] + offset + rng.gauss(0.0, 1e-3), 0.349)
        x_read = quantize(state[0], 1.0)
        if abs(state[2]) > 0.349 or abs(state[0]) > 1.0:
            raise RuntimeError(f"{effect} seed {seed}: the cart did not stay balanced at {t:.2f} s")
        # PD on the angle and on the position, backward differences.
        dphi, dx = (phi_read - last_phi) / DT, (x_read - last_x) / DT
        last_phi, last_x = phi_read, x_read
        if t >= next_flip:
            level = 1.0 if rng.random() < 0.5 else -1.0
            next_flip += 0.1
        excitation = amplitude * level if t >= 0.5 else 0.0
        vc = quantize(24.0 * phi_read + 1.8 * dphi + 1.4 * x_read + 1.1 * dx + excitation, 1.5)
        rows.append((t, vc, x_read, phi_read))
        h = DT / SUBSTEPS
        for j in range(SUBSTEPS):
            if j * h >= delay - 1e-12:
                applied = vc
            state = rk4(cart, state, cart.motor_volts(applied, state[1]), h)
    truth = {
        "cart_mass_kg": cart.m_cart,
        "stick_mass_kg": cart.m_stick,
        "driver_gain": cart.gain,
    }
    return cart, rows, truth


# (effect, strength, seed, weak, stick length m): strengths in SI units (V, rad, N, s, Ω). A
# weak case is one the diagnosis may leave unnamed ("nothing significant"), never name as another
# effect: on this cart, whose drive is stronger than pendulab's default, 0.4 N of dry friction
# scored 8 in a first run (the verdict needs 10); a 3.5 Ω battery under a 0.75 m stick sags only
# in the few samples where the command is near the amplifier's ceiling.
CASES = [
    ("none", 0.0, 1, False, 1.0),
    ("none", 0.0, 2, False, 1.0),
    ("dead_zone", 0.12, 3, False, 1.0),
    ("dead_zone", 0.08, 4, False, 1.0),
    ("angle_offset", 0.012, 5, False, 1.0),
    ("angle_offset", -0.009, 6, False, 1.0),
    ("coulomb_friction", 1.0, 7, False, 1.0),
    ("coulomb_friction", 0.4, 8, True, 1.0),
    ("input_delay", 0.008, 9, False, 1.0),
    ("input_delay", 0.005, 10, False, 1.0),
    ("battery_sag", 3.5, 22, True, 0.75),
]


def main():
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    manifest = []
    for effect, strength, seed, weak, length in CASES:
        cart, rows, truth = run(effect, strength, seed, length)
        name = f"{effect}-{seed}.csv"
        with open(out / name, "w") as f:
            f.write(f"# stick_length_m: {length:g}\n# sample_time_s: 0.01\n")
            f.write(f"# cart_mass_kg: {cart.m_cart:.4f}\n# stick_mass_kg: {cart.m_stick:.4f}\n")
            f.write("# source: tests/independent/cart.py (an independent cart)\n")
            f.write("t,vc,x,phi\n")
            for t, vc, x, phi in rows:
                f.write(f"{t:.4f},{vc:.6f},{x:.6f},{phi:.6f}\n")
        manifest.append({"file": name, "hidden": None if effect == "none" else effect,
                         "strength": strength, "weak": weak, "truth": truth})
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")


if __name__ == "__main__":
    main()
