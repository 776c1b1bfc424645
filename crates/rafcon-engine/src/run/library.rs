//! Library states (spec 5.8): the content runs on the library state's thread with its inputs and outputs.

use super::{Branch, Extras, RunShared};
use crate::activation::{Activation, Join};
use crate::context::Previous;
use crate::ports::PortValues;
use crate::status::{LogLevel, StateStatus};
use rafcon_model::OutcomeId;
use std::sync::Arc;

impl RunShared {
    /// Library states (spec 5.8): the content runs on this thread with the same inputs and outputs.
    pub(super) fn run_library(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        inputs: &Arc<PortValues>,
        mut outputs: PortValues,
        previous: Option<Previous>,
    ) -> Option<(OutcomeId, PortValues)> {
        let Some(content) = act.state.library().and_then(|l| l.content.clone()) else {
            let reference = act.state.library().map(|l| l.reference()).unwrap_or_default();
            self.log(
                Some(&act.path),
                LogLevel::ERROR,
                format!("library {reference} of state {:?} is not loaded", act.state.name),
            );
            outputs.error = Some(self.host_error(&format!("library {reference} is not loaded")));
            return Some((OutcomeId::ABORTED, outputs));
        };
        let path = Arc::new(act.path.child(&content.id));
        // RAFCON compat (spec 5.8): the content shares the library state's run id.
        let inner = Activation::new(act.id, path, content);
        act.join_child(&inner, Join::Inherit);
        let done = self.run_activation(
            br,
            &inner,
            Some(act),
            inputs.clone(),
            outputs,
            Extras { previous, ..Extras::default() },
        );
        act.leave_child(&inner);
        inner.set_status(StateStatus::Inactive);
        if done.backed {
            return None;
        }
        let outputs = Arc::try_unwrap(done.outputs).unwrap_or_else(|a| (*a).clone());
        Some((done.outcome, outputs))
    }
}
