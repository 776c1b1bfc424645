//! Backward steps (spec 5.12): a hierarchy's last child taken back, a container re-entered at its end, a
//! concurrency state in every branch at once.

use super::collector::{BranchDone, Collector};
use super::concurrency::{BranchChild, BranchJob, Semantics};
use super::hierarchy::Hier;
use super::outcome::outcome_of;
use super::{Branch, Finished, RunShared};
use crate::activation::{Activation, Join};
use crate::events::EventKind;
use crate::history::{History, Record, RecordId};
use crate::index::ContainerIndex;
use crate::ports::PortValues;
use crate::scoped::ScopedData;
use crate::status::{CallType, LogLevel, StateStatus};
use rafcon_model::{OutcomeId, StateKind};
use std::sync::Arc;
use std::sync::atomic::Ordering;

/// What stepping a child back did.
pub(super) enum Back {
    /// The child was taken back.
    Backed,
    /// A re-entered container went forward again, to its end.
    Forward(Finished),
}

impl RunShared {
    /// One backward step of a hierarchy at its decision point: its last child is taken back. `false`: it
    /// had none left (or took back its first), so it leaves backwards too.
    pub(super) fn step_back(self: &Arc<Self>, br: &mut Branch, act: &Arc<Activation>, h: &mut Hier) -> bool {
        let Some(hist) = self.history.clone().filter(|h| h.keeps_records()) else {
            self.log(
                Some(&act.path),
                LogLevel::ERROR,
                "stepping backwards needs the in-memory execution history".into(),
            );
            return true;
        };
        let Some(d) = self.done_list(h, act.id).pop() else { return false };
        if let Some((prev, _)) = &h.last {
            self.set_inactive(prev);
        }
        let ret = d.ret.and_then(|id| hist.get(id));
        if let Some(r) = &ret {
            hist.mark_undone(&[r.id]);
        }
        // RAFCON compat (spec 5.12): the child runs backwards on the scoped data its Return EXECUTE record
        // holds (as it was after the child ran); then the data is restored to what it was before.
        let child = Activation::new(d.act.id, d.act.path.clone(), d.act.state.clone());
        act.join_child(&child, Join::Normal);
        let back = self.run_back(br, act, &h.idx, &h.scoped, &child);
        act.leave_child(&child);
        if let Some(r) = &ret {
            h.scoped.revert(&r.changes);
        }
        match back {
            Back::Backed => {
                if let Some(c) = d.call {
                    hist.mark_undone(&[c]);
                }
                let list = self.done_list(h, act.id);
                let last = list.last().map(|d| (d.act.clone(), d.outcome));
                h.last_pos = last.as_ref().and_then(|(a, _)| h.idx.position(&a.state.id));
                h.last = last;
                h.last_error = None;
                h.custom = None;
                h.taken_back = Some((d.act.clone(), d.outcome));
                h.last.is_some()
            }
            Back::Forward(done) => {
                let pos = h.idx.position(&child.state.id);
                self.child_finished(br, act, h, child, pos, d.call, done);
                true
            }
        }
    }

