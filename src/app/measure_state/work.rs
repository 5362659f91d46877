//! The workspace's pending work, stepped within each frame's budget: the fit-by-horizon curve
//! a horizon at a time, then the running fit, diagnosis or design a step at a time
//! ([`MeasureState::tick`]), and the job's progress for the ledger.

use crate::app::workers::{Helpers, Returned, Wake};
use crate::identify::diagnose::DiagnoseSession;
use crate::identify::CANDIDATES;

use super::{DesignOutcome, Job, MeasureState};

/// The most helpers a diagnosis uses: a step has up to 11 candidates, and more helpers than
/// cores only share them.
const MOST_HELPERS: usize = 4;

impl MeasureState {
    /// Whether a fit or diagnosis is running.
    pub fn is_busy(&self) -> bool {
        self.job.is_some()
    }

    /// Whether work is left for the next frames: a running job, or the fit-by-horizon curve.
    pub fn has_pending_work(&self) -> bool {
        self.is_busy() || self.curve.is_pending()
    }

    /// What the helpers call when what they did waits for the next frame (the app asks
    /// for one).
    pub fn set_wake(&mut self, wake: impl Fn() + Send + Sync + 'static) {
        let wake: Wake = std::sync::Arc::new(wake);
        self.wake = Some(wake);
    }

    /// How many helpers fit the diagnosis's candidates away from the frame (0 where there
    /// are none: it is stepped between frames).
    pub fn helper_count(&self) -> usize {
        self.helpers.as_ref().map_or(0, Helpers::count)
    }

    /// How many of them have started and take jobs (in the browser a worker loads its wasm
    /// first, a few tenths of a second).
    pub fn helpers_ready(&self) -> usize {
        self.helpers.as_ref().map_or(0, Helpers::ready)
    }

    /// Starts the helpers, once: the app does when the workspace opens, so that they have
    /// loaded by the time a diagnosis begins.
    pub fn ready_helpers(&mut self) {
        if self.helpers.is_none() {
            self.helpers = Helpers::new(MOST_HELPERS, self.wake.clone());
        }
    }

    /// Starts the helpers for a diagnosis that begins, if not yet started; drops what they
    /// had of the last.
    pub(super) fn start_helpers(&mut self) {
        self.ready_helpers();
        if let Some(helpers) = &mut self.helpers {
            helpers.forget();
        }
    }

    /// Whether the running diagnosis waits for its helpers, with nothing to step here.
    fn waits_for_helpers(&self) -> bool {
        matches!(&self.job, Some(Job::Diagnose(session)) if session.waits_for_jobs())
    }

    /// Whether the only work left is the helpers': the frames need not follow each other
    /// at the display's rate (they would take the cores the helpers work on), only often
    /// enough to take in what comes back.
    pub fn waits_only_for_helpers(&self) -> bool {
        self.waits_for_helpers() && !self.curve.is_pending()
    }

    /// Hands the helpers the work not yet started and takes in what they did, until nothing
    /// more comes back: what follows an outcome goes out before anything is stepped here.
    /// Work a helper gave back (every job, once all helpers have failed) is stepped here.
    fn share_out(&mut self, session: &mut DiagnoseSession) -> Result<(), String> {
        let Some(helpers) = &mut self.helpers else {
            return Ok(());
        };
        loop {
            helpers.submit(session.jobs().map_err(|e| e.to_string())?);
            let mut delivered = false;
            for returned in helpers.poll() {
                match returned {
                    Returned::Done(outcome) => {
                        delivered = true;
                        session.deliver(*outcome)
                    }
                    Returned::FitHere(id) => session.fit_here(id),
                }
                .map_err(|e| e.to_string())?;
            }
            if !delivered {
                return Ok(());
            }
        }
    }

    /// The curve's next piece of work (see [`Curve::advance`]).
    fn extend_curve(&mut self) {
        if let Some(fits) = self.curve.advance() {
            self.fits = Some(fits);
        }
    }

