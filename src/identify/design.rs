//! An experiment that tells two fitted models apart: when a diagnosis cannot tell two
//! candidates apart on the record it has, the excitation under which their closed-loop runs
//! differ most is the next experiment to make (Ljung, *System Identification*, 2nd ed.,
//! chapter 13: an input designed so that the models to be discriminated give different
//! outputs). The search is a grid of random binary commands added to the controller's output
//! (the thesis's own excitation, section 6.2), their amplitude a share of the command's range
//! and their hold time from a few samples to half a second; both models run the same closed
//! loop with the same seed (the same sensor noise), so the difference is the models'. Left
//! out: inputs that are not random binary (sweeps, steps), and the models' uncertainty.

use serde::Serialize;

use crate::excitation::{ExcitationKind, ExcitationParams};
use crate::params::Params;
use crate::sim::Simulation;

use super::observer::sensor_noise;
use super::predict::{fit_percent, Fits};
use super::IdentifyError;

/// Amplitudes tried, as shares of the command's range (the thesis's DAC: ±1.5 V).
const AMPLITUDE_SHARES: [f64; 4] = [0.05, 0.1, 0.2, 0.4];
/// Hold times of each random level tried, s.
const HOLDS_SECS: [f64; 4] = [0.05, 0.1, 0.2, 0.5];
/// When the excitation starts, s: after the start's transient.
const START_SECS: f64 = 0.5;

/// An excitation and how differently the two models answer it.
#[derive(Clone, Debug, Serialize)]
pub struct Design {
    /// The excitation to add to the controller's command.
    pub excitation: ExcitationParams,
    /// Root-mean-square difference of the two models' measured outputs over the run, m and
    /// rad.
    pub difference_x_m: f64,
    pub difference_phi_rad: f64,
    /// The same in units of each sensor's noise (its quantum over √12 and its white noise):
    /// above about 1 the difference shows in a measurement.
    pub difference_in_noise: f64,
    /// The fit of the second model's run to the first's, percent: how alike they look.
    pub fit_between: Fits,
}

/// The excitation of the grid under which `first` and `second` (two fitted models of one
/// rig, each with its controller) differ most over `duration_secs`, both balanced throughout;
/// and how they differ under `first`'s own excitation, for comparison (`None` when that run
/// does not stay balanced). An error when no excitation keeps both balanced. [`DesignSearch`]
/// does the same a piece at a time.
pub fn design_between(
    first: &Params,
    second: &Params,
    duration_secs: f64,
    seed: u64,
) -> Result<(Design, Option<Design>), IdentifyError> {
    let mut search = DesignSearch::new(first, second, duration_secs, seed);
    while search.step() {}
    search.finish().map(|found| (found.best, found.own))
}

/// Simulated time each [`DesignSearch::step`] runs both models on by, s: 200 closed-loop
/// steps for a 10 ms cart, under a millisecond even in the browser (which runs 10 s of the
/// closed loop in 2.5 to 3.8 ms in the e2e test), so that an app can spread the search over
/// frames.
const STEP_SECS: f64 = 1.0;

/// The search of [`design_between`], stepped: each step runs the two models of one excitation
/// on by a second of simulated time; the excitations of the grid come first, then the first model's own.
pub struct DesignSearch {
    models: [Params; 2],
    duration_secs: f64,
    seed: u64,
    /// The excitations still to try, the next last.
    pending: Vec<ExcitationParams>,
    trial: Option<Trial>,
    best: Option<(Design, [Run; 2])>,
    own: Option<Design>,
    tried: usize,
    total: usize,
}

/// What a finished search found.
#[derive(Clone, Debug)]
pub struct Found {
    /// The excitation that tells the models apart best, and how much.
    pub best: Design,
    /// How they differ under the first model's own excitation (`None` when a model does not
    /// stay balanced under it).
    pub own: Option<Design>,
    /// The two models' runs under the best excitation, in the order given.
    pub runs: [Run; 2],
}

/// A model's closed-loop run: its measured outputs at each sample.
#[derive(Clone, Debug, Default)]
pub struct Run {
    pub time_secs: Vec<f64>,
    pub position_m: Vec<f64>,
    pub angle_rad: Vec<f64>,
}

/// One excitation being tried: both models' simulations and their runs so far.
struct Trial {
    excitation: ExcitationParams,
    /// Whether it is the first model's own excitation (tried last, not a candidate).
    own: bool,
    simulations: [Simulation; 2],
    runs: [Run; 2],
}