    /// Runs a finished child of `parent` backwards: an execution state's `backward_execute` (RAFCON compat:
    /// with inputs computed from `scoped` and its output defaults), a container re-entered at its end to
    /// step back through its children (a concurrency state in every branch at once). `child` is a new
    /// activation of the child (with the id of its finished one), joined to `parent` by the caller, so that
    /// it is seen running from the start.
    pub(super) fn run_back(
        self: &Arc<Self>,
        br: &mut Branch,
        parent: &Arc<Activation>,
        idx: &ContainerIndex,
        scoped: &ScopedData,
        child: &Arc<Activation>,
    ) -> Back {
        let state = child.state.clone();
        let inputs = || self.child_inputs(idx, idx.position(&state.id), &state, scoped, &child.path);
        match &state.kind {
            StateKind::Execution { .. } | StateKind::Decider { .. } => {
                child.set_status(StateStatus::Active);
                self.backward_script(child, parent, &inputs(), Self::output_defaults(&state));
                child.set_status(StateStatus::Inactive);
                Back::Backed
            }
            StateKind::Hierarchy(_) => self.reenter(br, parent, child),
            StateKind::PreemptiveConcurrency(_) | StateKind::BarrierConcurrency(_) => {
                self.reenter_concurrency(br, parent, child)
            }
            StateKind::Library(lib) => {
                let Some(content) = lib.content.clone() else { return Back::Backed };
                // The library state is re-entered with its content (they share the activation id).
                child.set_status(StateStatus::Active);
                let inner = Activation::new(child.id, Arc::new(child.path.child(&content.id)), content.clone());
                child.join_child(&inner, Join::Inherit);
                let back = match &content.kind {
                    StateKind::Hierarchy(_) => self.reenter(br, child, &inner),
                    StateKind::PreemptiveConcurrency(_) | StateKind::BarrierConcurrency(_) => {
                        self.reenter_concurrency(br, child, &inner)
                    }
                    _ => {
                        self.backward_script(&inner, child, &inputs(), Self::output_defaults(&state));
                        Back::Backed
                    }
                };
                child.leave_child(&inner);
                match back {
                    Back::Backed => {
                        child.set_status(StateStatus::Inactive);
                        self.emit(EventKind::SteppedBack { path: child.path.clone(), state: state.clone() });
                        Back::Backed
                    }
                    Back::Forward(done) => {
                        self.left_again(child, parent, &done);
                        Back::Forward(done)
                    }
                }
            }
        }
    }

    /// A re-entered state that went forward again to its end: it is left as after a forward run.
    pub(super) fn left_again(&self, act: &Activation, parent: &Activation, done: &Finished) {
        act.set_status(StateStatus::WaitForNextState);
        self.emit(EventKind::StateLeft {
            activation: act.id,
            path: act.path.clone(),
            state: act.state.clone(),
            outcome: outcome_of(&act.state, done.outcome),
            outputs: done.outputs.clone(),
        });
        self.controller.finished(act, Some(parent.id));
    }

    /// Re-enters a finished hierarchy backwards (`act`: its new activation, joined to `parent`): its scoped
    /// data and children as they were at its end, holding at its decision point, from where it steps back
    /// (or, on a forward command, runs on).
    pub(super) fn reenter(self: &Arc<Self>, br: &mut Branch, parent: &Arc<Activation>, act: &Arc<Activation>) -> Back {
        let Some(hist) = self.history.clone() else { return Back::Backed };
        act.set_status(StateStatus::ExecuteChildren);
        self.emit(EventKind::SteppedBack { path: act.path.clone(), state: act.state.clone() });
        let scoped = match hist.container_return(act.id) {
            Some(ret) => {
                hist.mark_undone(&[ret.id]);
                hist.scoped_data_at(act.id, ret.id)
            }
            None => ScopedData::new(),
        };
        let done = Self::done_from_history(&hist, act.id);
        let last = done.last().map(|d| (d.act.clone(), d.outcome));
        let idx = self.indices.get(&act.state);
        let last_pos = last.as_ref().and_then(|(a, _)| idx.position(&a.state.id));
        let h = Hier {
            idx,
            seen: self.model_version.load(Ordering::Acquire),
            scoped,
            custom: None,
            last,
            last_pos,
            last_error: None,
            done: Some(done),
            at_end: true,
            taken_back: None,
        };
        let result = self.hierarchy_loop(br, act, h, Self::output_defaults(&act.state));
        match result {
            None => {
                act.set_status(StateStatus::Inactive);
                self.emit(EventKind::SteppedBack { path: act.path.clone(), state: act.state.clone() });
                Back::Backed
            }
            Some((outcome, outputs)) => {
                let done = Finished::new(outcome, Arc::new(outputs));
                self.left_again(act, parent, &done);
                Back::Forward(done)
            }
        }
    }

