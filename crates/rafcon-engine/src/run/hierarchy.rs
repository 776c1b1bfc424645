//! Hierarchy states (spec 5.5): the decision loop that chooses, holds before and runs one child after
//! another, and what it keeps of the children it ran.

use super::data::put_error;
use super::outcome::outcome_of;
use super::{Branch, Extras, Finished, RunShared};
use crate::activation::{Activation, Join};
use crate::context::Previous;
use crate::control::Gate;
use crate::history::{History, RecordId};
use crate::index::{ContainerIndex, Target};
use crate::ports::PortValues;
use crate::scoped::ScopedData;
use crate::status::{CallType, LogLevel};
use rafcon_model::{OutcomeId, State, StateId, StatePath, Value};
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
    /// The child the last backward step took back, with the outcome it had run to (RAFCON's `last_child`).
    pub(super) taken_back: Option<(Arc<Activation>, OutcomeId)>,
}

/// What the decision loop carries from one pass to the next besides [`Hier`].
#[derive(Default)]
struct Deciding {
    /// The "waits for a transition" warning was logged.
    waiting_logged: bool,
    /// Set when the controller released this container from a hold: it decides anew.
    released: bool,
    /// The child whose breakpoint held and was released: it starts without holding again.
    breakpoint_passed: Option<Arc<StatePath>>,
}

/// How a pass of the decision loop ends.
enum Flow {
    /// Decide again.
    Next,
    /// Leave by this outcome.
    Leave(OutcomeId),
    /// Leave preempted before an outcome was chosen (stopped or preempted at a decision point, or while
    /// waiting for a transition): RAFCON's Return CONTAINER item then has no outcome (spec 5.13).
    Stopped,
    /// Stepped back past the first child: leave backwards.
    Backwards,
}

