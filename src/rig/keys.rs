//! The rig vocabulary: every key a rig file or a measurement's header may state, what its
//! value must be (text, a drive's name, or a number within a range with its unit), and the
//! nearest known key to a misspelt one.

/// What a key's value must be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KeyKind {
    /// Free text.
    Text,
    /// A number within `min..=max` (exclusive of `min` when `min_exclusive`), with its unit and
    /// what it is, for messages.
    Number {
        min: f64,
        min_exclusive: bool,
        max: f64,
        unit: &'static str,
        what: &'static str,
    },
    /// A drive's name ([`crate::params::DriveKind::id`]).
    Drive,
}

/// One key of the vocabulary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeySpec {
    pub key: &'static str,
    pub kind: KeyKind,
    pub meaning: &'static str,
}

const fn positive(max: f64, unit: &'static str, what: &'static str) -> KeyKind {
    KeyKind::Number {
        min: 0.0,
        min_exclusive: true,
        max,
        unit,
        what,
    }
}

const fn non_negative(max: f64, unit: &'static str, what: &'static str) -> KeyKind {
    KeyKind::Number {
        min: 0.0,
        min_exclusive: false,
        max,
        unit,
        what,
    }
}

const fn text(key: &'static str, meaning: &'static str) -> KeySpec {
    KeySpec {
        key,
        kind: KeyKind::Text,
        meaning,
    }
}

/// The keys whose uncertainty a gray-box fit takes as a range to estimate the fact in (the
/// facts that set the dynamics: masses, the pendulum, the motor and transmission,
/// `identify::free`). The others are the interface's (sample time, quanta, ranges, limits) or
/// an effect's, and a fit keeps them as stated: an uncertainty on one is warned of.
pub const ESTIMABLE_KEYS: &[&str] = &[
    "cart_mass_kg",
    "stick_mass_kg",
    "stick_length_m",
    "stick_com_m",
    "stick_inertia_com_kg_m2",
    "motor_resistance_ohm",
    "motor_torque_constant_nm_per_a",
    "motor_back_emf_v_s_per_rad",
    "motor_inertia_kg_m2",
    "motor_inductance_h",
    "gear_ratio",
    "wheel_radius_m",
    "driver_gain",
];

