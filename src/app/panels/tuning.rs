//! The tuning panel: the controller's gains by mode, the stick and cart, and every effect with
//! its parameters as its specification gives them ([`crate::effects::spec`]).

use crate::app::state::{AppCommand, AppState};
use crate::control::ControllerMode;
use crate::effects::{EffectId, SPECS};
use crate::params::{StickMaterial, StickParams};

use super::Action;

/// The tuning panel: the labs, the controller's gains for its law, the stick and cart, the
/// effects and their parameters. The sliders move a copy of the parameters; a change is one
/// [`AppCommand::SetParams`].
pub fn tuning_ui(ui: &mut egui::Ui, state: &AppState) -> Vec<Action> {
    let mut actions = super::labs::labs_ui(ui, state);
    actions.extend(super::rig::rig_choice_ui(ui, state));
    ui.separator();
    let mut params = state.params().clone();
    let before = params.clone();
    ui.heading("Controller");
    egui::ComboBox::from_label("mode")
        .selected_text(mode_label(params.controller.mode))
        .show_ui(ui, |ui| {
            for mode in [
                ControllerMode::Pid,
                ControllerMode::PidPosition,
                ControllerMode::ZeroShift,
                ControllerMode::Lqr,
                ControllerMode::StateFeedback,
                ControllerMode::Off,
            ] {
                ui.selectable_value(&mut params.controller.mode, mode, mode_label(mode));
            }
        });
    // The voltage gains' ranges follow the rig's command: a ±12 V command takes gains eight
    // times the thesis's ±1.5 V before it saturates as often (a rig's gains beyond even that
    // are held, `holding`).
    // The thesis cart's limit is its DAC's ±1.5 V (section 2.4), the default interface's.
    let thesis_limit_v = crate::params::InterfaceParams::default().control_range_v;
    let volts = (params.interface.control_range_v / thesis_limit_v).max(1.0);
    let c = &mut params.controller;
    // Only the gains the chosen law uses (control::Controller::output).
    if matches!(
        c.mode,
        ControllerMode::Pid | ControllerMode::PidPosition | ControllerMode::ZeroShift
    ) {
        let pid = &mut c.pid;
        let kp = holding(pid.kp_v_per_rad, 0.0, 80.0 * volts);
        ui.add(egui::Slider::new(&mut pid.kp_v_per_rad, kp).text("kp (V/rad)"));
        // Up to twice `thesis-1m`'s 20: P-only position control needs the integral.
        let ki = holding(pid.ki_v_per_rad_secs, 0.0, 40.0 * volts);
        ui.add(egui::Slider::new(&mut pid.ki_v_per_rad_secs, ki).text("ki (V/(rad s))"));
        let kd = holding(pid.kd_v_secs_per_rad, 0.0, 8.0 * volts);
        ui.add(egui::Slider::new(&mut pid.kd_v_secs_per_rad, kd).text("kd (V s/rad)"));
    }
    match c.mode {
        ControllerMode::PidPosition => {
            let p = &mut c.position;
            let kx = holding(p.kx_v_per_m, 0.0, 6.0 * volts);
            ui.add(egui::Slider::new(&mut p.kx_v_per_m, kx).text("kx (V/m)"));
            let kxd = holding(p.kxd_v_secs_per_m, 0.0, 6.0 * volts);
            ui.add(egui::Slider::new(&mut p.kxd_v_secs_per_m, kxd).text("kxd (V s/m)"));
        }
        ControllerMode::ZeroShift => {
            let z = &mut c.zero_shift;
            ui.add(egui::Slider::new(&mut z.gain_rad_per_m, 0.0..=0.3).text("zero shift (rad/m)"));
            ui.add(
                egui::Slider::new(&mut z.velocity_gain_rad_secs_per_m, 0.0..=0.3)
                    .text("zero shift by velocity (rad s/m)"),
            );
            ui.add(egui::Slider::new(&mut z.max_shift_rad, 0.0..=0.2).text("largest shift (rad)"));
        }
        ControllerMode::Lqr => {
            // The cost weights span decades: logarithmic sliders.
            let l = &mut c.lqr;
            for (weight, range, text) in [
                (
                    &mut l.position_weight_per_m2,
                    0.1..=1000.0,
                    "position weight (1/m²)",
                ),
                (
                    &mut l.angle_weight_per_rad2,
                    1.0..=10_000.0,
                    "angle weight (1/rad²)",
                ),
                (
                    &mut l.voltage_weight_per_v2,
                    0.01..=100.0,
                    "voltage weight (1/V²)",
                ),
            ] {
                let slider = egui::Slider::new(weight, range).logarithmic(true);
                ui.add(slider.max_decimals(2).text(text));
            }
            // Zero by default, so linear.
            ui.add(
                egui::Slider::new(&mut l.velocity_weight, 0.0..=50.0)
                    .text("velocity weight (s²/m²)"),
            );
            ui.add(
                egui::Slider::new(&mut l.angular_velocity_weight, 0.0..=50.0)
                    .text("angular velocity weight (s²/rad²)"),
            );
            ui.add(
                egui::Slider::new(&mut l.velocity_filter_secs, 0.0..=0.2)
                    .text("velocity filter (s)"),
            );
            if let Some(k) = state.simulation().controller().lqr_gain() {
                ui.label(format!(
                    "gain K of u = -K (x, v, φ, ω):\n{:.2} V/m, {:.2} V s/m, {:.1} V/rad, {:.2} V s/rad",
                    k[0], k[1], k[2], k[3]
                ));
            }
        }
        ControllerMode::StateFeedback => {
            let f = &mut c.state_feedback;
            let range = |value: f64, lo, hi| holding(value, lo, hi);
            let kx = range(f.kx_v_per_m, -20.0, 40.0);
            ui.add(egui::Slider::new(&mut f.kx_v_per_m, kx).text("kx (V/m)"));
            let kphi = range(f.kphi_v_per_rad, 0.0, 120.0);
            ui.add(egui::Slider::new(&mut f.kphi_v_per_rad, kphi).text("kφ (V/rad)"));
            let kxd = range(f.kxd_v_secs_per_m, -20.0, 40.0);
            ui.add(egui::Slider::new(&mut f.kxd_v_secs_per_m, kxd).text("kxd (V s/m)"));
            let kphid = range(f.kphid_v_secs_per_rad, 0.0, 20.0);
            ui.add(egui::Slider::new(&mut f.kphid_v_secs_per_rad, kphid).text("kφd (V s/rad)"));
            ui.add(
                egui::Slider::new(&mut f.velocity_filter_secs, 0.0..=0.2)
                    .text("velocity filter (s)"),
            );
            ui.weak("V_c = kx (x - r) + kφ φ + kxd v + kφd ω (v, ω: filtered differences)");
        }
        ControllerMode::Off => {
            ui.weak("no control: the voltage is the excitation alone");
        }
        ControllerMode::Pid => {}
    }
    if matches!(
        c.mode,
        ControllerMode::PidPosition
            | ControllerMode::ZeroShift
            | ControllerMode::Lqr
            | ControllerMode::StateFeedback
    ) {
        // The reference r the position loop tracks: a square wave, the classic tracking
        // experiment (steps at given times come from a preset or a configuration).
        let r = &mut c.reference;
        ui.add(
            egui::Slider::new(&mut r.square_amplitude_m, 0.0..=0.3)
                .text("reference square wave (m)"),
        );
        ui.add(egui::Slider::new(&mut r.square_period_secs, 2.0..=30.0).text("its period (s)"));
    }
    ui.checkbox(
        &mut c.dead_zone_compensation.enabled,
        "dead-zone compensation",
    );
    ui.checkbox(&mut c.auto_zero.enabled, "automatic zero adjustment");
    // MACS wrote each output a sample after its measurement (section 2.5); 0 shows what a
    // faster computer would gain, more what a slower one would cost. The root locus follows.
    ui.add(
        egui::Slider::new(&mut params.interface.computation_delay_samples, 0..=3)
            .text("computation delay (samples)"),
    );

    ui.separator();
    ui.heading("Stick and cart");
    let mut length_m = params.stick.length_m;
    let per_m = params.stick.mass_kg / params.stick.length_m;
    let mut material = if (per_m - StickMaterial::Brass.mass_per_length_kg_per_m()).abs() < 1e-9 {
        StickMaterial::Brass
    } else {
        StickMaterial::Aluminium
    };
    let length_range = holding(length_m, 0.3, 1.5);
    let length_changed = ui
        .add(egui::Slider::new(&mut length_m, length_range).text("stick length (m)"))
        .changed();
    if params.stick.is_uniform_rod() {
        let material_changed = ui
            .horizontal(|ui| {
                ui.radio_value(&mut material, StickMaterial::Aluminium, "aluminium")
                    .changed()
                    | ui.radio_value(&mut material, StickMaterial::Brass, "brass")
                        .changed()
            })
            .inner;
        if length_changed || material_changed {
            let fall = params.stick.fall_angle_rad;
            params.stick = StickParams::of(material, length_m);
            params.stick.fall_angle_rad = fall;
        }
    } else {
        // A rig's pendulum (a rod with a weight): a new length scales it as a whole, the
        // centre of mass with the length and the inertia with its square, at the same mass.
        if length_changed {
            let stick = &mut params.stick;
            let scale = length_m / stick.length_m;
            stick.com_m = stick.com_m.map(|com_m| com_m * scale);
            stick.inertia_com_kg_m2 = stick.inertia_com_kg_m2.map(|j| j * scale * scale);
            stick.length_m = length_m;
        }
        // A heavier pendulum of the same shape: the inertia scales with the mass.
        let mut mass_kg = params.stick.mass_kg;
        let mass_range = holding(mass_kg, 0.01, 0.5);
        if ui
            .add(egui::Slider::new(&mut mass_kg, mass_range).text("pendulum mass (kg)"))
            .changed()
        {
            let stick = &mut params.stick;
            let scale = mass_kg / stick.mass_kg;
            stick.inertia_com_kg_m2 = stick.inertia_com_kg_m2.map(|j| j * scale);
            stick.mass_kg = mass_kg;
        }
    }
    let cart_range = holding(params.cart.mass_kg, 0.2, 1.5);
    ui.add(egui::Slider::new(&mut params.cart.mass_kg, cart_range).text("cart mass (kg)"));

    ui.separator();
    ui.heading("Effects");
    for effect in EffectId::ALL {
        let mut enabled = params.effects.is_enabled(effect);
        if ui
            .checkbox(&mut enabled, effect.label())
            .on_hover_text(effect.physics_with_id())
            .changed()
        {
            params.effects.set_enabled(effect, enabled);
        }
    }
    // Each effect's sliders as its specification gives them; a slider's write keeps the
    // effect valid (the sliding friction at most the static, say).
    let e = &mut params.effects;
    egui::CollapsingHeader::new("effect parameters").show(ui, |ui| {
        for slider in SPECS.iter().flat_map(|spec| spec.sliders) {
            let mut value = (slider.param.read)(e);
            if ui
                .add(egui::Slider::new(&mut value, slider.range()).text(slider.label))
                .changed()
            {
                (slider.param.write)(e, value);
            }
        }
    });
    if params != before {
        actions.push(AppCommand::SetParams(Box::new(params)).into());
    }
    actions
}

/// A controller mode as the tuning panel names it.
/// A slider's range from `lo` to `hi`, widened to hold `value` with room either side: a rig
/// whose numbers lie outside the thesis cart's ranges (a 1.6 kg cart, a gain of 57 V/rad) keeps
/// them when the panel is drawn (a slider clamps what it shows to its range).
fn holding(value: f64, lo: f64, hi: f64) -> std::ops::RangeInclusive<f64> {
    // Half again beyond the value (a negative value's room is below it).
    let lo = if value < lo {
        value - 0.5 * value.abs()
    } else {
        lo
    };
    let hi = if value > hi {
        value + 0.5 * value.abs()
    } else {
        hi
    };
    lo..=hi
}

fn mode_label(mode: ControllerMode) -> &'static str {
    match mode {
        ControllerMode::Pid => "PID on the angle",
        ControllerMode::PidPosition => "PID + position",
        ControllerMode::ZeroShift => "angle-zero shifting",
        ControllerMode::Lqr => "LQR",
        ControllerMode::StateFeedback => "state feedback",
        ControllerMode::Off => "off",
    }
}
