//! The trace of a simulated run as a CSV file in the measurement-file format: the header's
//! facts, the four measured columns first (so the file loads as a measurement), then the true
//! states and the drive's flags.

use crate::params::Params;
use crate::sim::Sample;

/// The trace's CSV columns, after the `# key: value` lines of the measurement-file format.
pub const TRACE_COLUMNS: [&str; 16] = [
    "t",
    "vc",
    "x",
    "phi",
    "x_true",
    "x_dot_true",
    "phi_true",
    "phi_dot_true",
    "wheel_travel",
    "motor_current",
    "traction_force",
    "peak_mesh_force",
    "angle_zero",
    "tire_slipping",
    "mesh_free",
    "worm_locked",
];

/// Writes a trace as CSV with the measurement-file header (`# key: value` lines, then the
/// columns): s, V, m, rad, m/s, rad/s, A, N, and 0/1 flags. Its first four columns make it a
/// measurement file: a simulated run loads into the model-versus-measurement workspace.
pub fn trace_csv(
    out: &mut dyn std::io::Write,
    params: &Params,
    trace: &[Sample],
) -> std::io::Result<()> {
    writeln!(out, "# stick_length_m: {}", params.stick.length_m)?;
    writeln!(
        out,
        "# sample_time_s: {}",
        params.interface.sample_time_secs
    )?;
    writeln!(out, "# cart_mass_kg: {}", params.cart.mass_kg)?;
    writeln!(out, "# stick_mass_kg: {}", params.stick.mass_kg)?;
    writeln!(
        out,
        "# units: s, V, m, rad, m, m/s, rad, rad/s, m, A, N, N, rad, flag, flag, flag"
    )?;
    let mut writer = csv::Writer::from_writer(out);
    writer.write_record(TRACE_COLUMNS)?;
    for s in trace {
        let flag = |b: bool| if b { "1" } else { "0" }.to_string();
        writer.write_record([
            format!("{:.4}", s.time_secs),
            format!("{:.6}", s.control_v),
            format!("{:.6}", s.measured_position_m),
            format!("{:.6}", s.measured_angle_rad),
            format!("{:.6}", s.position_m),
            format!("{:.6}", s.velocity_m_per_s),
            format!("{:.6}", s.angle_rad),
            format!("{:.6}", s.angular_velocity_rad_per_s),
            format!("{:.6}", s.wheel_travel_m),
            format!("{:.5}", s.motor_current_a),
            format!("{:.5}", s.traction_force_n),
            format!("{:.5}", s.peak_mesh_force_n),
            format!("{:.6}", s.angle_zero_rad),
            flag(s.tire_slipping),
            flag(s.mesh_free),
            flag(s.worm_locked),
        ])?;
    }
    writer.flush()
}