/// The vocabulary. The ranges are those of any cart a lab could build (a 50 ms loop is the
/// slowest that balances a 1 m stick, section 2.5; 0.5 ms the fastest real-time loop of the lab
/// systems we know), wide enough not to refuse a real rig and narrow enough to catch a unit
/// slip (a time in ms, a mass in g).
pub const KEYS: &[KeySpec] = &[
    text("rig", "the rig's name"),
    text("source", "where the rig or the data came from"),
    text("note", "anything worth knowing"),
    text("units", "the units of the file's columns, as written"),
    KeySpec {
        key: "sample_time_s",
        kind: KeyKind::Number {
            min: 0.0005,
            min_exclusive: false,
            max: 0.05,
            unit: "s",
            what: "sample time of a balancing loop",
        },
        meaning: "sampling and control period",
    },
    KeySpec {
        key: "stick_length_m",
        kind: KeyKind::Number {
            min: 0.05,
            min_exclusive: false,
            max: 3.0,
            unit: "m",
            what: "stick length for a cart",
        },
        meaning: "the pendulum's full length; a uniform rod where mass and inertia are not given",
    },
    KeySpec {
        key: "stick_mass_kg",
        kind: positive(50.0, "kg", "pendulum mass"),
        meaning: "the pendulum's mass",
    },
    KeySpec {
        key: "stick_com_m",
        kind: positive(3.0, "m", "distance to a centre of mass"),
        meaning: "pivot to the pendulum's centre of mass",
    },
    KeySpec {
        key: "stick_inertia_com_kg_m2",
        kind: non_negative(10.0, "kg m^2", "pendulum inertia"),
        meaning: "the pendulum's inertia about its centre of mass",
    },
    KeySpec {
        key: "cart_mass_kg",
        kind: positive(100.0, "kg", "cart mass"),
        meaning: "the moving mass without the pendulum",
    },
    KeySpec {
        key: "drive",
        kind: KeyKind::Drive,
        meaning: "worm_tyre (the thesis: worm wheel, tyres on the floor) or gear (gearbox and pinion on a rack, or a belt)",
    },
    KeySpec {
        key: "motor_resistance_ohm",
        kind: positive(1000.0, "ohm", "armature resistance"),
        meaning: "the motor's armature resistance",
    },
    KeySpec {
        key: "motor_torque_constant_nm_per_a",
        kind: positive(10.0, "N m/A", "torque constant"),
        meaning: "the motor's torque per ampere",
    },
    KeySpec {
        key: "motor_back_emf_v_s_per_rad",
        kind: positive(10.0, "V s/rad", "back-EMF constant"),
        meaning: "the motor's back-EMF per rad/s (the torque constant when not given)",
    },
    KeySpec {
        key: "motor_inductance_h",
        kind: non_negative(1.0, "H", "armature inductance"),
        meaning: "the motor's armature inductance (0 or not given: neglected, as the thesis's eq. 4.12 does)",
    },
    KeySpec {
        key: "motor_inertia_kg_m2",
        kind: positive(1.0, "kg m^2", "rotor inertia"),
        meaning: "the rotor's inertia",
    },
    KeySpec {
        key: "gear_ratio",
        kind: KeyKind::Number {
            min: 1.0,
            min_exclusive: false,
            max: 10_000.0,
            unit: "",
            what: "gear ratio (motor turns per wheel turn, at least 1)",
        },
        meaning: "motor revolutions per wheel (or pinion) revolution",
    },
    KeySpec {
        key: "wheel_radius_m",
        kind: positive(1.0, "m", "wheel or pinion radius"),
        meaning: "the driven wheel's (or the pinion's pitch) radius",
    },
    KeySpec {
        key: "driver_gain",
        kind: positive(1000.0, "V/V", "driver gain"),
        meaning: "volts at the motor per volt of vc",
    },
    KeySpec {
        key: "supply_voltage_v",
        kind: positive(1000.0, "V", "supply voltage"),
        meaning: "the driver's output saturates at ± this",
    },
    KeySpec {
        key: "computation_delay_samples",
        // At most `params::MAX_COMPUTATION_DELAY_SAMPLES`.
        kind: non_negative(10.0, "samples", "computation delay"),
        meaning: "whole samples between reading the sensors and writing the command (MACS: 1)",
    },
    KeySpec {
        key: "control_limit_v",
        kind: positive(1000.0, "V", "command limit"),
        meaning: "the command vc saturates at ± this",
    },
    KeySpec {
        key: "control_step_v",
        kind: non_negative(100.0, "V", "command step"),
        meaning: "the DAC's step (0: none)",
    },
    KeySpec {
        key: "position_step_m",
        kind: non_negative(1.0, "m", "position step"),
        meaning: "the position sensor's step, an encoder's count (0: none)",
    },
    KeySpec {
        key: "angle_step_rad",
        kind: non_negative(1.0, "rad", "angle step"),
        meaning: "the angle sensor's step (0: none)",
    },
    KeySpec {
        key: "angle_noise_std_rad",
        kind: non_negative(1.0, "rad", "angle noise"),
        meaning: "the angle sensor's white noise, standard deviation (0: none, an encoder)",
    },
    KeySpec {
        key: "position_range_m",
        kind: positive(100.0, "m", "position range"),
        meaning: "the position sensor's range ±; data outside it are refused",
    },
    KeySpec {
        key: "angle_range_rad",
        kind: positive(10_000.0, "rad", "angle range"),
        meaning: "the angle sensor's range ±; data outside it are refused",
    },
    KeySpec {
        key: "input_delay_s",
        kind: non_negative(0.5, "s", "input delay"),
        meaning: "delay between the sample and the voltage reaching the motor",
    },
];

/// The vocabulary's entry for `key`.
pub fn key_spec(key: &str) -> Option<&'static KeySpec> {
    KEYS.iter().find(|spec| spec.key == key)
}

/// The known key nearest to `key` in spelling (Jaro-Winkler similarity), for a warning.
pub fn nearest_key(key: &str) -> &'static str {
    KEYS.iter()
        .map(|spec| (strsim::jaro_winkler(key, spec.key), spec.key))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map_or("rig", |(_, known)| known)
}
