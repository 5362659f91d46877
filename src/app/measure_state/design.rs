//! The experiment that tells apart two models a diagnosis step could not
//! ([`crate::identify::design`]): started from the step's look-alikes, searched over frames
//! as a fit is, and handed to the simulator under the designed excitation.

use crate::effects::EffectId;
use crate::identify::design::DesignSearch;
use crate::rig::Origin;

use super::{DesignPair, Job, MeasureState, ModelForSimulator};

/// The seed of both models' runs in the search (the same sensor noise for both), as the
/// CLI's `design`.
const DESIGN_SEED: u64 = 1;

/// The longest experiment searched, s: a longer record is judged on its first minute.
const MOST_DESIGN_SECS: f64 = 60.0;

impl MeasureState {
    /// Starts the search between the effect that diagnosis step `step` added and `other`, a
    /// look-alike the step named; says why not where there is no such step or model.
    pub(super) fn start_design(&mut self, step: usize, other: EffectId) {
        let (Some(record), Some(diagnosis), Some(from)) =
            (&self.record, &self.diagnosis, &self.diagnosed_from)
        else {
            self.message = Some("diagnose the record first".into());
            return;
        };
        let models = match diagnosis.alike_models(step, from, record) {
            Ok(models) => models,
            Err(error) => {
                self.message = Some(format!("no experiment designed: {error}"));
                return;
            }
        };
        let (Some(first), Some(second)) = (
            models.first(),
            models.iter().skip(1).find(|(effect, _)| *effect == other),
        ) else {
            self.message = Some(format!(
                "step {} of the diagnosis told {} apart",
                step + 1,
                other.label()
            ));
            return;
        };
        let seconds = record.duration_secs().clamp(2.0, MOST_DESIGN_SECS);
        let search = DesignSearch::new(&first.1, &second.1, seconds, DESIGN_SEED);
        let pair = DesignPair {
            effects: [first.0, second.0],
            first_model: first.1.clone(),
        };
        self.design = None;
        self.job = Some(Job::Design(Box::new((search, pair))));
    }

    /// The first of the designed pair's models, under the designed excitation and its own
    /// controller, made ready for the simulator: the student runs the experiment there.
    pub(super) fn prepare_design_for_simulator(&mut self) {
        let (Some(outcome), Some(record)) = (&self.design, &self.record) else {
            self.message = Some("design an experiment first".into());
            return;
        };
        let mut params = outcome.pair.first_model.clone();
        params.excitation = outcome.found.best.excitation.clone();
        let mut rig = record.rig.clone();
        rig.follow(&params, Origin::Fitted);
        let [first, second] = outcome.pair.effects;
        self.for_simulator = Some(ModelForSimulator {
            name: format!(
                "the model with {} under the experiment that tells it from {}",
                first.label(),
                second.label()
            ),
            rig,
            params,
            with_record_controller: true,
        });
    }
}
