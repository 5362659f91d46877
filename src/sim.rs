//! The closed loop at T_s: the plant integrated between samples, the sensors and the 8-bit
//! interface, the controller, the excitation and the output delay; commands to change it live.
//!
//! Deterministic for a seed: noise and excitation come from ChaCha8 streams (the same numbers
//! natively and in wasm), and no clock is read.

use std::collections::VecDeque;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::control::{ControlError, Controller, ControllerMode, LoopContext};
use crate::error::ParamError;
use crate::excitation::ExcitationKind;
use crate::interface;
use crate::linear::linearize;
use crate::params::Params;
use crate::plant::{Mesh, Plant, PlantError, PlantState};

/// How a run stands.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Status {
    /// Still balancing.
    Balanced,
    /// The stick tilted beyond the fall angle.
    Fell { time_secs: f64 },
    /// The cart left the ±1 m track (the cable length).
    LeftTrack { time_secs: f64 },
    /// The integration failed (non-finite state or singular contacts).
    Diverged { time_secs: f64, reason: String },
}

impl Status {
    pub fn is_running(&self) -> bool {
        matches!(self, Status::Balanced)
    }

    /// When the run ended, s.
    pub fn ended_at_secs(&self) -> Option<f64> {
        match self {
            Status::Balanced => None,
            Status::Fell { time_secs }
            | Status::LeftTrack { time_secs }
            | Status::Diverged { time_secs, .. } => Some(*time_secs),
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Status::Balanced => write!(f, "balanced"),
            Status::Fell { time_secs } => write!(f, "fell at {time_secs:.2} s"),
            Status::LeftTrack { time_secs } => write!(f, "left the track at {time_secs:.2} s"),
            Status::Diverged { time_secs, reason } => {
                write!(f, "diverged at {time_secs:.2} s: {reason}")
            }
        }
    }
}

/// A change a user (or a test) asks of a running simulation.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Kick the stick: add this angular velocity, rad/s.
    Nudge { angular_velocity_rad_per_s: f64 },
    /// Apply new parameters live, keeping the state.
    SetParams(Box<Params>),
    /// Start again from the initial condition with the same seed.
    Reset,
    /// Add a pulse of `amplitude_v` to the control voltage for `duration_secs`, from now.
    Pulse {
        amplitude_v: f64,
        duration_secs: f64,
    },
}

/// Why a command or a simulation could not be set up.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error(transparent)]
    Control(#[from] ControlError),
    #[error("LQR design failed: the linearized model could not be formed ({0})")]
    LinearModel(#[from] PlantError),
    #[error("the nudge must be a finite angular velocity, got {0} rad/s")]
    BadNudge(f64),
    #[error("the pulse must have a finite amplitude and a non-negative finite duration")]
    BadPulse,
}

/// What the controller is told of its loop: T_s, the DAC's range and, in LQR mode, the rigid
/// plant linearized around upright ([`linearize`]) and sampled at T_s.
fn loop_context(params: &Params) -> Result<LoopContext, SimError> {
    let sample_time_secs = params.interface.sample_time_secs;
    let sampled_model = match params.controller.mode {
        ControllerMode::Lqr => Some(linearize(params)?.discretize(sample_time_secs)),
        _ => None,
    };
    Ok(LoopContext {
        sample_time_secs,
        control_range_v: params.interface.control_range_v,
        sampled_model,
    })
}

/// One sample of a run: what the computer saw and sent at `time_secs`, the true state then,
/// and what happened in the drive during the following sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// t, s.
    pub time_secs: f64,
    /// V_c the DAC wrote at this tick and holds over the sample, V: the output computed
    /// `interface.computation_delay_samples` ticks earlier, as a logger at the interface
    /// records it.
    pub control_v: f64,
    /// Measured position (encoder, interface), m.
    pub measured_position_m: f64,
    /// Measured angle (sensor, interface), rad.
    pub measured_angle_rad: f64,
    /// True cart position, m.
    pub position_m: f64,
    /// True cart velocity, m/s.
    pub velocity_m_per_s: f64,
    /// True stick angle, rad.
    pub angle_rad: f64,
    /// True stick angular velocity, rad/s.
    pub angular_velocity_rad_per_s: f64,
    /// Travel of the wheel surface, m.
    pub wheel_travel_m: f64,
    /// Motor current at the end of the sample, A.
    pub motor_current_a: f64,
    /// Largest worm-mesh force on the wheel during the sample, N.
    pub peak_mesh_force_n: f64,
    /// Tire traction on the cart at the end of the sample, N.
    pub traction_force_n: f64,
    /// The angle the controller balanced around, rad.
    pub angle_zero_rad: f64,
    /// The tires were slipping at the end of the sample.
    pub tire_slipping: bool,
    /// The worm was inside its play (backlash) at the end of the sample.
    pub mesh_free: bool,
    /// The self-locking worm was locked at the end of the sample.
    pub worm_locked: bool,
}

