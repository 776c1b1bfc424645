//! Concurrency states: preemptive (spec 5.6: the first branch to finish decides, the others are
//! preempted) and barrier (spec 5.7: every branch finishes, then the decider decides), each branch on a
//! thread of the engine's pool.

use super::collector::{Collector, Slot};
use super::data::put_error;
use super::outcome::outcome_of;
use super::{Branch, Extras, Finished, RunShared, panic_message};
use crate::activation::{Activation, Join};
use crate::context::{BranchResult, DeciderInfo};
use crate::history::{NewRecord, RecordId, RecordKind};
use crate::index::{ContainerIndex, Target};
use crate::ports::PortValues;
use crate::scoped::{ScopedChange, ScopedData};
use crate::status::{CallType, LogLevel};
use rafcon_model::{OutcomeId, State, StateId, StateKind, Value};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::Ordering;

/// Which of the two semantics a concurrency state has; everything else its branches share.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Semantics {
    /// Spec 5.6: the branches race; the first to finish preempts its siblings and decides the outcome.
    /// Results are joined in child order.
    Preemptive,
    /// Spec 5.7: every branch (but the decider) runs to its end; then the decider decides. Results are
    /// joined in the order the branches finished.
    Barrier,
}

impl Semantics {
    pub(super) fn of(state: &State) -> Semantics {
        match state.kind {
            StateKind::BarrierConcurrency(_) => Semantics::Barrier,
            _ => Semantics::Preemptive,
        }
    }

    /// Results are taken as the branches finish (barrier), else in child order (preemptive).
    pub(super) fn in_arrival_order(self) -> bool {
        self == Semantics::Barrier
    }
}

/// Who decides a concurrency state's outcome: that state's id, its outcome and its error.
type Decision = (StateId, OutcomeId, Option<Value>);

/// A child of a concurrency state, as its end sees it.
pub(super) struct BranchChild {
    pub(super) state: Arc<State>,
    pub(super) pos: u32,
    pub(super) act: Arc<Activation>,
    pub(super) first: Option<RecordId>,
}

/// What one branch thread does (a forward run, or a backward step into it), given its history position.
pub(super) struct BranchJob {
    pub(super) act: Arc<Activation>,
    pub(super) first: Option<RecordId>,
    pub(super) run: Box<dyn FnOnce(&mut Branch) -> Finished + Send>,
}

impl RunShared {
    /// Preemptive (spec 5.6) and barrier (spec 5.7) concurrency states. `None`: a branch stepped back past
    /// its first state (spec 5.12).
    pub(super) fn run_concurrency(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        inputs: &Arc<PortValues>,
        outputs: PortValues,
    ) -> Option<(OutcomeId, PortValues)> {
        let kind = Semantics::of(&act.state);
        let idx = self.indices.get(&act.state);
        let scoped = self.start_container(br, act, inputs);
        let conc = self.concurrency_record(br, act);
        let (children, jobs) = self.start_branches(act, &idx, &scoped, conc, kind);
        let collector = match kind {
            Semantics::Preemptive => self.race_branches(act, jobs),
            Semantics::Barrier => self.spawn_branches(act, jobs, kind.in_arrival_order()),
        };
        br.last = conc;
        self.finish_concurrency(br, act, idx, scoped, &children, &collector, outputs, kind)
    }

    /// The ConcurrencyItem record the branches' sub-histories hang from.
    fn concurrency_record(&self, br: &mut Branch, act: &Activation) -> Option<RecordId> {
        self.record(
            br,
            NewRecord {
                prev: br.last,
                kind: RecordKind::Concurrency(Vec::new()),
                path: act.path.clone(),
                state: act.state.clone(),
                activation: act.id,
                data: Arc::new(PortValues::new()),
                scope: 0,
                changes: Vec::new(),
            },
        )
    }

