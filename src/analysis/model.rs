//! The linear models of chapter 4 as state space and transfer functions: the plant's own
//! linearization beside the thesis's analytic forms, continuous or sampled.

use nalgebra::{DMatrix, Matrix4, Vector4};
use serde::Serialize;

use super::poly::{Poly, C64};
use super::AnalysisError;
use crate::linear::{self, StateSpace};
use crate::params::{Params, GRAVITY_M_PER_S2};

/// Which linear model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// The plant linearized numerically from its own derivative (motor with J, f, back-EMF),
    /// input V_c.
    Plant,
    /// Eq. 4.15/4.16: the thesis's voltage-input model (motor without J and f), input V_c.
    Voltage,
    /// Eq. 4.5/4.6/4.7: the cart and stick alone, input the traction force F (N).
    Force,
}

impl ModelKind {
    pub fn input_name(self) -> &'static str {
        match self {
            ModelKind::Force => "force_n",
            ModelKind::Plant | ModelKind::Voltage => "vc_v",
        }
    }
}

/// A transfer function num/den in s (or z when sampled), highest power first.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferFunction {
    pub num: Poly,
    pub den: Poly,
}

impl TransferFunction {
    pub fn eval(&self, s: C64) -> C64 {
        self.num.eval(s) / self.den.eval(s)
    }

    pub fn poles(&self) -> Vec<C64> {
        self.den.roots()
    }

    pub fn zeros(&self) -> Vec<C64> {
        self.num.roots()
    }

    /// The gain k of the zero-pole-gain form: leading numerator over leading denominator
    /// coefficient.
    pub fn zpk_gain(&self) -> f64 {
        self.num.leading() / self.den.leading()
    }
}

/// A linear model of the cart: state (x, ẋ, φ, φ̇), one input, outputs position and angle.
#[derive(Clone, Debug)]
pub struct LinearModel {
    pub kind: ModelKind,
    pub state_space: StateSpace,
    /// Whole samples of delay on the input when sampled (the computation delay).
    pub delay_samples: u32,
}

/// Index of the position and angle in the state.
pub const POSITION: usize = 0;
pub const ANGLE: usize = 2;

impl LinearModel {
    /// The model of `kind` for the parameters, continuous.
    pub fn new(kind: ModelKind, params: &Params) -> Result<Self, AnalysisError> {
        params.validate()?;
        let state_space = match kind {
            ModelKind::Plant => linear::linearize(params)?,
            ModelKind::Voltage => linear::voltage_model_eq_4_15(params),
            ModelKind::Force => linear::force_model_eq_4_5(params),
        };
        let model = Self {
            kind,
            state_space,
            delay_samples: 0,
        };
        model.check_finite()?;
        Ok(model)
    }

    /// The zero-order-hold model at `sample_time_secs` with `delay_samples` of input delay.
    pub fn sampled(&self, sample_time_secs: f64, delay_samples: u32) -> Self {
        Self {
            kind: self.kind,
            state_space: self.state_space.discretize(sample_time_secs),
            delay_samples,
        }
    }

    pub fn sample_time_secs(&self) -> Option<f64> {
        self.state_space.sample_time_secs
    }

    fn check_finite(&self) -> Result<(), AnalysisError> {
        let ss = &self.state_space;
        if ss.a.iter().chain(ss.b.iter()).all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(AnalysisError::NotFinite)
        }
    }

    /// The transfer function from the input to the state `output` (POSITION or ANGLE): by the
    /// matrix determinant lemma, C adj(sI - A) B = det(sI - A + B C) - det(sI - A). A sampled
    /// model with d samples of delay gets z^d more in the denominator.
    pub fn transfer_function(&self, output: usize) -> TransferFunction {
        let a = to_dmatrix(&self.state_space.a);
        let mut bc = DMatrix::<f64>::zeros(4, 4);
        for i in 0..4 {
            bc[(i, output)] = self.state_space.b[i];
        }
        let den = Poly::characteristic(&a);
        let num = Poly::characteristic(&(&a - &bc)).sub(&den);
        // The difference cancels the leading terms exactly in exact arithmetic; what rounding
        // leaves (relative 1e-12 of the denominator's size) is zero, else it would add
        // spurious zeros near the origin or at infinity.
        let scale = den.coefficients.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
        let num = Poly::new(
            num.coefficients
                .iter()
                .map(|c| if c.abs() < 1e-12 * scale { 0.0 } else { *c })
                .collect(),
        );
        let mut den = den;
        for _ in 0..self.delay_samples {
            den = den.mul(&Poly::linear(1.0, 0.0));
        }
        TransferFunction { num, den }
    }

    /// Poles of the open-loop model (the eigenvalues of A; plus the delay's poles at z = 0).
    pub fn poles(&self) -> Vec<C64> {
        self.transfer_function(ANGLE).den.roots()
    }
}

