//! The `pendulab` command line: the same library calls the app makes, for tests, benchmarks
//! and scripting. Output goes to a writer so tests can run commands without a process.

mod compare;
mod config;
mod design;
mod identify;
mod replay;

pub use config::{params_from_config_text, CliError, ConfigArgs};

use std::io::Write;

use clap::{Args, Parser, Subcommand};
use serde_json::json;

use crate::effects::EffectId;
use crate::measurement::trace_csv;
pub use crate::measurement::TRACE_COLUMNS;
use crate::metrics;
use crate::params::path::unit_of;
use crate::params::Params;
use crate::presets;
use crate::sim::{Sample, Simulation};

/// Inverted pendulum on a cart: simulate the TU Eindhoven 1997 cart, its controllers and effects.
#[derive(Debug, Parser)]
#[command(name = "pendulab", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the closed loop and summarize it (balanced? how far? a limit cycle?).
    Simulate(SimulateArgs),
    /// List the presets and the thesis result each reproduces.
    Presets {
        #[arg(long)]
        json: bool,
    },
    /// List the effects: id, one line of physics, parameters with units.
    Effects {
        #[arg(long)]
        json: bool,
    },
    /// The linearized model around upright: state space, transfer functions, poles and zeros.
    Linearize(LinearizeArgs),
    /// The root locus of the controlled cart in a parameter.
    Rlocus(RlocusArgs),
    /// Compare the model with a measured run: k-step and free-run fits, residual tests, ARX.
    Compare(identify::RecordArgs),
    /// Fit the model's physical parameters (and chosen effects) to a measured run.
    Fit(identify::FitArgs),
    /// Find the physical effect the model lacks, ranked by BIC.
    Diagnose(identify::DiagnoseArgs),
    /// The experiment that would tell two candidate effects apart: fits the record's model
    /// with each, and finds the excitation under which the two differ most.
    Design(design::DesignArgs),
    /// Replay a measured run's experiment on the model of its rig: the gains it states
    /// (`# state_feedback:` lines) and its reference (`r` column), from its first state.
    Replay(replay::ReplayArgs),
    /// Write a mystery cart's measurement file, with one hidden effect (or `none`).
    Generate(identify::GenerateArgs),
    /// Print every parameter value with its unit.
    Params {
        #[command(flatten)]
        config: ConfigArgs,
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Simulated duration, s.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub seconds: f64,
    /// Seed of the noise and excitation generators.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the trace as CSV (measured t,vc,x,phi first, then the true states).
    #[arg(long, value_name = "TRACE.csv")]
    pub out: Option<std::path::PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct LinearizeArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// With the motor (default): the plant's own linearization, input V_c, beside the
    /// thesis's eq. 4.15.
    #[arg(long, overrides_with = "no_motor")]
    pub motor: bool,
    /// Without the motor: eq. 4.5, input the traction force F.
    #[arg(long = "no-motor")]
    pub no_motor: bool,
    /// Sampled at T_s with a zero-order hold.
    #[arg(long)]
    pub discrete: bool,
    /// Samples of input delay of the sampled model (default: the configuration's computation
    /// delay, `interface.computation_delay_samples`).
    #[arg(long)]
    pub delay_samples: Option<u32>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct RlocusArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// kp, ki, kd, kx, stick_length or gain.
    #[arg(long, default_value = "gain")]
    pub param: String,
    /// Start of the range (default 0, or 0.3 m for the stick length).
    #[arg(long, allow_negative_numbers = true)]
    pub from: Option<f64>,
    /// End of the range (default three times the current value, or 1.5 m).
    #[arg(long, allow_negative_numbers = true)]
    pub to: Option<f64>,
    /// Number of parameter values.
    #[arg(long, default_value_t = 200)]
    pub steps: usize,
    /// In the z-plane at T_s with the zero-order hold and the computation delay.
    #[arg(long)]
    pub discrete: bool,
    /// Samples of computation delay in the z-plane (default: the configuration's,
    /// `interface.computation_delay_samples`, as the simulation runs it).
    #[arg(long)]
    pub delay_samples: Option<u32>,
    #[arg(long)]
    pub json: bool,
}

