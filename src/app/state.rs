//! The app's model: the running simulation, run control, the trace ring buffer, the view's
//! settings (workspace, lecture mode, the lab in progress) and the analysis caches. No egui
//! here: the panels read it and return [`AppCommand`]s, [`AppState::apply`] alone changes it,
//! and tests drive it without a window.

use std::collections::VecDeque;

use crate::analysis::lqr_locus::{gain_locus, lqr_locus, LqrLocus, LqrPlane};
use crate::analysis::model::{LinearModel, ModelKind};
use crate::analysis::response::{response, Input, Response};
use crate::analysis::rlocus::{root_locus, LocusParam, LocusRequest, RootLocus};
use crate::control::ControllerMode;
use crate::effects::EffectId;
use crate::params::Params;
use crate::presets;
use crate::sim::{Command, Sample, Simulation};

use super::labs::Lab;
use super::rig_state::RigChoice;

mod rig_commands;

/// How many seconds of trace are kept (a ring buffer: memory stays bounded).
pub const TRACE_SECS: f64 = 60.0;

/// The largest simulated time advanced in one frame, s: a frame that took long (a hidden
/// tab) does not make the simulation jump.
pub const MAX_FRAME_SECS: f64 = 0.1;

/// The app's two workspaces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Workspace {
    /// The simulated cart, its tuning, traces and root locus.
    Simulator,
    /// A measured run against the model.
    Measurement,
}

/// Something a user asks of the app.
#[derive(Clone, Debug, PartialEq)]
pub enum AppCommand {
    TogglePlay,
    /// One controller sample while paused.
    Step,
    Reset,
    /// Simulation speed, 0.1 to 10 times real time.
    SetSpeed(f64),
    /// Kick the stick, rad/s.
    Nudge(f64),
    LoadPreset(String),
    /// Start over from a configuration (a lab's set-up).
    LoadParams(Box<Params>),
    /// Apply new parameters live.
    SetParams(Box<Params>),
    SetEffect(EffectId, bool),
    /// Put a closed-loop pole at (re, im) of the locus plane by setting the locus parameter
    /// (a pole dragged along the locus). Refused off the locus or for the stick length.
    PlacePole {
        re: f64,
        im: f64,
    },
    /// Parameter and plane of the root-locus panel.
    SetLocus {
        param: LocusParam,
        discrete: bool,
    },
    /// Which response the response panel shows.
    SetResponseInput(Input),
    SetWorkspace(Workspace),
    SetLectureMode(bool),
    ToggleLectureMode,
    ToggleHelp,
    /// Show or hide the window of the rig's facts.
    ToggleRigPanel,
    /// Start a lab: its set-up is loaded and its goal checked from then on.
    StartLab(Lab),
    LeaveLab,
    /// The time on a paused trace whose cart the cart view recalls (`None`: none).
    Recall(Option<f64>),
    /// Something to tell the user on the status line (a file saved or refused).
    Report(String),
    /// Run the simulator on this rig (a built-in one or a rig file), with the controller and
    /// effects as they are; the run starts over.
    UseRig(Box<RigChoice>),
    /// Run the simulator on this model of this rig (a model handed over from the workspace),
    /// from its start; with the simulator's own controller unless `keep_controller` is false.
    UseModel {
        choice: Box<RigChoice>,
        params: Box<Params>,
        keep_controller: bool,
    },
    /// Change one fact of the rig in use (marked edited); the model follows live.
    SetRigFact {
        key: String,
        value: crate::rig::FactValue,
    },
}

/// The sample of `trace` (in time order) nearest to `time_secs`, if there is one.
pub fn sample_near(trace: &VecDeque<Sample>, time_secs: f64) -> Option<&Sample> {
    let after = trace.partition_point(|s| s.time_secs < time_secs);
    let before = after.checked_sub(1).and_then(|i| trace.get(i));
    match (before, trace.get(after)) {
        (Some(b), Some(a)) if time_secs - b.time_secs <= a.time_secs - time_secs => Some(b),
        (_, Some(a)) => Some(a),
        (b, None) => b,
    }
}

