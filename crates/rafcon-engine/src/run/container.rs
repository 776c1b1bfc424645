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
    /// one whose outputs cannot be read aborted, spec 5.4), then its Return CONTAINER record with `changes`.
    /// RAFCON compat (spec 5.13): the record shows the outcome the container had `chosen` (by a transition,
    /// or as preempted or aborted when no transition led on), `None` if it ended before choosing one (stopped
    /// or preempted at a decision point, a barrier preempted before its decider ran): RAFCON's `ReturnItem`
    /// copies `final_outcome` before a preemption sets it to preempted.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn end_container(
        &self,
        br: &mut Branch,
        act: &Activation,
        idx: &ContainerIndex,
        scoped: &ScopedData,
        mut outputs: PortValues,
        (outcome, chosen): (OutcomeId, Option<OutcomeId>),
        changes: Vec<ScopedChange>,
    ) -> (OutcomeId, PortValues) {
        let (outcome, shown) = match self.container_outputs(idx, scoped, &mut outputs, &act.path) {
            Ok(()) if act.preempted() => (OutcomeId::PREEMPTED, chosen),
            Ok(()) => (outcome, chosen),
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

/// Roughly how many entries a container run's scoped data gets: its scoped variables and inputs, and the
/// outputs of each child.
fn scoped_capacity(state: &State) -> usize {
    let own = state.input_data_ports.len() + state.scoped_variables().map_or(0, |v| v.len());
    own + state.children().map(|c| c.output_data_ports.len()).sum::<usize>()
}