pub(crate) fn to_dmatrix(a: &Matrix4<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(4, 4, |i, j| a[(i, j)])
}

/// The motor-based position model of eq. 4.20, x/V_c = K_f / (s (τ_f s + 1)), and the angle
/// model built on it, eq. 4.22: φ/V_c = -(3 K_f / (4 l)) s / ((τ_f s + 1)(s² - 3 g / (4 l))),
/// from eq. 4.21 (the stick seen from the cart's motion, eq. 4.4). K_f and τ_f are computed
/// from the motor and the masses (the thesis estimated 4/3 m/(V s) and 0.1 s, section 4.4).
pub fn motor_position_models(params: &Params) -> (TransferFunction, TransferFunction, f64, f64) {
    let motor = &params.motor;
    let travel_m = motor.travel_per_motor_rad_m();
    let damping_n_s_per_m = (motor.torque_constant_nm_per_a
        * motor.back_emf_constant_v_s_per_rad()
        / motor.armature_resistance_ohm
        + motor.viscous_friction_nm_s_per_rad)
        / travel_m.powi(2);
    let force_per_v = motor.driver_gain * motor.torque_constant_nm_per_a
        / (motor.armature_resistance_ohm * travel_m);
    let mass_kg =
        motor.rotor_inertia_kg_m2 / travel_m.powi(2) + params.cart.mass_kg + params.stick.mass_kg;
    let k_f = force_per_v / damping_n_s_per_m;
    let tau_f = mass_kg / damping_n_s_per_m;
    let l = params.stick.half_length_m();
    let position = TransferFunction {
        num: Poly::constant(k_f),
        den: Poly::new(vec![tau_f, 1.0, 0.0]),
    };
    let angle = TransferFunction {
        num: Poly::new(vec![-3.0 * k_f / (4.0 * l), 0.0]),
        den: Poly::linear(tau_f, 1.0).mul(&Poly::new(vec![
            1.0,
            0.0,
            -3.0 * GRAVITY_M_PER_S2 / (4.0 * l),
        ])),
    };
    (position, angle, k_f, tau_f)
}

/// The state-space matrices as row lists, for JSON.
pub fn rows4(a: &Matrix4<f64>) -> Vec<Vec<f64>> {
    (0..4)
        .map(|i| (0..4).map(|j| a[(i, j)]).collect())
        .collect()
}

pub fn column4(b: &Vector4<f64>) -> Vec<Vec<f64>> {
    (0..4).map(|i| vec![b[i]]).collect()
}

/// (sI - A)^-1 B at a complex point, by Gaussian elimination on the complex matrix: the
/// direct evaluation that the transfer functions are checked against.
pub fn to_complex_resolvent(model: &LinearModel, s: C64) -> [C64; 4] {
    let a = &model.state_space.a;
    let m = nalgebra::Matrix4::<C64>::from_fn(|i, j| {
        let identity = if i == j { s } else { C64::new(0.0, 0.0) };
        identity - C64::new(a[(i, j)], 0.0)
    });
    let b = nalgebra::Vector4::<C64>::from_fn(|i, _| C64::new(model.state_space.b[i], 0.0));
    let x = m
        .lu()
        .solve(&b)
        .unwrap_or_else(|| nalgebra::Vector4::from_element(C64::new(f64::NAN, f64::NAN)));
    let delay = z_power(s, model.delay_samples);
    [x[0] / delay, x[1] / delay, x[2] / delay, x[3] / delay]
}

fn z_power(z: C64, n: u32) -> C64 {
    (0..n).fold(C64::new(1.0, 0.0), |acc, _| acc * z)
}