/// Everything the app shows, without the widgets. Read through its accessors; changed only by
/// [`AppState::apply`] (and the clock, [`AppState::advance`]).
pub struct AppState {
    simulation: Simulation,
    seed: u64,
    playing: bool,
    speed: f64,
    preset: Option<String>,
    trace: VecDeque<Sample>,
    accumulator_secs: f64,
    locus_param: LocusParam,
    locus_discrete: bool,
    locus: Memo<(Params, LocusParam, bool), Result<RootLocus, String>>,
    lqr_locus: Memo<Params, Result<LqrLocus, String>>,
    /// `lqr_locus` in the z-plane (true) or the s-plane.
    lqr_plane: Memo<(Params, bool), Result<LqrPlane, String>>,
    /// Under state feedback, the running loop's poles as the gains scale, in the z-plane
    /// (true) or the s-plane.
    gain_plane: Memo<(Params, bool), Result<LqrPlane, String>>,
    /// Which response the response panel shows.
    response_input: Input,
    response: Memo<(Params, bool, Input), Result<Response, String>>,
    /// The last error from a command (or a report), for the status line.
    message: Option<String>,
    workspace: Workspace,
    lecture_mode: bool,
    show_help: bool,
    show_rig: bool,
    lab: Option<Lab>,
    recalled_time_secs: Option<f64>,
    /// The rig the simulator runs, its facts following the parameters.
    rig: RigChoice,
}

impl AppState {
    /// The app at a configuration; invalid parameters fall back to the defaults with a message.
    pub fn new(params: Params) -> Self {
        let (simulation, message) = match Simulation::new(params, 1) {
            Ok(sim) => (sim, None),
            Err(error) => (
                Simulation::new(Params::default(), 1).expect("the default parameters are valid"),
                Some(format!("saved configuration refused: {error}")),
            ),
        };
        let rig = RigChoice::nearest_built_in(simulation.params());
        Self {
            simulation,
            seed: 1,
            playing: true,
            speed: 1.0,
            preset: None,
            trace: VecDeque::new(),
            accumulator_secs: 0.0,
            locus_param: LocusParam::Kp,
            locus_discrete: false,
            locus: Memo::default(),
            lqr_locus: Memo::default(),
            gain_plane: Memo::default(),
            lqr_plane: Memo::default(),
            response_input: Input::Step,
            response: Memo::default(),
            message,
            workspace: Workspace::Simulator,
            lecture_mode: false,
            show_help: false,
            show_rig: false,
            lab: None,
            recalled_time_secs: None,
            rig,
        }
    }

    pub fn params(&self) -> &Params {
        self.simulation.params()
    }

    /// The rig the simulator runs, with where each of its facts came from.
    pub fn rig(&self) -> &RigChoice {
        &self.rig
    }

    pub fn simulation(&self) -> &Simulation {
        &self.simulation
    }