/// How an output delay of `delay_secs` falls on the sample grid: the plant sees the output of
/// `whole + 1` samples ago for the first `early_secs` of a sample (integrated in `early_steps`
/// of the sample's RK4 steps) and the output of `whole` samples ago for the rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelaySplit {
    pub whole: usize,
    pub early_secs: f64,
    pub early_steps: u32,
}

impl DelaySplit {
    /// The split of `delay_secs` (≥ 0) for sample time `ts` and `steps` RK4 steps a sample.
    pub fn new(delay_secs: f64, ts: f64, steps: u32) -> Self {
        let whole = (delay_secs.max(0.0) / ts).floor() as usize;
        let early_secs = delay_secs.max(0.0) - whole as f64 * ts;
        let early_steps = if early_secs > 1e-12 * ts {
            ((f64::from(steps) * early_secs / ts).round() as u32).clamp(1, steps.max(2) - 1)
        } else {
            0
        };
        Self {
            whole,
            early_secs: if early_steps > 0 { early_secs } else { 0.0 },
            early_steps,
        }
    }
}

/// A closed-loop simulation.
#[derive(Clone, Debug)]
pub struct Simulation {
    params: Params,
    seed: u64,
    plant: Plant,
    state: PlantState,
    controller: Controller,
    noise_rng: ChaCha8Rng,
    excitation_rng: ChaCha8Rng,
    sample_index: u64,
    status: Status,
    /// Outputs computed but not yet written, oldest first: the computation delay.
    computed_v: VecDeque<f64>,
    /// Past DAC outputs, newest last, for the output delay.
    sent_v: VecDeque<f64>,
    random_level_v: f64,
    next_random_switch_secs: f64,
    manual_pulse: Option<(f64, f64)>,
}

impl Simulation {
    /// A simulation at its initial condition. Fails on impossible parameters.
    pub fn new(params: Params, seed: u64) -> Result<Self, SimError> {
        params.validate()?;
        let plant = Plant::new(&params);
        let state = plant.initial_state(params.initial.position_m, params.initial.angle_rad);
        let controller = Controller::new(&params.controller, &loop_context(&params)?)?;
        let mut excitation_rng = ChaCha8Rng::seed_from_u64(seed);
        excitation_rng.set_stream(1);
        Ok(Self {
            seed,
            plant,
            state,
            controller,
            noise_rng: ChaCha8Rng::seed_from_u64(seed),
            excitation_rng,
            sample_index: 0,
            status: Status::Balanced,
            computed_v: VecDeque::new(),
            sent_v: VecDeque::new(),
            random_level_v: 0.0,
            next_random_switch_secs: f64::NEG_INFINITY,
            manual_pulse: None,
            params,
        })
    }

