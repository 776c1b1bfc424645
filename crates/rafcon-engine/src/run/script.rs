//! Execution and decider states (spec 4.2, 4.3, 5.3): one call of the script host, forwards or backwards.

use super::data::put_error;
use super::outcome::outcome_for_value;
use super::{Extras, RunShared, panic_message};
use crate::activation::Activation;
use crate::context::ScriptContext;
use crate::events::EventKind;
use crate::host::{ScriptCall, ScriptOutcome};
use crate::ports::PortValues;
use crate::status::LogLevel;
use rafcon_model::{OutcomeId, Value};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;

impl RunShared {
    /// One call of the behaviour of `ctx`'s state.
    pub(super) fn script_call<'a>(
        &'a self,
        ctx: &'a ScriptContext,
        inputs: &'a PortValues,
        outputs: PortValues,
    ) -> ScriptCall<'a> {
        ScriptCall {
            state: &ctx.act.state,
            path: &ctx.act.path,
            script_files: &self.script_files,
            inputs,
            outputs,
            unknown_outputs: Vec::new(),
            context: ctx,
        }
    }

    /// Execution and decider states (spec 4.2, 4.3, 5.3).
    pub(super) fn run_script(
        self: &Arc<Self>,
        act: &Arc<Activation>,
        parent: Option<&Arc<Activation>>,
        inputs: &PortValues,
        outputs: PortValues,
        extras: Extras,
    ) -> (OutcomeId, PortValues) {
        let state = &act.state;
        let ctx = ScriptContext {
            act: act.clone(),
            shared: self.scope.clone(),
            decider: extras.decider,
            parent: parent.cloned(),
            previous: extras.previous,
        };
        let mut call = self.script_call(&ctx, inputs, outputs);
        act.set_in_script(true);
        let result = catch_unwind(AssertUnwindSafe(|| self.host.execute(&mut call)));
        act.set_in_script(false);
        act.set_interrupt(None);
        let mut outputs = std::mem::take(&mut call.outputs);
        if parent.is_none() {
            // RAFCON compat (spec 4.2): a root execution state's outputs are its script's whole dict.
            outputs.extra = std::mem::take(&mut call.unknown_outputs);
        }
        for (key, _) in &call.unknown_outputs {
            self.log(
                Some(&act.path),
                LogLevel::WARNING,
                format!("state {:?} wrote output {key:?}, which is no output port; it is ignored", state.name),
            );
        }
        let aborted = OutcomeId::ABORTED;
        let outcome = match result {
            Err(panic) => {
                let what = panic_message(&*panic);
                self.log(
                    Some(&act.path),
                    LogLevel::ERROR,
                    format!("the {} script host failed on state {:?}: {what}", self.host.name(), state.name),
                );
                outputs.error = Some(Value::Str(format!("RuntimeError: {what}")));
                aborted
            }
            Ok(ScriptOutcome::Failed(e)) => {
                let tb = e.traceback.as_deref().map(|t| format!("\n{t}")).unwrap_or_default();
                self.emit(EventKind::Log {
                    path: Some(act.path.clone()),
                    level: LogLevel::ERROR,
                    logger: format!("rafcon.{}", state.name),
                    message: format!("{} [{}] had an internal error: {}{tb}", state.name, act.path, e.message),
                });
                put_error(&state.output_data_ports, &mut outputs, e.value);
                aborted
            }
            Ok(_) if act.preempted() => OutcomeId::PREEMPTED,
            Ok(ScriptOutcome::Outcome(id)) if state.outcomes.contains_key(&id) => id,
            Ok(ScriptOutcome::Returned(v)) => match outcome_for_value(state, &v) {
                Some(id) => id,
                None => {
                    self.unknown_outcome(act, &v.repr());
                    aborted
                }
            },
            Ok(ScriptOutcome::Outcome(id)) => {
                self.unknown_outcome(act, &id.to_string());
                aborted
            }
            Ok(ScriptOutcome::Unknown(repr)) => {
                self.unknown_outcome(act, &repr);
                aborted
            }
        };
        self.check_types(state, &state.output_data_ports, &outputs, "output", &act.path);
        (outcome, outputs)
    }

    pub(super) fn unknown_outcome(&self, act: &Arc<Activation>, repr: &str) {
        self.log(
            Some(&act.path),
            LogLevel::ERROR,
            format!("Returned outcome of {} [{}] not existing: {repr}", act.state.name, act.path),
        );
    }

    /// `backward_execute` of an execution state, if it has one.
    pub(super) fn backward_script(
        self: &Arc<Self>,
        act: &Arc<Activation>,
        parent: &Arc<Activation>,
        inputs: &PortValues,
        outputs: PortValues,
    ) {
        let state = &act.state;
        if self.host.has_backward(state) {
            let ctx = ScriptContext {
                act: act.clone(),
                shared: self.scope.clone(),
                decider: None,
                parent: Some(parent.clone()),
                previous: None,
            };
            let mut call = self.script_call(&ctx, inputs, outputs);
            let result = catch_unwind(AssertUnwindSafe(|| self.host.backward_execute(&mut call)));
            let failed = match result {
                Ok(Ok(())) => None,
                Ok(Err(e)) => Some(e.message),
                Err(p) => Some(panic_message(&*p)),
            };
            if let Some(e) = failed {
                self.log(
                    Some(&act.path),
                    LogLevel::ERROR,
                    format!("backward_execute of {} [{}] failed: {e}", state.name, act.path),
                );
            }
        }
        self.emit(EventKind::SteppedBack { path: act.path.clone(), state: state.clone() });
    }
}