/// The child chosen to run next.
struct Next {
    state: Arc<State>,
    /// Its position in the index (`None`: not a child of this version).
    pos: Option<u32>,
    path: Arc<StatePath>,
    inputs: Arc<PortValues>,
    /// Run as a preemption handler (reached by a `-2` transition).
    handler: bool,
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
        let scoped = self.start_container(br, act, inputs);
        let custom = self.take_custom_start(&act.path);
        let h = Hier {
            idx,
            seen,
            scoped,
            custom,
            last: None,
            last_pos: None,
            last_error: None,
            done: None,
            at_end: false,
            taken_back: None,
        };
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
        let mut d = Deciding::default();
        let final_outcome = loop {
            match self.hierarchy_step(br, act, &mut h, &mut d) {
                Flow::Next => continue,
                Flow::Leave(outcome) => break (outcome, Some(outcome)),
                Flow::Stopped => break (OutcomeId::PREEMPTED, None),
                Flow::Backwards => return self.leave_backwards(act),
            }
        };
        if let Some((prev, _)) = &h.last {
            self.set_inactive(prev);
        }
        if let Some(e) = h.last_error {
            put_error(&act.state.output_data_ports, &mut outputs, e);
        }
        Some(self.end_container(br, act, &h.idx, &h.scoped, outputs, final_outcome, Vec::new()))
    }

    /// One pass of the decision loop: the next child chosen, held before where the controller says, run.
    fn hierarchy_step(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        h: &mut Hier,
        d: &mut Deciding,
    ) -> Flow {
        if std::mem::take(&mut h.at_end) && self.controller.gate(act, None, false) == Gate::Released {
            // Re-entered backwards: held at its end (RAFCON's container without a next child).
            d.released = true;
            return Flow::Next;
        }
        let (target, child_path) = self.next_target(act, h);
        // (Released at its end, where a re-entered container holds, it may step back from there.)
        let decide = child_path.is_some() || (matches!(target, Some(Target::Outcome(_))) && d.released);
        if decide && let Some(flow) = self.decision_point(br, act, h, d, child_path.as_ref()) {
            return flow;
        }
        d.released = false;
        let (target, child_path) = match h.taken_back.take() {
            Some(back) => self.successor_of_taken_back(act, h, back).unwrap_or((target, child_path)),
            None => (target, child_path),
        };
        let (child_pos, child_id) = match target {
            Some(Target::Outcome(o)) => return Flow::Leave(o),
            Some(Target::Child(pos)) => (Some(pos), h.idx.child_at(pos).id.clone()),
            Some(Target::Stranger(id)) => (None, id),
            Some(Target::Nowhere) | None => return self.no_transition(act, h, d),
        };
        d.waiting_logged = false;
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
            && d.breakpoint_passed.as_ref() != Some(&child_path)
        {
            let starting = (child.clone(), child_inputs.clone());
            let key = || self.breakpoint_key(&child_path);
            if self.controller.breakpoint(act, act.id, &child_path, key, starting) != Gate::Go {
                d.released = true;
                d.breakpoint_passed = Some(child_path);
                return Flow::Next;
            }
        }
        d.breakpoint_passed = None;
        // Preemption check (spec 5.5 step 2.4): a preempted container only goes on along `-2`
        // transitions (preemption handlers).
        let handler = h.last.as_ref().is_some_and(|(_, oc)| *oc == OutcomeId::PREEMPTED);
        if act.preempted() && !handler {
            return Flow::Stopped;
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
            return Flow::Leave(OutcomeId::ABORTED);
        };
        h.custom = None;
        let next = Next { state: child, pos: child_pos, path: child_path, inputs: child_inputs, handler };
        self.run_child(br, act, h, next)
    }

    /// RAFCON compat (spec 5.12): going forward after a backward step, a hierarchy re-checks where its last
    /// child led — and its last child is the one taken back, so the run goes on with that child's successor
    /// (it is skipped). Only when that successor is a sibling: one leading to the container's own outcome
    /// makes RAFCON run the container inside itself, so there the child taken back runs again.
    fn successor_of_taken_back(
        &self,
        act: &Activation,
        h: &mut Hier,
        (back, outcome): (Arc<Activation>, OutcomeId),
    ) -> Option<(Option<Target>, Option<Arc<StatePath>>)> {
        let pos = h.idx.position(&back.state.id)?;
        let Some(Target::Child(next)) = h.idx.transition_at(pos, outcome).cloned() else { return None };
        let path = Arc::new(act.path.child(&h.idx.child_at(next).id));
        h.last = Some((back, outcome));
        h.last_pos = Some(pos);
        h.last_error = None;
        Some((Some(Target::Child(next)), Some(path)))
    }

    /// Where the current transitions lead from where `h` stands (the model re-read if it changed), and the
    /// path of the child they lead to.
    fn next_target(&self, act: &Activation, h: &mut Hier) -> (Option<Target>, Option<Arc<StatePath>>) {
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
        let child_path = match &target {
            Some(Target::Child(pos)) => Some(Arc::new(act.path.child(&h.idx.child_at(*pos).id))),
            Some(Target::Stranger(id)) => Some(Arc::new(act.path.child(id))),
            _ => None,
        };
        (target, child_path)
    }

    /// RAFCON's `handle_execution_mode` (spec 5.10): pause, stepping, run-to and backward steps happen here,
    /// before the next child (leaving on an outcome is no step, except backwards); after a hold the
    /// successor is chosen anew, so edits made meanwhile take effect. `None`: go on to the child.
    fn decision_point(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        h: &mut Hier,
        d: &mut Deciding,
        child_path: Option<&Arc<StatePath>>,
    ) -> Option<Flow> {
        match self.controller.gate(act, child_path, d.released) {
            Gate::Released => {
                d.released = true;
                Some(Flow::Next)
            }
            // RAFCON compat (spec 5.5 step 2.4): a preempted container does not step back; it goes on as
            // preempted (its preemption handler, or its end).
            Gate::Back if act.preempted() => None,
            Gate::Back => {
                d.released = false;
                d.breakpoint_passed = None;
                Some(if self.step_back(br, act, h) { Flow::Next } else { Flow::Backwards })
            }
            Gate::Stop => {
                // Run only the selected state: it is done, the run stops here.
                self.request_stop();
                None
            }
            Gate::Go => None,
        }
    }

    /// No transition leads on: a preempted or failed container leaves, any other waits until an edit
    /// connects one (said once in the log).
    fn no_transition(&self, act: &Activation, h: &Hier, d: &mut Deciding) -> Flow {
        match &h.last {
            Some((_, oc)) if act.preempted() || oc.is_reserved() => {
                return Flow::Leave(if *oc == OutcomeId::ABORTED { OutcomeId::ABORTED } else { OutcomeId::PREEMPTED });
            }
            _ if act.preempted() => return Flow::Leave(OutcomeId::PREEMPTED),
            _ => {}
        }
        if !d.waiting_logged {
            d.waiting_logged = true;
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
        if act.wait_for_change(self.config.wait_recheck) { Flow::Stopped } else { Flow::Next }
    }

    /// Runs the chosen child with its Call EXECUTE record, then takes its result (or its backward step).
    fn run_child(self: &Arc<Self>, br: &mut Branch, act: &Arc<Activation>, h: &mut Hier, next: Next) -> Flow {
        let Next { state: child, pos: child_pos, path: child_path, inputs: child_inputs, handler } = next;
        let child_act = self.new_activation(child_path, child.clone());
        if !act.join_child(&child_act, if handler { Join::Handler } else { Join::Normal }) {
            return Flow::Stopped;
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
            let done = self.done_list(h, act.id);
            let Some(prev) = done.last().map(|d| (d.act.clone(), d.outcome)) else {
                return Flow::Backwards;
            };
            h.last_pos = h.idx.position(&prev.0.state.id);
            h.last = Some(prev);
            h.last_error = None;
            return Flow::Next;
        }
        if run_only_above {
            // RAFCON compat (spec 5.10): run only: the selected state below has run; this container
            // leaves right after its child on the path, without taking its outputs (nor recording its
            // return), and the run stops.
            h.last = Some((child_act, done.outcome));
            self.request_stop();
            return Flow::Stopped;
        }
        self.child_finished(br, act, h, child_act, child_pos, call, done);
        Flow::Next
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