    /// A simulation from `state` (a measured run's first state, say) instead of the
    /// parameters' initial condition, with the controller's velocity estimates primed to the
    /// state's velocities as a program that had been running would hold them. Fails on
    /// impossible parameters or a state that is not finite.
    pub fn from_state(params: Params, seed: u64, state: PlantState) -> Result<Self, SimError> {
        let mut simulation = Self::new(params, seed)?;
        let values = [
            state.cart_position_m,
            state.cart_velocity_m_per_s,
            state.angle_rad,
            state.angular_velocity_rad_per_s,
            state.wheel_travel_m,
            state.wheel_velocity_m_per_s,
            state.motor_velocity_m_per_s,
            state.motor_current_a,
        ];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(SimError::Param(ParamError::Invalid(
                "the start state must be finite".into(),
            )));
        }
        let mut state = state;
        simulation.plant.reconcile(&mut state);
        simulation.controller.prime(
            state.cart_velocity_m_per_s,
            state.angular_velocity_rad_per_s,
        );
        simulation.state = state;
        Ok(simulation)
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    pub fn state(&self) -> &PlantState {
        &self.state
    }

    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    pub fn status(&self) -> &Status {
        &self.status
    }

    /// Simulated time, s.
    pub fn time_secs(&self) -> f64 {
        self.sample_index as f64 * self.params.interface.sample_time_secs
    }

    /// Applies a command. On error nothing changes.
    pub fn apply(&mut self, command: Command) -> Result<(), SimError> {
        match command {
            Command::Nudge {
                angular_velocity_rad_per_s,
            } => {
                if !angular_velocity_rad_per_s.is_finite() {
                    return Err(SimError::BadNudge(angular_velocity_rad_per_s));
                }
                self.plant
                    .nudge(&mut self.state, angular_velocity_rad_per_s);
            }
            Command::SetParams(params) => {
                params.validate()?;
                let mut controller = self.controller.clone();
                controller.retune(&params.controller, &loop_context(&params)?)?;
                let plant = Plant::new(&params);
                plant.reconcile(&mut self.state);
                self.controller = controller;
                self.plant = plant;
                self.params = *params;
            }
            Command::Reset => {
                *self = Simulation::new(self.params.clone(), self.seed)?;
            }
            Command::Pulse {
                amplitude_v,
                duration_secs,
            } => {
                if !amplitude_v.is_finite() || !duration_secs.is_finite() || duration_secs < 0.0 {
                    return Err(SimError::BadPulse);
                }
                self.manual_pulse = Some((amplitude_v, self.time_secs() + duration_secs));
            }
        }
        Ok(())
    }

    fn excitation_v(&mut self, time_secs: f64) -> f64 {
        let mut total_v = 0.0;
        if let Some((amplitude_v, until_secs)) = self.manual_pulse {
            if time_secs < until_secs {
                total_v += amplitude_v;
            } else {
                self.manual_pulse = None;
            }
        }
        let excitation = &self.params.excitation;
        if excitation.is_active(time_secs) {
            total_v += match excitation.kind {
                ExcitationKind::None => 0.0,
                ExcitationKind::Pulse => excitation.amplitude_v,
                ExcitationKind::RandomBinary => {
                    if time_secs >= self.next_random_switch_secs {
                        let draw = interface::uniform_unit(&mut self.excitation_rng);
                        self.random_level_v = excitation.amplitude_v.copysign(draw);
                        self.next_random_switch_secs = time_secs + excitation.hold_secs - 1e-12;
                    }
                    self.random_level_v
                }
            };
        }
        total_v
    }

    /// The output the DAC writes at this tick, given the one just computed: the one computed
    /// `computation_delay_samples` ticks ago. Until the first is due, the DAC holds what it
    /// last wrote (0 V at the start).
    fn written_v(&mut self, computed_v: f64) -> f64 {
        let delay = self.params.interface.computation_delay_samples as usize;
        self.computed_v.push_back(computed_v);
        // A delay shortened live drops the outputs that are now overdue.
        while self.computed_v.len() > delay + 1 {
            self.computed_v.pop_front();
        }
        if self.computed_v.len() == delay + 1 {
            self.computed_v.pop_front().unwrap_or(computed_v)
        } else {
            self.sent_v.back().copied().unwrap_or(0.0)
        }
    }