/// Parses the arguments and runs the command, writing to `out`. Clap's own errors (bad
/// flags, `--help`) are returned as `Err(clap::Error)` for the caller to print.
pub fn run_from_args<I, T>(
    args: I,
    out: &mut dyn Write,
) -> Result<Result<(), CliError>, clap::Error>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = Cli::try_parse_from(args)?;
    Ok(run(cli, out))
}

/// Runs one parsed command.
pub fn run(cli: Cli, out: &mut dyn Write) -> Result<(), CliError> {
    match cli.command {
        Command::Simulate(args) => simulate(&args, out),
        Command::Presets { json } => list_presets(json, out),
        Command::Effects { json } => list_effects(json, out),
        Command::Params { config, json } => print_params(&config.build()?, json, out),
        Command::Linearize(args) => linearize(&args, out),
        Command::Rlocus(args) => rlocus(&args, out),
        Command::Compare(args) => compare::compare(&args, out),
        Command::Fit(args) => identify::fit_command(&args, out),
        Command::Diagnose(args) => identify::diagnose_command(&args, out),
        Command::Design(args) => design::design_command(&args, out),
        Command::Replay(args) => replay::replay_command(&args, out),
        Command::Generate(args) => identify::generate_command(&args, out),
    }
}

fn simulate(args: &SimulateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    if !args.seconds.is_finite() || !(0.0..=1e6).contains(&args.seconds) {
        return Err(CliError::BadDuration(args.seconds));
    }
    let params = args.config.build()?;
    let mut simulation = Simulation::new(params.clone(), args.seed)?;
    let trace = simulation.run(args.seconds);
    let summary = metrics::summarize(
        &trace,
        simulation.status(),
        params.interface.sample_time_secs,
    );
    if let Some(path) = &args.out {
        write_trace_csv(path, &params, &trace)?;
    }
    if args.json {
        writeln!(out, "{}", serde_json::to_string(&summary)?)?;
    } else {
        writeln!(out, "status: {}", simulation.status())?;
        writeln!(out, "simulated: {:.2} s", summary.simulated_secs)?;
        writeln!(
            out,
            "max |angle|: {:.4} rad, rms angle: {:.4} rad",
            summary.max_abs_angle_rad, summary.rms_angle_rad
        )?;
        writeln!(out, "max |position|: {:.3} m", summary.max_abs_position_m)?;
        match &summary.limit_cycle {
            Some(cycle) => writeln!(
                out,
                "limit cycle: amplitude {:.4} rad, period {:.2} s",
                cycle.amplitude_rad, cycle.period_secs
            )?,
            None => writeln!(out, "limit cycle: none")?,
        }
        writeln!(
            out,
            "tires slipping: {:.1} % of samples",
            100.0 * summary.slip_fraction
        )?;
    }
    Ok(())
}

/// Writes a trace as CSV (see [`trace_csv`]) to `path`.
pub fn write_trace_csv(
    path: &std::path::Path,
    params: &Params,
    trace: &[Sample],
) -> Result<(), CliError> {
    let io_error = |e: &dyn std::fmt::Display| CliError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut text = Vec::new();
    trace_csv(&mut text, params, trace).map_err(|e| io_error(&e))?;
    std::fs::write(path, text).map_err(|e| io_error(&e))
}

fn list_presets(json: bool, out: &mut dyn Write) -> Result<(), CliError> {
    let all = presets::all();
    if json {
        let list: Vec<_> = all
            .iter()
            .map(|p| json!({"name": p.name, "reproduces": p.reproduces}))
            .collect();
        writeln!(out, "{}", serde_json::Value::Array(list))?;
    } else {
        for preset in all {
            writeln!(out, "{:<22} {}", preset.name, preset.reproduces)?;
        }
    }
    Ok(())
}