    /// Re-enters a finished concurrency state backwards (spec 5.12): its scoped data as at its end, and every
    /// branch run backwards on its own thread, as RAFCON does: an execution state at once, a container
    /// re-entered at its end, where it holds; each further backward step then takes back one state per
    /// branch. Once every branch is taken back, the concurrency state is left backwards. A forward command
    /// meanwhile lets the holding branches go on to their end, runs the branches taken back again, and ends
    /// the concurrency state as after a forward run (RAFCON fails there with an internal error).
    pub(super) fn reenter_concurrency(
        self: &Arc<Self>,
        br: &mut Branch,
        parent: &Arc<Activation>,
        act: &Arc<Activation>,
    ) -> Back {
        let Some(hist) = self.history.clone() else { return Back::Backed };
        let kind = Semantics::of(&act.state);
        act.set_status(StateStatus::ExecuteChildren);
        self.emit(EventKind::SteppedBack { path: act.path.clone(), state: act.state.clone() });
        let end = match hist.container_return(act.id) {
            Some(ret) => {
                hist.mark_undone(&[ret.id]);
                Arc::new(hist.scoped_data_at(act.id, ret.id))
            }
            None => Arc::new(ScopedData::new()),
        };
        let idx = self.indices.get(&act.state);
        let stepped = self.branches_back(act, &hist, &idx, end, kind);
        let conc = hist.concurrency_record(act.id);
        if stepped.results.iter().all(taken_back) {
            let call = hist.container_call(act.id);
            let ids: Vec<RecordId> = conc.into_iter().chain(call.map(|c| c.id)).collect();
            hist.mark_undone(&ids);
            act.set_status(StateStatus::Inactive);
            self.emit(EventKind::SteppedBack { path: act.path.clone(), state: act.state.clone() });
            return Back::Backed;
        }
        let mut cbr = Branch { last: conc };
        let Some((outcome, outputs)) = self.forward_again(&mut cbr, act, &hist, idx, stepped, kind) else {
            return Back::Backed;
        };
        br.last = cbr.last;
        let done = Finished::new(outcome, Arc::new(outputs));
        self.left_again(act, parent, &done);
        Back::Forward(done)
    }

    /// Every branch of re-entered concurrency state `act` runs backwards on its own thread (on the scoped
    /// data `end` the state ended with), joined as in a forward run: a branch taken back loses its Call
    /// EXECUTE record then.
    fn branches_back(
        self: &Arc<Self>,
        act: &Arc<Activation>,
        hist: &History,
        idx: &Arc<ContainerIndex>,
        end: Arc<ScopedData>,
        kind: Semantics,
    ) -> SteppedBranches {
        let branches = hist.executed_children(act.id);
        let mut jobs = Vec::with_capacity(branches.len());
        for (call, ret) in &branches {
            if let Some(r) = ret {
                hist.mark_undone(&[r.id]);
            }
            // Joined now, so that the branch is seen running before its thread starts.
            let child = Activation::new(call.activation, call.path.clone(), call.state.clone());
            act.join_child(&child, Join::Inherit);
            let (me, c, parent, idx, end) = (self.clone(), child.clone(), act.clone(), idx.clone(), end.clone());
            let run = move |cbr: &mut Branch| match me.run_back(cbr, &parent, &idx, &end, &c) {
                Back::Backed => {
                    // Taken back: it waits for the others, like a finished branch.
                    c.set_status(StateStatus::WaitForNextState);
                    Finished { outcome: OutcomeId::PREEMPTED, outputs: Arc::default(), backed: true }
                }
                Back::Forward(done) => done,
            };
            let first = ret.as_ref().map_or(call.id, |r| r.id);
            jobs.push(BranchJob { act: child, first: Some(first), run: Box::new(run) });
        }
        let n = jobs.len();
        let reentered: Vec<Arc<Activation>> = jobs.iter().map(|j| j.act.clone()).collect();
        let collector = self.spawn_branches(act, jobs, kind.in_arrival_order());
        let mut results: Vec<Option<BranchDone>> = (0..n).map(|_| None).collect();
        for _ in 0..n {
            let (i, done) = collector.take();
            if done.0.backed {
                act.leave_child(&reentered[i]);
                hist.mark_undone(&[branches[i].0.id]);
            }
            results[i] = Some(done);
        }
        SteppedBranches { branches, reentered, results, order: collector.order() }
    }