    /// Every child (a barrier state's decider waits) gets its inputs and its Call EXECUTE record, and a job
    /// for its thread.
    fn start_branches(
        self: &Arc<Self>,
        act: &Arc<Activation>,
        idx: &ContainerIndex,
        scoped: &ScopedData,
        conc: Option<RecordId>,
        kind: Semantics,
    ) -> (Vec<BranchChild>, Vec<BranchJob>) {
        let mut children = Vec::new();
        let mut jobs = Vec::new();
        for (pos, child) in idx.children().iter().enumerate() {
            if kind == Semantics::Barrier && child.id.is_decider() {
                continue;
            }
            let path = Arc::new(act.path.child(&child.id));
            let child_inputs = Arc::new(self.child_inputs(idx, Some(pos as u32), child, scoped, &path));
            let child_act = self.new_activation(path, child.clone());
            act.join_child(&child_act, Join::Inherit);
            let mut cbr = Branch { last: conc };
            let r = self.call_record(&cbr, &child_act, CallType::Execute, child_inputs.clone(), act.id);
            self.record(&mut cbr, r);
            jobs.push(self.forward_job(act, &child_act, child_inputs, cbr.last));
            children.push(BranchChild { state: child.clone(), pos: pos as u32, act: child_act, first: cbr.last });
        }
        if let (Some(h), Some(c)) = (&self.history, conc) {
            h.set_branches(c, children.iter().filter_map(|ch| Some((ch.state.id.clone(), ch.first?))).collect());
        }
        (children, jobs)
    }

    /// Preemptive concurrency's race (spec 5.6 step 3): the first branch to finish preempts all its siblings.
    fn race_branches(self: &Arc<Self>, act: &Arc<Activation>, jobs: Vec<BranchJob>) -> Arc<Collector> {
        // The siblings will be preempted: the watchdog that escalates ignored preemptions is started now, so
        // that starting its thread does not delay them.
        self.ensure_watchdog();
        let acts: Vec<Arc<Activation>> = jobs.iter().map(|j| j.act.clone()).collect();
        let collector = self.spawn_branches(act, jobs, Semantics::Preemptive.in_arrival_order());
        if !acts.is_empty() {
            collector.wait_count(1);
            Activation::preempt_all(&acts);
        }
        collector
    }

    /// A branch's forward run, as a job for [`RunShared::spawn_branches`].
    pub(super) fn forward_job(
        self: &Arc<Self>,
        parent: &Arc<Activation>,
        child: &Arc<Activation>,
        inputs: Arc<PortValues>,
        first: Option<RecordId>,
    ) -> BranchJob {
        let (me, parent, c) = (self.clone(), parent.clone(), child.clone());
        let run = move |cbr: &mut Branch| {
            let outputs = Self::output_defaults(&c.state);
            let extras = Extras { breakpoint: true, ..Extras::default() };
            me.run_activation(cbr, &c, Some(&parent), inputs, outputs, extras)
        };
        BranchJob { act: child.clone(), first, run: Box::new(run) }
    }

    /// Runs every job on its own thread; they report to the collector returned (by job index), from which
    /// concurrency state `owner` takes them as they finish (`arrival`) or in job order.
    pub(super) fn spawn_branches(
        self: &Arc<Self>,
        owner: &Arc<Activation>,
        jobs: Vec<BranchJob>,
        arrival: bool,
    ) -> Arc<Collector> {
        let collector = Arc::new(Collector::new(jobs.len(), arrival, owner.clone()));
        for (i, job) in jobs.into_iter().enumerate() {
            let BranchJob { act, first, run } = job;
            let slot = Slot::new(collector.clone(), i, act.clone(), first);
            let me = self.clone();
            let path = act.path.clone();
            let spawned = self.pool.spawn(move || {
                let mut slot = slot;
                let mut cbr = Branch { last: first };
                let done = catch_unwind(AssertUnwindSafe(|| run(&mut cbr))).unwrap_or_else(|p| {
                    me.log(Some(&path), LogLevel::ERROR, format!("internal error in branch: {}", panic_message(&*p)));
                    Finished::new(OutcomeId::ABORTED, Arc::new(PortValues::new()))
                });
                slot.put(done, cbr.last);
            });
            if let Err(e) = spawned {
                self.log(
                    Some(&act.path),
                    LogLevel::ERROR,
                    format!("cannot start a thread for state {:?}: {e}", act.state.name),
                );
                let mut out = Self::output_defaults(&act.state);
                out.error = Some(self.host_error(&format!("cannot start a thread: {e}")));
                collector.put(i, Finished::new(OutcomeId::ABORTED, Arc::new(out)), first, None);
            }
        }
        collector
    }