/// The parameters of one effect as (path, value, unit).
fn effect_parameters(
    params: &Params,
    effect: EffectId,
) -> Vec<(String, serde_json::Value, &'static str)> {
    let prefix = format!("effects.{}.", effect.id());
    params
        .leaf_paths()
        .into_iter()
        .filter(|path| path.starts_with(&prefix) && !path.ends_with(".enabled"))
        .map(|path| {
            let value = params.get(&path).unwrap_or(serde_json::Value::Null);
            let unit = unit_of(&path);
            (path, value, unit)
        })
        .collect()
}

fn list_effects(json: bool, out: &mut dyn Write) -> Result<(), CliError> {
    let defaults = Params::default();
    if json {
        let list: Vec<_> = EffectId::ALL
            .iter()
            .map(|&effect| {
                let parameters: Vec<_> = effect_parameters(&defaults, effect)
                    .into_iter()
                    .map(
                        |(path, value, unit)| json!({"path": path, "default": value, "unit": unit}),
                    )
                    .collect();
                let strength = effect.spec().strength.map(|s| {
                    json!({
                        "path": s.param.path,
                        "unit": s.param.unit,
                        "typical": [s.typical.0, s.typical.1],
                        "signed": s.signed,
                        "fit_bounds": [s.fit_bounds.0, s.fit_bounds.1],
                    })
                });
                json!({
                    "id": effect.id(),
                    "label": effect.label(),
                    "physics": effect.physics(),
                    "parameters": parameters,
                    "strength": strength,
                })
            })
            .collect();
        writeln!(out, "{}", serde_json::Value::Array(list))?;
    } else {
        let width = EffectId::ALL
            .iter()
            .map(|e| e.id().len())
            .max()
            .unwrap_or(0);
        for effect in EffectId::ALL {
            writeln!(out, "{:<width$} {}", effect.id(), effect.physics())?;
            for (path, value, unit) in effect_parameters(&defaults, effect) {
                writeln!(out, "{:<width$}   {path} = {value} {unit}", "")?;
            }
            if let Some(s) = effect.spec().strength {
                let sign = if s.signed { "±" } else { "" };
                writeln!(
                    out,
                    "{:<width$}   strength {}: typically {sign}{} to {sign}{} {}, fitted within {} to {}",
                    "", s.param.path, s.typical.0, s.typical.1, s.param.unit, s.fit_bounds.0,
                    s.fit_bounds.1
                )?;
            }
        }
    }
    Ok(())
}

fn print_params(params: &Params, json: bool, out: &mut dyn Write) -> Result<(), CliError> {
    let mut map = serde_json::Map::new();
    for path in params.leaf_paths() {
        let value = params.get(&path)?;
        let unit = unit_of(&path);
        if json {
            map.insert(path, json!({"value": value, "unit": unit}));
        } else {
            writeln!(out, "{path} = {value} {unit}")?;
        }
    }
    if json {
        writeln!(out, "{}", serde_json::Value::Object(map))?;
    }
    Ok(())
}

fn pairs(points: &[crate::analysis::poly::C64]) -> Vec<[f64; 2]> {
    points.iter().map(|z| [z.re, z.im]).collect()
}

fn tf_json(tf: &crate::analysis::model::TransferFunction) -> serde_json::Value {
    json!({"num": tf.num.coefficients, "den": tf.den.coefficients})
}

