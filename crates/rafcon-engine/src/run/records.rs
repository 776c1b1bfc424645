//! The history records a run writes (spec 5.13): each goes into the in-memory history and to the record
//! consumer, and becomes the last record of the branch that wrote it.

use super::{Branch, RunShared};
use crate::activation::Activation;
use crate::history::{NewRecord, RecordId, RecordKind};
use crate::ports::PortValues;
use crate::scoped::ScopedChange;
use crate::status::CallType;
use rafcon_model::Outcome;
use std::sync::Arc;

impl RunShared {
    pub(super) fn record(&self, br: &mut Branch, r: NewRecord) -> Option<RecordId> {
        let h = self.history.as_ref()?;
        let id = h.push(r);
        br.last = Some(id);
        Some(id)
    }

    pub(super) fn delta(&self) -> Option<Vec<ScopedChange>> {
        self.history.as_ref().map(|_| Vec::new())
    }

    pub(super) fn call_record(
        &self,
        br: &Branch,
        act: &Activation,
        ct: CallType,
        data: Arc<PortValues>,
        scope: u64,
    ) -> NewRecord {
        NewRecord {
            prev: br.last,
            kind: RecordKind::Call(ct),
            path: act.path.clone(),
            state: act.state.clone(),
            activation: act.id,
            data,
            scope,
            changes: Vec::new(),
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn return_record(
        &self,
        br: &Branch,
        act: &Activation,
        ct: CallType,
        data: Arc<PortValues>,
        outcome: Outcome,
        scope: u64,
        changes: Vec<ScopedChange>,
    ) -> NewRecord {
        NewRecord {
            prev: br.last,
            kind: RecordKind::Return(ct, Some(outcome.id)),
            path: act.path.clone(),
            state: act.state.clone(),
            activation: act.id,
            data,
            scope,
            changes,
        }
    }
}