impl DesignSearch {
    pub fn new(first: &Params, second: &Params, duration_secs: f64, seed: u64) -> Self {
        let range_v = first.interface.control_range_v;
        let mut pending = vec![first.excitation.clone()];
        for share in AMPLITUDE_SHARES.iter().rev() {
            for hold_secs in HOLDS_SECS.iter().rev() {
                pending.push(ExcitationParams {
                    kind: ExcitationKind::RandomBinary,
                    amplitude_v: share * range_v,
                    start_secs: START_SECS,
                    duration_secs: 1e9,
                    hold_secs: *hold_secs,
                });
            }
        }
        let total = pending.len();
        Self {
            models: [first.clone(), second.clone()],
            duration_secs,
            seed,
            pending,
            trial: None,
            best: None,
            own: None,
            tried: 0,
            total,
        }
    }

    /// Excitations tried and to try in all (the grid and the model's own).
    pub fn progress(&self) -> (usize, usize) {
        (self.tried, self.total)
    }

    /// Runs the current excitation's two models on by a second (starting the next
    /// excitation when none is running); `false` when every excitation has been tried.
    pub fn step(&mut self) -> bool {
        let Some(mut trial) = self.trial.take().or_else(|| self.start_next()) else {
            return false;
        };
        let mut ended = false;
        for (simulation, run) in trial.simulations.iter_mut().zip(&mut trial.runs) {
            let left_secs = self.duration_secs - simulation.time_secs();
            for sample in simulation.run(STEP_SECS.min(left_secs)) {
                run.time_secs.push(sample.time_secs);
                run.position_m.push(sample.measured_position_m);
                run.angle_rad.push(sample.measured_angle_rad);
            }
            ended |= simulation.status().ended_at_secs().is_some();
        }
        let done = trial.simulations.iter().all(|s| {
            s.time_secs() >= self.duration_secs - 0.5 * s.params().interface.sample_time_secs
        });
        if ended || done {
            self.tried += 1;
            if !ended {
                self.judge(trial);
            }
        } else {
            self.trial = Some(trial);
        }
        true
    }

    /// The next excitation's trial; an excitation whose model cannot be simulated is skipped
    /// as one that does not stay balanced.
    fn start_next(&mut self) -> Option<Trial> {
        while let Some(excitation) = self.pending.pop() {
            let own = self.pending.is_empty();
            let simulation = |params: &Params| {
                let mut params = params.clone();
                params.excitation = excitation.clone();
                Simulation::new(params, self.seed).ok()
            };
            if let (Some(a), Some(b)) = (simulation(&self.models[0]), simulation(&self.models[1])) {
                return Some(Trial {
                    excitation,
                    own,
                    simulations: [a, b],
                    runs: Default::default(),
                });
            }
            self.tried += 1;
        }
        None
    }

    /// Compares a trial's two runs, both balanced to the end.
    fn judge(&mut self, trial: Trial) {
        let design = compare(&self.models[0], trial.excitation, &trial.runs);
        if trial.own {
            self.own = Some(design);
        } else if self
            .best
            .as_ref()
            .is_none_or(|(b, _)| design.difference_in_noise > b.difference_in_noise)
        {
            self.best = Some((design, trial.runs));
        }
    }

    /// What the search found; an error when no excitation of the grid kept both models
    /// balanced (or the search was not run to its end).
    pub fn finish(self) -> Result<Found, IdentifyError> {
        let (best, runs) = self.best.ok_or_else(|| {
            IdentifyError::Simulation(
                "no excitation of the grid keeps both models balanced under their controller"
                    .into(),
            )
        })?;
        Ok(Found {
            best,
            own: self.own,
            runs,
        })
    }
}

/// How two balanced runs under `excitation` differ, against `first`'s sensors' noise.
fn compare(first: &Params, excitation: ExcitationParams, runs: &[Run; 2]) -> Design {
    let rms = |a: &[f64], b: &[f64]| {
        let n = a.len().min(b.len()).max(1) as f64;
        (a.iter().zip(b).map(|(p, q)| (p - q).powi(2)).sum::<f64>() / n).sqrt()
    };
    let [one, two] = runs;
    let (dx, dphi) = (
        rms(&one.position_m, &two.position_m),
        rms(&one.angle_rad, &two.angle_rad),
    );
    let (sigma_x, sigma_phi) = sensor_noise(first);
    Design {
        excitation,
        difference_x_m: dx,
        difference_phi_rad: dphi,
        difference_in_noise: (dx / sigma_x).hypot(dphi / sigma_phi),
        fit_between: Fits {
            fit_x: fit_percent(&one.position_m, &two.position_m),
            fit_phi: fit_percent(&one.angle_rad, &two.angle_rad),
        },
    }
}
