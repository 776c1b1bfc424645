//! Concurrency states: preemptive (spec 5.6: the first branch to finish decides, the others are
//! preempted) and barrier (spec 5.7: every branch finishes, then the decider decides), each branch on a
//! thread of the engine's pool.

use super::collector::{Collector, Slot};
use super::data::put_error;
use super::outcome::outcome_of;
use super::{Branch, Extras, Finished, RunShared, panic_message, scoped_capacity};
use crate::activation::{Activation, Join};
use crate::context::{BranchResult, DeciderInfo};
use crate::history::{NewRecord, RecordId, RecordKind};
use crate::index::{ContainerIndex, Target};
use crate::ports::PortValues;
use crate::scoped::ScopedData;
use crate::status::{CallType, LogLevel};
use rafcon_model::{OutcomeId, State, StateId, Value};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::Ordering;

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
        barrier: bool,
    ) -> Option<(OutcomeId, PortValues)> {
        let idx = self.indices.get(&act.state);
        let mut scoped = ScopedData::with_capacity(scoped_capacity(&act.state));
        let mut delta = self.delta();
        self.setup_scoped(&act.state, inputs, &mut scoped, delta.as_mut());
        self.restore_replayed(&act.path, &mut scoped, delta.as_mut());
        let mut call = self.call_record(br, act, CallType::Container, inputs.clone(), act.id);
        call.changes = delta.take().unwrap_or_default();
        self.record(br, call);
        let conc = self.record(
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
        );

        // Every child (the decider waits) gets its inputs and its Call EXECUTE record, then its thread.
        let mut children = Vec::new();
        let mut jobs = Vec::new();
        for (pos, child) in idx.children().iter().enumerate() {
            if barrier && child.id.is_decider() {
                continue;
            }
            let path = Arc::new(act.path.child(&child.id));
            let child_inputs = Arc::new(self.child_inputs(&idx, Some(pos as u32), child, &scoped, &path));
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
        if !barrier {
            // The siblings will be preempted: the watchdog that escalates ignored preemptions is started
            // now, so that starting its thread does not delay them.
            self.ensure_watchdog();
        }
        let acts: Vec<Arc<Activation>> = jobs.iter().map(|j| j.act.clone()).collect();
        let collector = self.spawn_branches(act, jobs, barrier);
        if !barrier && !acts.is_empty() {
            // The first to finish preempts all its siblings (spec 5.6 step 3).
            collector.wait_count(1);
            Activation::preempt_all(&acts);
        }
        br.last = conc;
        self.finish_concurrency(br, act, idx, scoped, &children, &collector, outputs, barrier)
    }

    /// A branch's forward run, as a job for [`RunShared::run_branches`].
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
        barrier: bool,
    ) -> Option<(OutcomeId, PortValues)> {
        let mut seen = self.model_version.load(Ordering::Acquire);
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
            self.merge_outputs(&idx, Some(ch.pos), &ch.state, &done.outputs, &mut scoped, d.as_mut(), &ch.act.path);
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
        let order = collector.order();
        let mut delta = self.delta();

        // Who decides: the finisher (preemptive) or the decider (barrier).
        let decided: Option<(StateId, OutcomeId, Option<Value>)> = if barrier {
            if act.preempted() {
                None
            } else if let Some(decider) = idx.state.child(&rafcon_model::StateId::decider()).cloned() {
                let path = Arc::new(act.path.child(&decider.id));
                // Order of the decider's view: the order the children finished in.
                let info = Arc::new(DeciderInfo { results: branch_results });
                let dinputs = Arc::new(self.child_inputs(&idx, idx.position(&decider.id), &decider, &scoped, &path));
                let dact = self.new_activation(path, decider.clone());
                if act.join_child(&dact, Join::Normal) {
                    let done = self.run_activation(
                        br,
                        &dact,
                        Some(act),
                        dinputs,
                        Self::output_defaults(&decider),
                        Extras { decider: Some(info), ..Extras::default() },
                    );
                    act.leave_child(&dact);
                    self.merge_outputs(
                        &idx,
                        idx.position(&decider.id),
                        &decider,
                        &done.outputs,
                        &mut scoped,
                        delta.as_mut(),
                        &dact.path,
                    );
                    self.set_inactive(&dact);
                    Some((decider.id.clone(), done.outcome, done.outputs.error.clone()))
                } else {
                    None
                }
            } else {
                self.log(
                    Some(&act.path),
                    LogLevel::ERROR,
                    format!("barrier state {:?} has no decider", act.state.name),
                );
                Some((act.state.id.clone(), OutcomeId::ABORTED, None))
            }
        } else {
            order.first().and_then(|&i| {
                let done = finished[i].as_ref()?;
                let ch = &children[i];
                // The finisher's values are merged once more, so that they are the newest.
                self.merge_outputs(
                    &idx,
                    Some(ch.pos),
                    &ch.state,
                    &done.outputs,
                    &mut scoped,
                    delta.as_mut(),
                    &ch.act.path,
                );
                Some((ch.state.id.clone(), done.outcome, done.outputs.error.clone()))
            })
        };

        let final_outcome = match decided {
            None => OutcomeId::PREEMPTED,
            Some((who, oc, error)) => loop {
                self.refresh(act, &mut idx, &mut seen);
                match idx.transition(&who, oc) {
                    Some(Target::Outcome(o)) => {
                        if let Some(e) = error {
                            put_error(&act.state.output_data_ports, &mut outputs, e);
                        }
                        break *o;
                    }
                    _ if oc.is_reserved() || act.preempted() => {
                        put_error(&act.state.output_data_ports, &mut outputs, self.host_error("state aborted"));
                        break if oc == OutcomeId::ABORTED { OutcomeId::ABORTED } else { OutcomeId::PREEMPTED };
                    }
                    _ => {
                        self.log(
                            Some(&act.path),
                            LogLevel::WARNING,
                            format!("state {:?} waits for a transition from outcome {oc} of {who:?}", act.state.name),
                        );
                        if act.wait_for_change(self.config.wait_recheck) {
                            break OutcomeId::PREEMPTED;
                        }
                    }
                }
            },
        };
        let final_outcome = match self.container_outputs(&idx, &scoped, &mut outputs, &act.path) {
            Ok(()) if act.preempted() => OutcomeId::PREEMPTED,
            Ok(()) => final_outcome,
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
            delta.unwrap_or_default(),
        );
        self.record(br, r);
        Some((final_outcome, Arc::try_unwrap(outputs_arc).unwrap_or_else(|a| (*a).clone())))
    }
}
