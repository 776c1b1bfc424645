//! Hierarchy states (spec 5.5): the decision loop that chooses, holds before and runs one child after
//! another, and what it keeps of the children it ran.

use super::data::put_error;
use super::outcome::outcome_of;
use super::{Branch, Extras, Finished, RunShared, scoped_capacity};
use crate::activation::{Activation, Join};
use crate::context::Previous;
use crate::control::Gate;
use crate::history::{History, RecordId};
use crate::index::{ContainerIndex, Target};
use crate::ports::PortValues;
use crate::scoped::ScopedData;
use crate::status::{CallType, LogLevel};
use rafcon_model::{OutcomeId, StateId, StatePath, Value};
use std::sync::Arc;
use std::sync::atomic::Ordering;

/// A child a hierarchy has run, for backward steps (built from the in-memory history at the first one).
pub(super) struct Done {
    pub(super) act: Arc<Activation>,
    pub(super) outcome: OutcomeId,
    pub(super) call: Option<RecordId>,
    pub(super) ret: Option<RecordId>,
}

/// Where a hierarchy's run stands: what the loop of [`RunShared::hierarchy_loop`] carries.
pub(super) struct Hier {
    pub(super) idx: Arc<ContainerIndex>,
    pub(super) seen: u64,
    pub(super) scoped: ScopedData,
    pub(super) custom: Option<StateId>,
    pub(super) last: Option<(Arc<Activation>, OutcomeId)>,
    /// The position of `last`'s state in `idx`, if it is a child of this version.
    pub(super) last_pos: Option<u32>,
    pub(super) last_error: Option<Value>,
    /// The children run and not taken back: `None` until the first backward step needs them.
    pub(super) done: Option<Vec<Done>>,
    /// Re-entered backwards (spec 5.12): it first holds at its end, whatever its last child led to.
    pub(super) at_end: bool,
}

impl RunShared {
    /// Hierarchy states (spec 5.5). `None`: stepped back past the first child (spec 5.12).
    pub(super) fn run_hierarchy(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        inputs: &Arc<PortValues>,
        outputs: PortValues,
    ) -> Option<(OutcomeId, PortValues)> {
        let seen = self.model_version.load(Ordering::Acquire);
        let idx = self.indices.get(&act.state);
        let mut scoped = ScopedData::with_capacity(scoped_capacity(&act.state));
        let mut delta = self.delta();
        self.setup_scoped(&act.state, inputs, &mut scoped, delta.as_mut());
        self.restore_replayed(&act.path, &mut scoped, delta.as_mut());
        let mut call = self.call_record(br, act, CallType::Container, inputs.clone(), act.id);
        call.changes = delta.take().unwrap_or_default();
        self.record(br, call);
        let custom = self.take_custom_start(&act.path);
        let h =
            Hier { idx, seen, scoped, custom, last: None, last_pos: None, last_error: None, done: None, at_end: false };
        self.hierarchy_loop(br, act, h, outputs)
    }