    /// The seed every run starts from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    pub fn is_playing(&self) -> bool {
        self.playing
    }

    /// Simulated seconds per second of wall time.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// The preset loaded, until the parameters are changed.
    pub fn preset(&self) -> Option<&str> {
        self.preset.as_deref()
    }

    /// The last [`TRACE_SECS`] of samples, oldest first.
    pub fn trace(&self) -> &VecDeque<Sample> {
        &self.trace
    }

    pub fn locus_param(&self) -> LocusParam {
        self.locus_param
    }

    /// Whether the locus and the responses are in the z-plane (sampled).
    pub fn locus_discrete(&self) -> bool {
        self.locus_discrete
    }

    pub fn response_input(&self) -> Input {
        self.response_input
    }

    /// The last refusal or report, for the status line.
    pub fn message(&self) -> Option<&str> {
        self.message.as_deref()
    }

    pub fn workspace(&self) -> Workspace {
        self.workspace
    }

    pub fn lecture_mode(&self) -> bool {
        self.lecture_mode
    }

    pub fn show_help(&self) -> bool {
        self.show_help
    }

    /// Whether the window of the rig's facts is open.
    pub fn show_rig(&self) -> bool {
        self.show_rig
    }

    pub fn lab(&self) -> Option<Lab> {
        self.lab
    }

    /// The time on a paused trace that is pointed at, s.
    pub fn recalled_time_secs(&self) -> Option<f64> {
        self.recalled_time_secs
    }

    /// The trace's sample the cart view recalls, if a time on a paused trace is pointed at.
    pub fn recalled(&self) -> Option<&Sample> {
        self.recalled_time_secs
            .and_then(|t| sample_near(&self.trace, t))
    }

    /// Carries out a command. A refused command leaves everything as it was and says why.
    pub fn apply(&mut self, command: AppCommand) {
        let result: Result<(), String> = match command {
            AppCommand::TogglePlay => {
                self.playing = !self.playing;
                Ok(())
            }
            AppCommand::Step => {
                self.playing = false;
                self.step_once();
                Ok(())
            }
            AppCommand::Reset => {
                self.trace.clear();
                self.accumulator_secs = 0.0;
                self.simulation
                    .apply(Command::Reset)
                    .map_err(|e| e.to_string())
            }
            AppCommand::SetSpeed(speed) => {
                if speed.is_finite() {
                    self.speed = speed.clamp(0.1, 10.0);
                    Ok(())
                } else {
                    Err("the speed must be a number".into())
                }
            }
            AppCommand::Nudge(rate) => self
                .simulation
                .apply(Command::Nudge {
                    angular_velocity_rad_per_s: rate,
                })
                .map_err(|e| e.to_string()),
            AppCommand::LoadPreset(name) => match presets::find(&name) {
                Ok(params) => match Simulation::new(params, self.seed) {
                    Ok(sim) => {
                        let rig = RigChoice::nearest_built_in(sim.params());
                        self.start_over(sim, rig, Some(name));
                        Ok(())
                    }
                    Err(e) => Err(e.to_string()),
                },
                Err(e) => Err(e.to_string()),
            },
            AppCommand::LoadParams(params) => match Simulation::new(*params, self.seed) {
                Ok(sim) => {
                    let rig = RigChoice::nearest_built_in(sim.params());
                    self.start_over(sim, rig, None);
                    self.playing = true;
                    Ok(())
                }
                Err(e) => Err(e.to_string()),
            },
            AppCommand::SetParams(params) => {
                self.preset = None;
                self.simulation
                    .apply(Command::SetParams(params))
                    .map_err(|e| e.to_string())
                    .map(|()| self.follow_params())
            }
            AppCommand::UseRig(choice) => self.use_rig(*choice),
            AppCommand::SetRigFact { key, value } => self.set_rig_fact(&key, value),
            AppCommand::UseModel {
                choice,
                params,
                keep_controller,
            } => self.use_model(*choice, *params, keep_controller),
            AppCommand::SetEffect(effect, enabled) => {
                let mut params = self.params().clone();
                params.effects.set_enabled(effect, enabled);
                self.simulation
                    .apply(Command::SetParams(Box::new(params)))
                    .map_err(|e| e.to_string())
            }
            AppCommand::PlacePole { re, im } => {
                self.place_pole(re, im).map(|()| self.follow_params())
            }
            AppCommand::SetLocus { param, discrete } => {
                self.locus_param = param;
                self.locus_discrete = discrete;
                Ok(())
            }
            AppCommand::SetResponseInput(input) => {
                self.response_input = input;
                Ok(())
            }
            // The view's settings leave the status line as it is.
            AppCommand::SetWorkspace(workspace) => {
                self.workspace = workspace;
                return;
            }
            AppCommand::SetLectureMode(on) => {
                self.lecture_mode = on;
                return;
            }
            AppCommand::ToggleLectureMode => {
                self.lecture_mode = !self.lecture_mode;
                return;
            }
            AppCommand::ToggleHelp => {
                self.show_help = !self.show_help;
                return;
            }
            AppCommand::ToggleRigPanel => {
                self.show_rig = !self.show_rig;
                return;
            }
            AppCommand::Recall(time_secs) => {
                self.recalled_time_secs = time_secs;
                return;
            }
            AppCommand::StartLab(lab) => {
                self.lab = Some(lab);
                self.apply(AppCommand::LoadParams(Box::new(lab.setup())));
                return;
            }
            AppCommand::LeaveLab => {
                self.lab = None;
                return;
            }
            AppCommand::Report(message) => Err(message),
        };
        self.message = result.err();
    }

    /// Starts the run over on `simulation`, which runs on `rig`: the trace and the clock's
    /// remainder go, and the preset loaded is `preset`.
    fn start_over(&mut self, simulation: Simulation, rig: RigChoice, preset: Option<String>) {
        self.simulation = simulation;
        self.rig = rig;
        self.trace.clear();
        self.accumulator_secs = 0.0;
        self.preset = preset;
    }

    /// The locus parameter's value that puts a pole at `re + j im`, applied (see
    /// [`RootLocus::value_for_pole`]). A point far from the locus (the value's imaginary part
    /// over 5 % of it) or a negative value is refused.
    fn place_pole(&mut self, re: f64, im: f64) -> Result<(), String> {
        let param = self.locus_param;
        let family = crate::analysis::rlocus::LocusFamily::new(
            self.params(),
            param,
            self.locus_discrete,
            crate::analysis::rlocus::delay_samples_for(self.params(), self.locus_discrete),
        )
        .map_err(|e| e.to_string())?;
        let (value, off_locus) = family
            .value_for_pole(crate::analysis::poly::C64::new(re, im))
            .map_err(|e| e.to_string())?;
        if off_locus > 0.05 || value < 0.0 {
            return Err(format!(
                "({re:.2}, {im:.2}) is not on the locus of {}",
                param.name()
            ));
        }
        let params = param.with_value(self.params(), value);
        self.preset = None;
        self.simulation
            .apply(Command::SetParams(Box::new(params)))
            .map_err(|e| e.to_string())
    }

    fn step_once(&mut self) {
        if let Some(sample) = self.simulation.step() {
            self.trace.push_back(sample);
            let keep = (TRACE_SECS / self.params().interface.sample_time_secs).round() as usize;
            while self.trace.len() > keep {
                self.trace.pop_front();
            }
        }
    }

    /// Advances the simulation by the frame's wall time times the speed, in whole samples
    /// from an accumulator.
    pub fn advance(&mut self, frame_secs: f64) {
        if !self.playing || !frame_secs.is_finite() {
            return;
        }
        let ts = self.params().interface.sample_time_secs;
        self.accumulator_secs += frame_secs.clamp(0.0, MAX_FRAME_SECS) * self.speed;
        while self.accumulator_secs >= ts {
            self.accumulator_secs -= ts;
            if !self.simulation.status().is_running() {
                self.accumulator_secs = 0.0;
                break;
            }
            self.step_once();
        }
    }

    /// Runs the simulation on for `secs` of simulated time at once, whether playing or not (for
    /// benches and tests that need full traces); stops where the run ends.
    pub fn run_for(&mut self, secs: f64) {
        let ts = self.params().interface.sample_time_secs;
        let steps = (secs.max(0.0) / ts).round() as usize;
        for _ in 0..steps {
            if !self.simulation.status().is_running() {
                break;
            }
            self.step_once();
        }
    }

    /// Computes what the analysis panel shows for the current parameters, so that it can read
    /// it from a shared state: the root locus, or under LQR the design's poles, and the
    /// closed-loop response. Each is recomputed only when what it depends on changed.
    pub fn prepare_analysis(&mut self) {
        match self.params().controller.mode {
            ControllerMode::Lqr => {
                self.lqr_plane();
            }
            ControllerMode::StateFeedback => {
                self.gain_plane();
            }
            _ => {
                self.locus();
            }
        }
        self.response();
    }

    /// The state-feedback poles [`Self::prepare_analysis`] computed last.
    pub fn cached_gain_plane(&self) -> Option<&Result<LqrPlane, String>> {
        self.gain_plane.current()
    }

    /// Under state feedback, the running loop's poles as the stated gains scale together
    /// (1/10 to 3 times), in the plane the locus panel shows; cached.
    pub fn gain_plane(&mut self) -> &Result<LqrPlane, String> {
        let key = (self.params().clone(), self.locus_discrete);
        self.gain_plane.get(key, |(params, discrete)| {
            gain_locus(params, 60)
                .map(|locus| locus.in_plane(*discrete, params.interface.sample_time_secs))
                .map_err(|e| e.to_string())
        })
    }

    /// The root locus [`Self::prepare_analysis`] (or [`Self::locus`]) computed last.
    pub fn cached_locus(&self) -> Option<&Result<RootLocus, String>> {
        self.locus.current()
    }

    /// The LQR poles [`Self::prepare_analysis`] computed last.
    pub fn cached_lqr_plane(&self) -> Option<&Result<LqrPlane, String>> {
        self.lqr_plane.current()
    }

    /// The closed-loop response [`Self::prepare_analysis`] computed last.
    pub fn cached_response(&self) -> Option<&Result<Response, String>> {
        self.response.current()
    }

    /// The root locus for the current parameters, recomputed only when they change.
    pub fn locus(&mut self) -> &Result<RootLocus, String> {
        let key = (self.params().clone(), self.locus_param, self.locus_discrete);
        self.locus.get(key, |(params, param, discrete)| {
            let mut request = LocusRequest::default_for(*param, params, *discrete);
            request.steps = 400;
            root_locus(params, &request).map_err(|e| e.to_string())
        })
    }

    /// Where the LQR design puts the poles over a range of voltage weights; cached.
    pub fn lqr_locus(&mut self) -> &Result<LqrLocus, String> {
        let key = self.params().clone();
        self.lqr_locus.get(key, sweep_lqr)
    }

    /// The LQR poles in the plane the locus panel shows (`locus_discrete`); cached, like the
    /// sweep they come from.
    pub fn lqr_plane(&mut self) -> &Result<LqrPlane, String> {
        let key = (self.params().clone(), self.locus_discrete);
        let Self {
            lqr_locus: sweep,
            lqr_plane,
            ..
        } = self;
        lqr_plane.get(key, |(params, discrete)| {
            let locus = sweep.get(params.clone(), sweep_lqr).as_ref()?;
            Ok(if *discrete {
                locus.in_z_plane()
            } else {
                locus.in_s_plane(params.interface.sample_time_secs)
            })
        })
    }

    /// The closed loop's response to a unit step (or impulse) of the control voltage at the
    /// plant input, over 5 s, continuous or sampled like the locus (always sampled under LQR and
    /// state feedback);
    /// cached.
    pub fn response(&mut self) -> &Result<Response, String> {
        let key = (
            self.params().clone(),
            self.locus_discrete,
            self.response_input,
        );
        self.response.get(key, |(params, discrete, input)| {
            // LQR and state feedback run sampled; sampled, the loop has the simulation's
            // computation delay.
            let lqr = params.controller.mode.is_sampled_only();
            let ts = params.interface.sample_time_secs;
            let delay = params.interface.computation_delay_samples;
            LinearModel::new(ModelKind::Plant, params)
                .map(|model| {
                    if lqr || *discrete {
                        model.sampled(ts, delay)
                    } else {
                        model
                    }
                })
                .and_then(|model| response(&model, Some(&params.controller), *input, 5.0, 0.01))
                .map_err(|e| e.to_string())
        })
    }
}