fn linearize(args: &LinearizeArgs, out: &mut dyn Write) -> Result<(), CliError> {
    use crate::analysis::model::{self, LinearModel, ModelKind, ANGLE, POSITION};
    let params = args.config.build()?;
    let kind = if args.no_motor {
        ModelKind::Force
    } else {
        ModelKind::Plant
    };
    let continuous = LinearModel::new(kind, &params)?;
    let analytic = match kind {
        ModelKind::Force => None,
        _ => Some(LinearModel::new(ModelKind::Voltage, &params)?),
    };
    let delay_samples = args
        .delay_samples
        .unwrap_or(params.interface.computation_delay_samples);
    let sample = |m: &LinearModel| {
        if args.discrete {
            m.sampled(params.interface.sample_time_secs, delay_samples)
        } else {
            m.clone()
        }
    };
    let describe = |m: &LinearModel| {
        let angle = m.transfer_function(ANGLE);
        let position = m.transfer_function(POSITION);
        json!({
            "A": model::rows4(&m.state_space.a),
            "B": model::column4(&m.state_space.b),
            "tf": {"angle": tf_json(&angle), "position": tf_json(&position)},
            "poles": pairs(&angle.poles()),
            "zeros": {"angle": pairs(&angle.zeros()), "position": pairs(&position.zeros())},
        })
    };
    let main = sample(&continuous);
    let mut value = describe(&main);
    value["model"] = json!(kind);
    value["input"] = json!(kind.input_name());
    value["C"] = json!([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]);
    value["D"] = json!([[0.0], [0.0]]);
    value["states"] = json!(crate::linear::STATES);
    value["outputs"] = json!(["x", "phi"]);
    value["sample_time_secs"] = json!(main.sample_time_secs());
    value["delay_samples"] = json!(main.delay_samples);
    if let Some(analytic) = &analytic {
        value["eq_4_15"] = describe(&sample(analytic));
        let (position, angle, k_f, tau_f) = model::motor_position_models(&params);
        value["eq_4_20_4_22"] = json!({
            "k_f_m_per_v_s": k_f,
            "tau_f_secs": tau_f,
            "position": tf_json(&position),
            "angle": tf_json(&angle),
            "position_poles": pairs(&position.poles()),
            "angle_poles": pairs(&angle.poles()),
        });
    }
    if args.json {
        writeln!(out, "{value}")?;
    } else {
        writeln!(out, "model: {kind:?}, input {}", kind.input_name())?;
        writeln!(out, "A = {:?}", value["A"])?;
        writeln!(out, "B = {:?}", value["B"])?;
        writeln!(out, "angle tf: {}", value["tf"]["angle"])?;
        writeln!(out, "position tf: {}", value["tf"]["position"])?;
        writeln!(out, "poles: {}", value["poles"])?;
    }
    Ok(())
}

fn rlocus(args: &RlocusArgs, out: &mut dyn Write) -> Result<(), CliError> {
    use crate::analysis::rlocus::{root_locus, LocusParam, LocusRequest};
    let params = args.config.build()?;
    let param = LocusParam::from_name(&args.param)?;
    let mut request = LocusRequest::default_for(param, &params, args.discrete);
    if let Some(from) = args.from {
        request.from = from;
    }
    if let Some(to) = args.to {
        request.to = to;
    }
    request.steps = args.steps;
    if let (true, Some(delay_samples)) = (args.discrete, args.delay_samples) {
        request.delay_samples = delay_samples;
    }
    let locus = root_locus(&params, &request)?;
    let value = json!({
        "param": param.name(),
        "plane": if locus.plane_is_z { "z" } else { "s" },
        "values": locus.values,
        "branches": locus.branches.iter().map(|b| pairs(b)).collect::<Vec<_>>(),
        "open_loop_poles": pairs(&locus.open_loop_poles),
        "open_loop_zeros": pairs(&locus.open_loop_zeros),
        "current_value": locus.current_value,
        "current_poles": pairs(&locus.current_poles),
        "crossings": locus.crossings,
        "asymptotes": locus.asymptotes,
        "breakaway": locus.breakaway,
    });
    if args.json {
        writeln!(out, "{value}")?;
    } else {
        writeln!(
            out,
            "root locus in {} from {} to {} ({} values, {}-plane)",
            param.name(),
            request.from,
            request.to,
            request.steps,
            value["plane"].as_str().unwrap_or("s")
        )?;
        writeln!(
            out,
            "current poles ({} = {}):",
            param.name(),
            locus.current_value
        )?;
        for pole in &locus.current_poles {
            writeln!(out, "  {:.4} {:+.4}j", pole.re, pole.im)?;
        }
        for crossing in &locus.crossings {
            writeln!(
                out,
                "{} at {} = {:.4} (point {:.4} {:+.4}j)",
                if crossing.destabilizing {
                    "destabilizes"
                } else {
                    "stabilizes"
                },
                param.name(),
                crossing.value,
                crossing.point[0],
                crossing.point[1]
            )?;
        }
    }
    Ok(())
}
