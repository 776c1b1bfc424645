//! What every container (hierarchy, preemptive and barrier concurrency) does at its start and at its end:
//! its scoped data set up and its Call CONTAINER record; its outputs from the scoped data and its Return
//! CONTAINER record.

use super::data::put_error;
use super::outcome::outcome_of;
use super::{Branch, RunShared};
use crate::activation::Activation;
use crate::history::{NewRecord, RecordKind};
use crate::index::ContainerIndex;
use crate::ports::PortValues;
use crate::scoped::{ScopedChange, ScopedData};
use crate::status::CallType;
use rafcon_model::{OutcomeId, State};
use std::sync::Arc;

impl RunShared {
    /// A container starts: its scoped data from its scoped variables and inputs (and, on a replayed path,
    /// what was recorded), written into its Call CONTAINER record.
    pub(super) fn start_container(&self, br: &mut Branch, act: &Activation, inputs: &Arc<PortValues>) -> ScopedData {
        let mut scoped = ScopedData::with_capacity(scoped_capacity(&act.state));
        let mut delta = self.delta();
        self.setup_scoped(&act.state, inputs, &mut scoped, delta.as_mut());
        self.restore_replayed(&act.path, &mut scoped, delta.as_mut());
        let mut call = self.call_record(br, act, CallType::Container, inputs.clone(), act.id);
        call.changes = delta.take().unwrap_or_default();
        self.record(br, call);
        scoped
    }

    /// A container ends with `outcome`: its outputs from the scoped data (a preempted one leaves preempted,
    /// one whose outputs cannot be read aborted, spec 5.4), then its Return CONTAINER record with `changes`,
    /// showing the outcome `recorded` says.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn end_container(
        &self,
        br: &mut Branch,
        act: &Activation,
        idx: &ContainerIndex,
        scoped: &ScopedData,
        mut outputs: PortValues,
        (outcome, recorded): (OutcomeId, Recorded),
        changes: Vec<ScopedChange>,
    ) -> (OutcomeId, PortValues) {
        let (outcome, shown) = match self.container_outputs(idx, scoped, &mut outputs, &act.path) {
            Ok(()) if act.preempted() => (OutcomeId::PREEMPTED, recorded.or(OutcomeId::PREEMPTED)),
            Ok(()) => (outcome, recorded.or(outcome)),
            // RAFCON compat (spec 5.4): the container's internal error aborts it, also when preempted.
            Err(e) => {
                put_error(&act.state.output_data_ports, &mut outputs, e);
                (OutcomeId::ABORTED, Some(OutcomeId::ABORTED))
            }
        };
        let outputs = Arc::new(outputs);
        let r = self.return_record(
            br,
            act,
            CallType::Container,
            outputs.clone(),
            outcome_of(&act.state, outcome),
            act.id,
            changes,
        );
        let r = NewRecord { kind: RecordKind::Return(CallType::Container, shown), ..r };
        self.record(br, r);
        (outcome, Arc::try_unwrap(outputs).unwrap_or_else(|a| (*a).clone()))
    }
}

/// The outcome a container's Return CONTAINER record shows (RAFCON compat, spec 5.13: the `final_outcome`
/// the state had when it wrote its `ReturnItem`, before a preemption set it to preempted).
#[derive(Clone, Copy, Debug)]
pub(super) enum Recorded {
    /// The outcome it ends with (concurrency states set it before they write the item).
    Final,
    /// The one it had chosen (a hierarchy: by a transition to its own outcome, or `None` when it was
    /// stopped or preempted before it chose one).
    Chosen(Option<OutcomeId>),
}

impl Recorded {
    fn or(self, last: OutcomeId) -> Option<OutcomeId> {
        match self {
            Recorded::Final => Some(last),
            Recorded::Chosen(o) => o,
        }
    }
}

/// Roughly how many entries a container run's scoped data gets: its scoped variables and inputs, and the
/// outputs of each child.
fn scoped_capacity(state: &State) -> usize {
    let own = state.input_data_ports.len() + state.scoped_variables().map_or(0, |v| v.len());
    own + state.children().map(|c| c.output_data_ports.len()).sum::<usize>()
}