/// The LQR design's poles over weights from 1/1000 to 100 times the configured one.
fn sweep_lqr(params: &Params) -> Result<LqrLocus, String> {
    lqr_locus(params, 30).map_err(|e| e.to_string())
}

/// A value computed from a key, kept until it is asked for with another key.
struct Memo<K, V> {
    entry: Option<(K, V)>,
}

impl<K, V> Default for Memo<K, V> {
    fn default() -> Self {
        Self { entry: None }
    }
}

impl<K: PartialEq, V> Memo<K, V> {
    /// The value kept, whatever its key.
    fn current(&self) -> Option<&V> {
        self.entry.as_ref().map(|(_, value)| value)
    }

    /// The value for `key`: the kept one if its key is equal, else `compute(&key)`, kept.
    fn get(&mut self, key: K, compute: impl FnOnce(&K) -> V) -> &V {
        let entry = match self.entry.take() {
            Some((kept, value)) if kept == key => (kept, value),
            _ => {
                let value = compute(&key);
                (key, value)
            }
        };
        &self.entry.insert(entry).1
    }
}

#[cfg(test)]
mod tests {
    use super::{sample_near, Memo};
    use crate::params::Params;
    use crate::sim::Simulation;

    #[test]
    fn the_sample_nearest_a_time_is_found_at_both_ends_and_between() {
        let mut simulation = Simulation::new(Params::default(), 1).expect("default parameters");
        let trace: std::collections::VecDeque<_> =
            (0..5).filter_map(|_| simulation.step()).collect();
        let times: Vec<f64> = trace.iter().map(|s| s.time_secs).collect();
        let near = |t| sample_near(&trace, t).map(|s| s.time_secs);
        assert_eq!(near(-1.0), Some(times[0]));
        assert_eq!(near(times[2] + 0.4 * (times[3] - times[2])), Some(times[2]));
        assert_eq!(near(times[2] + 0.6 * (times[3] - times[2])), Some(times[3]));
        assert_eq!(near(times[4] + 1.0), Some(times[4]));
        assert_eq!(
            sample_near(&std::collections::VecDeque::new(), 1.0).map(|s| s.time_secs),
            None
        );
    }

    #[test]
    fn a_memo_computes_again_only_for_another_key() {
        let mut memo = Memo::default();
        let mut computed = 0;
        for key in [1, 1, 2, 2, 1] {
            let value = *memo.get(key, |k| {
                computed += 1;
                k * 10
            });
            assert_eq!(value, key * 10);
        }
        assert_eq!(computed, 3);
    }
}