    /// The children a hierarchy run has run and not taken back, built from the history when first needed.
    pub(super) fn done_list<'h>(&self, h: &'h mut Hier, scope: u64) -> &'h mut Vec<Done> {
        h.done.get_or_insert_with(|| match &self.history {
            Some(hist) => Self::done_from_history(hist, scope),
            None => Vec::new(),
        })
    }

    pub(super) fn done_from_history(hist: &History, scope: u64) -> Vec<Done> {
        hist.executed_children(scope)
            .into_iter()
            .filter_map(|(call, ret)| {
                let ret = ret?;
                let outcome = ret.outcome()?.id;
                Some(Done {
                    act: Activation::new(call.activation, call.path.clone(), call.state.clone()),
                    outcome,
                    call: Some(call.id),
                    ret: Some(ret.id),
                })
            })
            .collect()
    }

    /// The decision loop of a hierarchy (spec 5.5 step 2), from wherever `h` stands.
    pub(super) fn hierarchy_loop(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        mut h: Hier,
        mut outputs: PortValues,
    ) -> Option<(OutcomeId, PortValues)> {
        let mut waiting_logged = false;
        // Set when the controller released this container from a hold: it decides anew.
        let mut released = false;
        // The child whose breakpoint held and was released: it starts without holding again.
        let mut breakpoint_passed: Option<Arc<StatePath>> = None;
        let final_outcome: OutcomeId = loop {
            if std::mem::take(&mut h.at_end) && self.controller.gate(act, None, false) == Gate::Released {
                // Re-entered backwards: held at its end (RAFCON's container without a next child).
                released = true;
                continue;
            }
            if self.refresh(act, &mut h.idx, &mut h.seen) {
                // Positions are those of the index they came from.
                h.last_pos = h.last.as_ref().and_then(|(prev, _)| h.idx.position(&prev.state.id));
            }
            let target = match (&h.custom, &h.last) {
                (Some(c), _) => Some(h.idx.position(c).map_or_else(|| Target::Stranger(c.clone()), Target::Child)),
                (None, None) => h.idx.start().cloned(),
                (None, Some((prev, oc))) => match h.last_pos {
                    Some(pos) => h.idx.transition_at(pos, *oc).cloned(),
                    None => h.idx.transition(&prev.state.id, *oc).cloned(),
                },
            };
            // RAFCON's `handle_execution_mode` (spec 5.10): pause, stepping, run-to and backward steps
            // happen here, before the next child (leaving on an outcome is no step, except backwards);
            // after a hold the successor is chosen anew, so edits made meanwhile take effect.
            let child_path = match &target {
                Some(Target::Child(pos)) => Some(Arc::new(act.path.child(&h.idx.child_at(*pos).id))),
                Some(Target::Stranger(id)) => Some(Arc::new(act.path.child(id))),
                _ => None,
            };
            // (Released at its end, where a re-entered container holds, it may step back from there.)
            let decide = child_path.is_some() || (matches!(target, Some(Target::Outcome(_))) && released);
            if decide {
                match self.controller.gate(act, child_path.as_ref(), released) {
                    Gate::Released => {
                        released = true;
                        continue;
                    }
                    // RAFCON compat (spec 5.5 step 2.4): a preempted container does not step back; it goes
                    // on as preempted (its preemption handler, or its end).
                    Gate::Back if act.preempted() => {}
                    Gate::Back => {
                        released = false;
                        breakpoint_passed = None;
                        if !self.step_back(br, act, &mut h) {
                            return self.leave_backwards(act);
                        }
                        continue;
                    }
                    Gate::Stop => {
                        // Run only the selected state: it is done, the run stops here.
                        self.request_stop();
                    }
                    Gate::Go => {}
                }
            }
            released = false;
            let (child_pos, child_id) = match target {
                Some(Target::Outcome(o)) => break o,
                Some(Target::Child(pos)) => (Some(pos), h.idx.child_at(pos).id.clone()),
                Some(Target::Stranger(id)) => (None, id),
                Some(Target::Nowhere) | None => {
                    match &h.last {
                        Some((_, oc)) if act.preempted() || oc.is_reserved() => {
                            break if *oc == OutcomeId::ABORTED { OutcomeId::ABORTED } else { OutcomeId::PREEMPTED };
                        }
                        _ if act.preempted() => break OutcomeId::PREEMPTED,
                        _ => {}
                    }
                    if !waiting_logged {
                        waiting_logged = true;
                        let what = match &h.last {
                            None => "it has no start state".to_string(),
                            Some((prev, oc)) => format!("outcome {oc} of child {:?} is not connected", prev.state.name),
                        };
                        self.log(
                            Some(&act.path),
                            LogLevel::WARNING,
                            format!("state {:?} waits for a transition: {what}", act.state.name),
                        );
                    }
                    if act.wait_for_change(self.config.wait_recheck) {
                        break OutcomeId::PREEMPTED;
                    }
                    continue;
                }
            };
            waiting_logged = false;
            let child = child_pos.map(|pos| h.idx.child_at(pos).clone());
            let child_path = child_path.unwrap_or_else(|| Arc::new(act.path.child(&child_id)));
            let mut child_inputs = match &child {
                Some(child) => self.child_inputs(&h.idx, child_pos, child, &h.scoped, &child_path),
                None => PortValues::new(),
            };
            // RAFCON compat (spec 5.9): the error of an aborted child goes to the next child only.
            if let (Some(e), Some(child)) = (&h.last_error, &child) {
                put_error(&child.input_data_ports, &mut child_inputs, e.clone());
            }
            let child_inputs = Arc::new(child_inputs);
            // RAFCON compat (spec 5.11): a breakpoint holds after the decision point, before the preemption
            // check, so that a stop there ends the container before the child starts.
            if let Some(child) = &child
                && breakpoint_passed.as_ref() != Some(&child_path)
            {
                let starting = (child.clone(), child_inputs.clone());
                let key = || self.breakpoint_key(&child_path);
                if self.controller.breakpoint(act, act.id, &child_path, key, starting) != Gate::Go {
                    released = true;
                    breakpoint_passed = Some(child_path);
                    continue;
                }
            }
            breakpoint_passed = None;
            // Preemption check (spec 5.5 step 2.4): a preempted container only goes on along `-2`
            // transitions (preemption handlers).
            let handler = h.last.as_ref().is_some_and(|(_, oc)| *oc == OutcomeId::PREEMPTED);
            if act.preempted() && !handler {
                break OutcomeId::PREEMPTED;
            }
            let Some(child) = child else {
                self.log(
                    Some(&act.path),
                    LogLevel::ERROR,
                    format!(
                        "state {:?} has a transition to {child_id:?}, which is not one of its children",
                        act.state.name
                    ),
                );
                break OutcomeId::ABORTED;
            };
            h.custom = None;
            let child_act = self.new_activation(child_path, child.clone());
            if !act.join_child(&child_act, if handler { Join::Handler } else { Join::Normal }) {
                break OutcomeId::PREEMPTED;
            }
            let previous = Some(match &h.last {
                Some((p, oc)) => Previous::Finished(p.clone(), *oc),
                None => Previous::Running(act.clone()),
            });
            if let Some((prev, _)) = &h.last {
                self.set_inactive(prev);
            }
            let r = self.call_record(br, &child_act, CallType::Execute, child_inputs.clone(), act.id);
            let call = self.record(br, r);
            let run_only_above = self.controller.run_only_above(&child_act.path);
            let done = self.run_activation(
                br,
                &child_act,
                Some(act),
                child_inputs,
                Self::output_defaults(&child),
                Extras { previous, ..Extras::default() },
            );
            act.leave_child(&child_act);
            if done.backed {
                // The child stepped back past its own first child: this container goes on backwards.
                if let (Some(hist), Some(c)) = (&self.history, call) {
                    hist.mark_undone(&[c]);
                }
                let done = self.done_list(&mut h, act.id);
                let Some(prev) = done.last().map(|d| (d.act.clone(), d.outcome)) else {
                    return self.leave_backwards(act);
                };
                h.last_pos = h.idx.position(&prev.0.state.id);
                h.last = Some(prev);
                h.last_error = None;
                continue;
            }
            if run_only_above {
                // RAFCON compat (spec 5.10): run only: the selected state below has run; this container
                // leaves right after its child on the path, without taking its outputs (nor recording its
                // return), and the run stops.
                h.last = Some((child_act, done.outcome));
                self.request_stop();
                break OutcomeId::PREEMPTED;
            }
            self.child_finished(br, act, &mut h, child_act, child_pos, call, done);
        };
        if let Some((prev, _)) = &h.last {
            self.set_inactive(prev);
        }
        if let Some(e) = h.last_error {
            put_error(&act.state.output_data_ports, &mut outputs, e);
        }
        let final_outcome = match self.container_outputs(&h.idx, &h.scoped, &mut outputs, &act.path) {
            Ok(()) if act.preempted() => OutcomeId::PREEMPTED,
            Ok(()) => final_outcome,
            // RAFCON compat (spec 5.4): the container's internal error aborts it, also when preempted.
            Err(e) => {
                put_error(&act.state.output_data_ports, &mut outputs, e);
                OutcomeId::ABORTED
            }
        };
        let outputs_arc = Arc::new(outputs);
        let r = self.return_record(
            br,
            act,
            CallType::Container,
            outputs_arc.clone(),
            outcome_of(&act.state, final_outcome),
            act.id,
            Vec::new(),
        );
        self.record(br, r);
        Some((final_outcome, Arc::try_unwrap(outputs_arc).unwrap_or_else(|a| (*a).clone())))
    }

    /// A hierarchy stepped back past its first child leaves backwards (spec 5.12): its Call CONTAINER
    /// record is taken back too; no outcome, no outputs.
    pub(super) fn leave_backwards(&self, act: &Activation) -> Option<(OutcomeId, PortValues)> {
        if let Some(hist) = &self.history
            && let Some(c) = hist.container_call(act.id)
        {
            hist.mark_undone(&[c.id]);
        }
        None
    }

    /// A child of a hierarchy finished: its outputs go into the scoped data, its `Return EXECUTE` is
    /// written, and it becomes the state whose outcome selects the next.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn child_finished(
        &self,
        br: &mut Branch,
        act: &Arc<Activation>,
        h: &mut Hier,
        child_act: Arc<Activation>,
        pos: Option<u32>,
        call: Option<RecordId>,
        done: Finished,
    ) {
        let child = child_act.state.clone();
        h.last_error = if done.outcome == OutcomeId::ABORTED { done.outputs.error.clone() } else { None };
        let mut delta = self.delta();
        self.merge_outputs(&h.idx, pos, &child, &done.outputs, &mut h.scoped, delta.as_mut(), &child_act.path);
        let r = self.return_record(
            br,
            &child_act,
            CallType::Execute,
            done.outputs.clone(),
            outcome_of(&child, done.outcome),
            act.id,
            delta.unwrap_or_default(),
        );
        let ret = self.record(br, r);
        if let Some(list) = h.done.as_mut() {
            list.push(Done { act: child_act.clone(), outcome: done.outcome, call, ret });
        }
        h.last = Some((child_act, done.outcome));
        h.last_pos = pos;
    }
}