    /// Runs one controller sample and returns what it recorded, or `None` once the run ended.
    pub fn step(&mut self) -> Option<Sample> {
        if !self.status.is_running() {
            return None;
        }
        let ts = self.params.interface.sample_time_secs;
        let time_secs = self.time_secs();
        let measurement =
            interface::measure(&self.params, &self.state, time_secs, &mut self.noise_rng);
        let output = self.controller.update(measurement);
        let excitation_v = self.excitation_v(time_secs);
        let computed_v = interface::dac_v(&self.params, output.control_v + excitation_v);
        let control_v = self.written_v(computed_v);

        // The output delay: whole samples from the history, then the previous output for the
        // first `early_secs` of this sample, which gets its share of the integration steps.
        let steps = self.params.integration.steps_per_sample;
        let delay_secs = if self.params.effects.input_delay.enabled {
            self.params.effects.input_delay.delay_secs
        } else {
            0.0
        };
        let DelaySplit {
            whole,
            early_secs,
            early_steps,
        } = DelaySplit::new(delay_secs, ts, steps);
        self.sent_v.push_back(control_v);
        while self.sent_v.len() > whole + 2 {
            self.sent_v.pop_front();
        }
        let sent = |age: usize| -> f64 {
            self.sent_v
                .len()
                .checked_sub(1 + age)
                .and_then(|i| self.sent_v.get(i))
                .copied()
                .unwrap_or(0.0)
        };
        let (early_v, late_v) = (sent(whole + 1), sent(whole));

        let before = self.state.clone();
        let mut result = Ok(Default::default());
        let mut peak_mesh_force_n: f64 = 0.0;
        if early_steps > 0 {
            result = self
                .plant
                .advance(&mut self.state, early_v, early_secs, early_steps);
            if let Ok(report) = &result {
                peak_mesh_force_n = report.peak_mesh_force_n;
            }
        }
        if result.is_ok() {
            let late_steps = steps.saturating_sub(early_steps).max(1);
            result = self
                .plant
                .advance(&mut self.state, late_v, ts - early_secs, late_steps);
        }
        self.sample_index += 1;
        let report = match result {
            Ok(report) => report,
            Err(error) => {
                self.state = before.clone();
                self.status = Status::Diverged {
                    time_secs: self.time_secs(),
                    reason: error.to_string(),
                };
                Default::default()
            }
        };
        let sample = Sample {
            time_secs,
            control_v,
            measured_position_m: measurement.position_m,
            measured_angle_rad: measurement.angle_rad,
            position_m: before.cart_position_m,
            velocity_m_per_s: before.cart_velocity_m_per_s,
            angle_rad: before.angle_rad,
            angular_velocity_rad_per_s: before.angular_velocity_rad_per_s,
            wheel_travel_m: before.wheel_travel_m,
            motor_current_a: report.motor_current_a,
            peak_mesh_force_n: peak_mesh_force_n.max(report.peak_mesh_force_n),
            traction_force_n: report.traction_force_n,
            angle_zero_rad: output.angle_zero_rad,
            tire_slipping: !self.state.modes.tire.is_holding(),
            mesh_free: self.state.modes.mesh == Mesh::Free,
            worm_locked: self.state.modes.worm.is_locked(),
        };
        if self.status.is_running() {
            let now = self.time_secs();
            if self.state.angle_rad.abs() > self.params.stick.fall_angle_rad {
                self.status = Status::Fell { time_secs: now };
            } else if self.state.cart_position_m.abs() > self.params.cart.track_half_length_m {
                self.status = Status::LeftTrack { time_secs: now };
            }
        }
        Some(sample)
    }

    /// Runs for `duration_secs` or until the run ends, returning the samples.
    pub fn run(&mut self, duration_secs: f64) -> Vec<Sample> {
        let ts = self.params.interface.sample_time_secs;
        let samples = (duration_secs.max(0.0) / ts).round() as usize;
        let mut trace = Vec::with_capacity(samples);
        for _ in 0..samples {
            match self.step() {
                Some(sample) => trace.push(sample),
                None => break,
            }
        }
        trace
    }
}
