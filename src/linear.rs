//! Linear models around upright: numerical linearization of the plant's own derivative, the
//! thesis's analytic state-space forms (eq. 4.5 and 4.15) beside it. The model type and its
//! zero-order-hold discretization at T_s are [`crate::state_space`]'s.
//!
//! State (x, ẋ, φ, φ̇) in m, m/s, rad, rad/s; input V_c in V (or F in N for eq. 4.5).

use nalgebra::{Matrix4, Vector4};

use crate::effects::Effects;
use crate::params::{Params, GRAVITY_M_PER_S2};
use crate::plant::{Plant, PlantError};
pub use crate::state_space::{StateSpace, STATES};

/// Linearizes the rigid plant (every effect off, inductance neglected) around upright at rest
/// with V_c = 0, by central differences of [`Plant::rigid_derivative`].
pub fn linearize(params: &Params) -> Result<StateSpace, PlantError> {
    linearize_at(params, 0.0)
}

/// [`linearize`] around the pendulum at rest at `angle_rad` (0 upright, π hanging down), the
/// state's angle measured from there.
pub fn linearize_at(params: &Params, angle_rad: f64) -> Result<StateSpace, PlantError> {
    let mut rigid = params.clone();
    rigid.effects = Effects::none();
    rigid.motor.armature_inductance_h = 0.0;
    let plant = Plant::new(&rigid);
    let mut a = Matrix4::zeros();
    let mut b = Vector4::zeros();
    for j in 0..4 {
        let step = 1e-6;
        let mut plus = [0.0, 0.0, angle_rad, 0.0];
        let mut minus = plus;
        plus[j] += step;
        minus[j] -= step;
        let f_plus = plant.rigid_derivative(plus, 0.0)?;
        let f_minus = plant.rigid_derivative(minus, 0.0)?;
        for i in 0..4 {
            a[(i, j)] = (f_plus[i] - f_minus[i]) / (2.0 * step);
        }
    }
    let step_v = 1e-3;
    let rest = [0.0, 0.0, angle_rad, 0.0];
    let f_plus = plant.rigid_derivative(rest, step_v)?;
    let f_minus = plant.rigid_derivative(rest, -step_v)?;
    for i in 0..4 {
        b[i] = (f_plus[i] - f_minus[i]) / (2.0 * step_v);
    }
    Ok(StateSpace {
        a,
        b,
        sample_time_secs: None,
    })
}

/// The cart and stick linearized around upright, the part eq. 4.5 and 4.15 share: m_c, m_p, l, g and the
/// denominator d = 4 m_c + m_p.
struct Upright {
    m_c: f64,
    m_p: f64,
    l: f64,
    g: f64,
    d: f64,
}

impl Upright {
    fn of(params: &Params) -> Self {
        let (m_c, m_p) = (params.cart.mass_kg, params.stick.mass_kg);
        Self {
            m_c,
            m_p,
            l: params.stick.half_length_m(),
            g: GRAVITY_M_PER_S2,
            d: 4.0 * m_c + m_p,
        }
    }

    /// The model ẋ = A x + B u of (x, ẋ, φ, φ̇) whose velocity rows are ẍ = v_damping ẋ +
    /// gravity_x φ + b_x u and φ̈ = ω_damping ẋ + gravity_φ φ + b_φ u: the structure both
    /// forms have.
    fn model(&self, damping: [f64; 2], input: [f64; 2]) -> StateSpace {
        let Self { m_c, m_p, l, g, d } = *self;
        let gravity = [-3.0 * g * m_p / d, 3.0 * g * (m_c + m_p) / (l * d)];
        StateSpace {
            a: Matrix4::new(
                0.0, 1.0, 0.0, 0.0, //
                0.0, damping[0], gravity[0], 0.0, //
                0.0, 0.0, 0.0, 1.0, //
                0.0, damping[1], gravity[1], 0.0,
            ),
            b: Vector4::new(0.0, input[0], 0.0, input[1]),
            sample_time_secs: None,
        }
    }
}

/// Eq. 4.5: the linearized cart and stick with the traction force F (N) as input.
pub fn force_model_eq_4_5(params: &Params) -> StateSpace {
    let upright = Upright::of(params);
    let (l, d) = (upright.l, upright.d);
    upright.model([0.0, 0.0], [4.0 / d, -3.0 / (l * d)])
}

/// Eq. 4.15: the linearized cart and stick driven by the control voltage through the motor of
/// eq. 4.12 (J, f and L_m neglected, as the thesis does).
pub fn voltage_model_eq_4_15(params: &Params) -> StateSpace {
    let upright = Upright::of(params);
    let (l, d) = (upright.l, upright.d);
    let motor = &params.motor;
    let (k_m, k_b, k_c, r_m) = (
        motor.torque_constant_nm_per_a,
        motor.back_emf_constant_v_s_per_rad(),
        motor.driver_gain,
        motor.armature_resistance_ohm,
    );
    let grw = motor.travel_per_motor_rad_m();
    let damping = k_m * k_b / (r_m * grw * grw);
    let gain = k_m * k_c / (r_m * grw);
    upright.model(
        [-4.0 * damping / d, 3.0 * damping / (l * d)],
        [4.0 * gain / d, -3.0 * gain / (l * d)],
    )
}
