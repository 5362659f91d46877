//! The session's side of a step's baseline fitted again ([`crate::identify::rebase`]): once
//! a step's candidates are in, the check of its baseline against their points is made, and a
//! baseline fitted again becomes the step's, its candidates fitted again from it.

use crate::effects::EffectId;
use crate::identify::fit::FitResult;
use crate::identify::predict::Prediction;
use crate::identify::rebase::{RebaseJob, Rebased};
use crate::identify::IdentifyError;
use crate::params::Params;

use super::{DiagnoseSession, RebasedBaseline, Stage, VERDICT_SCORE};

impl DiagnoseSession {
    /// The check of the step's baseline against its significant candidates' points, each
    /// with its own effect off (`None` when no candidate is significant).
    pub(super) fn rebase_job(&self) -> Option<RebaseJob> {
        let baseline = self.baseline.as_ref()?;
        let starts: Vec<Params> = self
            .candidates
            .iter()
            .filter(|(c, _, _)| !c.at_off && c.score > VERDICT_SCORE)
            .map(|(c, fitted, _)| {
                let mut start = fitted.params.clone();
                start.effects.set_enabled(c.effect, false);
                start
            })
            .collect();
        (!starts.is_empty()).then(|| RebaseJob {
            step: self.steps.len(),
            baseline_cost: baseline.result.cost,
            n_eff: baseline.n_eff,
            starts,
            model: self.model.clone(),
            found: self.found(),
            record: self.record.clone(),
            options: self.options.clone(),
        })
    }

    /// After the check: where the baseline was fitted again, it becomes the step's baseline
    /// and the step's candidates are fitted again from it (a candidate fitted from the old
    /// one may have spent its search on what the baseline lacked, and scored the white-box
    /// parameters' gain or missed its own); in the first step it is the diagnosis's baseline
    /// too. A candidate's earlier fits stay its own where lower (the same model on the same
    /// record), so the first step's second starts, from the model as given, are not run
    /// again. Otherwise the step ends as it stands. A step is checked once.
    pub(super) fn after_rebase(
        &mut self,
        rebased: Option<Rebased>,
    ) -> Result<Stage, IdentifyError> {
        let Some(rebased) = rebased else {
            return self.finish_step();
        };
        let (result, prediction) = *rebased;
        let first_step = self.steps.is_empty();
        if let Some(old) = &self.baseline {
            self.rebased.push(RebasedBaseline {
                step: self.steps.len() + 1,
                before: old.result.fits,
                after: result.fits,
            });
        }
        let earlier = std::mem::take(&mut self.candidates)
            .into_iter()
            .filter(|(candidate, _, _)| !candidate.at_off)
            .map(|(candidate, fitted, prediction)| (candidate.effect, fitted, prediction))
            .collect();
        self.start_step(result, &prediction);
        self.earlier_fits = earlier;
        self.rebase_tried = true;
        if first_step {
            self.first_baseline = self
                .baseline
                .as_ref()
                .map(|b| (b.result.fits, b.result.fitted.clone(), b.n_eff));
            self.first_candidates.clear();
        }
        Ok(Stage::Candidates(None))
    }

    /// `fitted`, or candidate `effect`'s fit from before the step's baseline was fitted again
    /// where that one's cost is lower (see [`DiagnoseSession::after_rebase`]).
    pub(super) fn lowest_of_earlier(
        &mut self,
        effect: EffectId,
        fitted: (FitResult, Option<Prediction>),
    ) -> (FitResult, Option<Prediction>) {
        let earlier = self
            .earlier_fits
            .iter()
            .position(|(e, earlier, _)| *e == effect && earlier.cost < fitted.0.cost);
        match earlier {
            Some(index) => {
                let (_, earlier, prediction) = self.earlier_fits.swap_remove(index);
                (earlier, prediction)
            }
            None => fitted,
        }
    }
}