    /// The end of a concurrency state's run: each child is joined as RAFCON joins it (barrier: as they
    /// finish; preemptive: in child order) — INACTIVE, Return EXECUTE into its sub-history, outputs
    /// merged —, then the finisher (preemptive) or the decider (barrier) decides the outcome; the outputs,
    /// and Return CONTAINER. `None`: a branch stepped back past its first state, so the concurrency state
    /// leaves backwards (as RAFCON, all its records are taken back; the other branches are not run
    /// backwards).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn finish_concurrency(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        mut idx: Arc<ContainerIndex>,
        mut scoped: ScopedData,
        children: &[BranchChild],
        collector: &Collector,
        mut outputs: PortValues,
        kind: Semantics,
    ) -> Option<(OutcomeId, PortValues)> {
        let mut seen = self.model_version.load(Ordering::Acquire);
        let (results, finished) = self.join_branches(act, &idx, &mut scoped, children, collector)?;
        let mut delta = self.delta();
        let decided = match kind {
            Semantics::Preemptive => {
                let first = collector.order().first().copied();
                self.finisher_decides(&idx, &mut scoped, delta.as_mut(), children, &finished, first)
            }
            Semantics::Barrier => self.decider_decides(br, act, &idx, &mut scoped, delta.as_mut(), results),
        };
        let (outcome, chosen) = match decided {
            None => (OutcomeId::PREEMPTED, None),
            Some(d) => {
                let o = self.concurrency_outcome(act, &mut idx, &mut seen, d, &mut outputs);
                (o, Some(o))
            }
        };
        Some(self.end_container(br, act, &idx, &scoped, outputs, (outcome, chosen), delta.unwrap_or_default()))
    }

    /// Joins every branch as the collector hands them over: INACTIVE, outputs merged, Return EXECUTE into
    /// its sub-history. The branches' results in the order joined, and each branch's end by child index;
    /// `None` if a branch stepped back past its first state (the records of the concurrency state are taken
    /// back then).
    fn join_branches(
        &self,
        act: &Activation,
        idx: &ContainerIndex,
        scoped: &mut ScopedData,
        children: &[BranchChild],
        collector: &Collector,
    ) -> Option<(Vec<BranchResult>, Vec<Option<Finished>>)> {
        let n = children.len();
        let mut branch_results = Vec::with_capacity(n);
        let mut finished: Vec<Option<Finished>> = (0..n).map(|_| None).collect();
        let mut backed = false;
        if self.controller.quiet() {
            // Nobody watches the run step by step: one wake-up for all the results instead of one each.
            collector.wait_count(n);
        }
        for _ in 0..n {
            let (i, (done, last)) = collector.take();
            let ch = &children[i];
            act.leave_child(&ch.act);
            self.set_inactive(&ch.act);
            if done.backed || backed {
                backed = true;
                continue;
            }
            let mut d = self.delta();
            self.merge_outputs(idx, Some(ch.pos), &ch.state, &done.outputs, scoped, d.as_mut(), &ch.act.path);
            let mut cbr = Branch { last };
            let r = self.return_record(
                &cbr,
                &ch.act,
                CallType::Execute,
                done.outputs.clone(),
                outcome_of(&ch.state, done.outcome),
                act.id,
                d.unwrap_or_default(),
            );
            self.record(&mut cbr, r);
            branch_results.push(BranchResult {
                state_id: ch.state.id.clone(),
                name: ch.state.name.clone(),
                outcome: outcome_of(&ch.state, done.outcome),
                error: done.outputs.error.clone(),
            });
            finished[i] = Some(done);
        }
        if backed {
            if let Some(hist) = &self.history
                && let Some(call) = hist.container_call(act.id)
            {
                hist.mark_undone_below(&act.path, call.id);
            }
            return None;
        }
        Some((branch_results, finished))
    }

    /// Preemptive concurrency: the branch that finished first (`first`, a child index) decides; its values
    /// are merged once more, so that they are the newest.
    fn finisher_decides(
        &self,
        idx: &ContainerIndex,
        scoped: &mut ScopedData,
        delta: Option<&mut Vec<ScopedChange>>,
        children: &[BranchChild],
        finished: &[Option<Finished>],
        first: Option<usize>,
    ) -> Option<Decision> {
        let i = first?;
        let done = finished[i].as_ref()?;
        let ch = &children[i];
        self.merge_outputs(idx, Some(ch.pos), &ch.state, &done.outputs, scoped, delta, &ch.act.path);
        Some((ch.state.id.clone(), done.outcome, done.outputs.error.clone()))
    }

    /// Barrier concurrency: the decider runs on this thread, seeing the branches' results in the order they
    /// finished, and decides; `None` if the state was preempted meanwhile.
    fn decider_decides(
        self: &Arc<Self>,
        br: &mut Branch,
        act: &Arc<Activation>,
        idx: &ContainerIndex,
        scoped: &mut ScopedData,
        delta: Option<&mut Vec<ScopedChange>>,
        results: Vec<BranchResult>,
    ) -> Option<Decision> {
        if act.preempted() {
            return None;
        }
        let Some(decider) = idx.state.child(&StateId::decider()).cloned() else {
            self.log(Some(&act.path), LogLevel::ERROR, format!("barrier state {:?} has no decider", act.state.name));
            return Some((act.state.id.clone(), OutcomeId::ABORTED, None));
        };
        let path = Arc::new(act.path.child(&decider.id));
        let info = Arc::new(DeciderInfo { results });
        let dinputs = Arc::new(self.child_inputs(idx, idx.position(&decider.id), &decider, scoped, &path));
        let dact = self.new_activation(path, decider.clone());
        if !act.join_child(&dact, Join::Normal) {
            return None;
        }
        let done = self.run_activation(
            br,
            &dact,
            Some(act),
            dinputs,
            Self::output_defaults(&decider),
            Extras { decider: Some(info), ..Extras::default() },
        );
        act.leave_child(&dact);
        self.merge_outputs(idx, idx.position(&decider.id), &decider, &done.outputs, scoped, delta, &dact.path);
        self.set_inactive(&dact);
        Some((decider.id.clone(), done.outcome, done.outputs.error.clone()))
    }

    /// The outcome the decision's transition leads to; without one, a reserved outcome or a preempted state
    /// ends it (with an error), any other waits until an edit connects one.
    fn concurrency_outcome(
        &self,
        act: &Activation,
        idx: &mut Arc<ContainerIndex>,
        seen: &mut u64,
        (who, oc, error): Decision,
        outputs: &mut PortValues,
    ) -> OutcomeId {
        loop {
            self.refresh(act, idx, seen);
            match idx.transition(&who, oc) {
                Some(Target::Outcome(o)) => {
                    if let Some(e) = error {
                        put_error(&act.state.output_data_ports, outputs, e);
                    }
                    return *o;
                }
                _ if oc.is_reserved() || act.preempted() => {
                    put_error(&act.state.output_data_ports, outputs, self.host_error("state aborted"));
                    return if oc == OutcomeId::ABORTED { OutcomeId::ABORTED } else { OutcomeId::PREEMPTED };
                }
                _ => {
                    self.log(
                        Some(&act.path),
                        LogLevel::WARNING,
                        format!("state {:?} waits for a transition from outcome {oc} of {who:?}", act.state.name),
                    );
                    if act.wait_for_change(self.config.wait_recheck) {
                        return OutcomeId::PREEMPTED;
                    }
                }
            }
        }
    }
}