    /// Advances the fit-by-horizon curve, then the running job, for at most `budget_secs` of
    /// this frame (see [`crate::app::frame_budget::frame_budget_secs`]): a horizon of the curve or
    /// a step of the job (a millisecond or a few) at a time.
    pub fn tick(&mut self, budget_secs: f64) {
        let started = web_time::Instant::now();
        // Once a frame the helpers' outcomes come in, and what follows goes out to them, while
        // the diagnosis waits for them. (A new diagnosis's first work goes out after the
        // curve, which runs alone while the helpers start: beside them it would take two or
        // three times as long a frame.)
        if self.waits_for_helpers() {
            self.tick_once();
        }
        while self.has_pending_work() {
            let step_started = web_time::Instant::now();
            // The curve first: it is a frame's work, and the model's figures are incomplete
            // without it. It goes on while the helpers work.
            if self.curve.is_pending() {
                self.extend_curve();
            } else if !self.waits_for_helpers() {
                self.tick_once();
            } else {
                break;
            }
            // Another step only when one more like the last still fits in the budget: a frame
            // keeps to it unless its first step alone is longer.
            let step = step_started.elapsed().as_secs_f64();
            if started.elapsed().as_secs_f64() + step > budget_secs {
                break;
            }
        }
        // The segment fit follows a running fit at its current parameters; the prediction
        // is recomputed when the fit ends.
        if let (Some(Job::Fit(session)), Some(record)) = (&self.job, &self.record) {
            if let Some(segments) = session.prediction() {
                self.segment_fits = Some(segments.fits(record));
            }
        }
    }

    fn tick_once(&mut self) {
        let Some(job) = self.job.take() else {
            return;
        };
        match job {
            Job::Fit(mut session) => {
                if session.step() {
                    self.job = Some(Job::Fit(session));
                    return;
                }
                match session.result() {
                    Ok(result) => {
                        self.model = result.params;
                        self.fitted = result.fitted;
                        self.loaded_model = None;
                        self.refresh();
                        let effects: Vec<&str> = CANDIDATES
                            .iter()
                            .filter(|e| self.model.effects.is_enabled(**e))
                            .map(|e| e.label())
                            .collect();
                        let with = if effects.is_empty() {
                            "white box".to_string()
                        } else {
                            effects.join(" + ")
                        };
                        self.push_ledger(format!("fit: {with}"));
                        if !result.converged {
                            self.message = Some(format!("the fit {}", result.termination));
                        }
                    }
                    Err(error) => self.message = Some(format!("the fit failed: {error}")),
                }
            }
            Job::Diagnose(mut session) => {
                if let Err(error) = self.share_out(&mut session) {
                    self.message = Some(format!("the diagnosis failed: {error}"));
                    return;
                }
                if session.waits_for_jobs() {
                    self.job = Some(Job::Diagnose(session));
                    return;
                }
                match session.step() {
                    Ok(true) => self.job = Some(Job::Diagnose(session)),
                    Ok(false) => self.diagnosis = session.diagnosis().cloned(),
                    Err(error) => self.message = Some(format!("the diagnosis failed: {error}")),
                }
            }
            Job::Design(mut design) => {
                if design.0.step() {
                    self.job = Some(Job::Design(design));
                    return;
                }
                let (search, pair) = *design;
                match search.finish() {
                    Ok(found) => self.design = Some(DesignOutcome { pair, found }),
                    Err(error) => self.message = Some(format!("no experiment designed: {error}")),
                }
            }
        }
    }

    /// The running job's progress: a sentence and the history of mean fits it has made.
    pub fn progress(&self) -> Option<(String, Vec<f64>)> {
        match self.job.as_ref()? {
            Job::Fit(session) => Some((
                format!("fitting: iteration {}", session.iterations()),
                session.history().to_vec(),
            )),
            Job::Diagnose(session) => {
                let (words, _) = session.progress();
                let done = session.candidates().len();
                Some((
                    format!("diagnosing: {words} ({done} of the candidates fitted)"),
                    session.candidates().iter().map(|c| c.fits.mean()).collect(),
                ))
            }
            Job::Design(design) => {
                let (tried, total) = design.0.progress();
                let [first, second] = design.1.effects;
                Some((
                    format!(
                        "designing the experiment between {} and {}: {tried} of {total} excitations tried",
                        first.label(),
                        second.label()
                    ),
                    Vec::new(),
                ))
            }
        }
    }
}