    /// A forward command while a re-entered concurrency state's branches were stepped back: the branches
    /// taken back run again from the scoped data the state started with (preempted at once in a preemptive
    /// state, where a branch has finished already), and the state ends as after a forward run, every result
    /// in one collector, those that went on first.
    fn forward_again(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        hist: &History,
        idx: Arc<ContainerIndex>,
        stepped: SteppedBranches,
        kind: Semantics,
    ) -> Option<(OutcomeId, PortValues)> {
        let SteppedBranches { branches, reentered, mut results, order } = stepped;
        let scoped = match hist.container_call(act.id) {
            Some(call) => hist.scoped_data_at(act.id, call.id),
            None => ScopedData::new(),
        };
        let mut children = Vec::with_capacity(branches.len());
        let mut again = Vec::new();
        let mut again_at = Vec::new();
        for (i, (call, _)) in branches.iter().enumerate() {
            let state = call.state.clone();
            let pos = idx.position(&state.id).unwrap_or(0);
            if !taken_back(&results[i]) {
                children.push(BranchChild { state, pos, act: reentered[i].clone(), first: Some(call.id) });
                continue;
            }
            let path = call.path.clone();
            let inputs = Arc::new(self.child_inputs(&idx, Some(pos), &state, &scoped, &path));
            let child_act = self.new_activation(path, state.clone());
            act.join_child(&child_act, Join::Inherit);
            let mut cbr = Branch { last: results[i].as_ref().and_then(|(_, l)| *l) };
            let r = self.call_record(&cbr, &child_act, CallType::Execute, inputs.clone(), act.id);
            self.record(&mut cbr, r);
            again.push(self.forward_job(act, &child_act, inputs, cbr.last));
            again_at.push(i);
            children.push(BranchChild { state, pos, act: child_act, first: cbr.last });
        }
        if kind == Semantics::Preemptive {
            let acts: Vec<Arc<Activation>> = again.iter().map(|j| j.act.clone()).collect();
            Activation::preempt_all(&acts);
        }
        let again_n = again.len();
        let again_collector = self.spawn_branches(act, again, true);
        again_collector.wait_count(again_n);
        let all = Arc::new(Collector::new(branches.len(), kind.in_arrival_order(), act.clone()));
        let went_on: Vec<usize> = order.into_iter().filter(|&i| !taken_back(&results[i])).collect();
        for i in went_on {
            if let Some((done, last)) = results[i].take() {
                all.put(i, done, last, None);
            }
        }
        for _ in 0..again_n {
            let (k, (done, last)) = again_collector.take();
            all.put(again_at[k], done, last, None);
        }
        let outputs = Self::output_defaults(&act.state);
        self.finish_concurrency(br, act, idx, scoped, &children, &all, outputs, kind)
    }
}

/// The branches of a re-entered concurrency state after their backward step.
struct SteppedBranches {
    /// Each branch's Call EXECUTE record and its Return EXECUTE record, in child order.
    branches: Vec<(Record, Option<Record>)>,
    /// Each branch's activation of the backward step.
    reentered: Vec<Arc<Activation>>,
    /// Each branch's result: taken back, or gone forward to its end.
    results: Vec<Option<BranchDone>>,
    /// The order the branches reported in.
    order: Vec<usize>,
}

/// Whether a branch was taken back (or has no result).
fn taken_back(r: &Option<BranchDone>) -> bool {
    r.as_ref().is_none_or(|(f, _)| f.backed)
}
