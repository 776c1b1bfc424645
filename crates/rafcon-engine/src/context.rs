//! `self` of a running script, engine side: the flags and waits of spec 4.4, logging tagged with the state,
//! the global variable manager, and the decider's view of the barrier's children.

use crate::activation::{Activation, Interrupt};
use crate::events::EventKind;
use crate::gvm::GlobalVariableManager;
use crate::run::RunShared;
use crate::status::LogLevel;
use rafcon_model::{Applied, Edit, Outcome, State, StateId, StatePath, Value};
use std::sync::Arc;
use std::time::Duration;

/// How one concurrent child of a barrier ended, for its decider (spec 4.4 decider extras).
#[derive(Clone, Debug)]
pub struct BranchResult {
    pub state_id: StateId,
    pub name: String,
    pub outcome: Outcome,
    /// The child's `error` output, if it aborted with one.
    pub error: Option<Value>,
}

/// What a barrier's decider sees: every child's final outcome and error, in the order they finished.
#[derive(Clone, Debug, Default)]
pub struct DeciderInfo {
    pub results: Vec<BranchResult>,
}

impl DeciderInfo {
    /// The final outcome of the first child named `name`.
    pub fn outcome_for_state_name(&self, name: &str) -> Option<&Outcome> {
        self.results.iter().find(|r| r.name == name).map(|r| &r.outcome)
    }

    pub fn outcome_for_state_id(&self, id: &str) -> Option<&Outcome> {
        self.results.iter().find(|r| r.state_id.as_str() == id).map(|r| &r.outcome)
    }

    /// The `error` of the first child named `name` (`None` if it has none).
    pub fn errors_for_state_name(&self, name: &str) -> Option<&Value> {
        self.results.iter().find(|r| r.name == name).and_then(|r| r.error.as_ref())
    }

    pub fn errors_for_state_id(&self, id: &str) -> Option<&Value> {
        self.results.iter().find(|r| r.state_id.as_str() == id).and_then(|r| r.error.as_ref())
    }
}

/// The engine side of a script's `self`. Cheap to clone; a script host may keep it while the script runs.
#[derive(Clone)]
pub struct ScriptContext {
    pub(crate) act: Arc<Activation>,
    pub(crate) shared: Arc<RunShared>,
    pub(crate) decider: Option<Arc<DeciderInfo>>,
    pub(crate) parent: Option<Arc<Activation>>,
    pub(crate) previous: Option<Arc<State>>,
}

/// How many events a paced reader may have still to read before scripts' output waits for it.
pub const OUTPUT_BACKLOG: u64 = 2048;

impl ScriptContext {
    pub fn state(&self) -> &Arc<State> {
        &self.act.state
    }

    pub fn path(&self) -> &Arc<StatePath> {
        &self.act.path
    }

    /// RAFCON's run id of this activation (unique within the run).
    pub fn run_id(&self) -> u64 {
        self.act.id
    }

    /// Identifies the run of the machine this state belongs to, unique in the process.
    pub fn machine_run(&self) -> u64 {
        self.shared.uid
    }

    /// Whether every run of a state gets fresh script globals (RAFCON's
    /// `SCRIPT_RECOMPILATION_ON_STATE_EXECUTION`); if not, they persist for the machine's run.
    pub fn recompile_scripts(&self) -> bool {
        self.shared.config.recompile_scripts
    }

    /// The state's preempted flag.
    pub fn preempted(&self) -> bool {
        self.act.preempted()
    }

    pub fn paused(&self) -> bool {
        self.act.paused()
    }

    pub fn started(&self) -> bool {
        self.act.started()
    }

    /// Sleeps up to `timeout` (forever if `None`) but wakes at once when preempted: `true` if preempted.
    /// Blocks the calling thread: a host must release its interpreter lock around it.
    pub fn preemptive_wait(&self, timeout: Option<Duration>) -> bool {
        self.act.preemptive_wait(timeout)
    }

    /// Waits until paused or preempted: `true` if one happened.
    pub fn wait_for_interruption(&self, timeout: Option<Duration>) -> bool {
        self.act.wait_for_interruption(timeout)
    }

    /// Waits until resumed or preempted: `true` if one happened.
    pub fn wait_for_unpause(&self, timeout: Option<Duration>) -> bool {
        self.act.wait_for_unpause(timeout)
    }

    /// Whether a log line at `level` would be shown (so a host can skip formatting it).
    pub fn log_enabled(&self, level: LogLevel) -> bool {
        level >= self.shared.config.log_level
    }

    /// How many events the slowest paced reader of this engine's events ([`crate::Engine::subscribe_paced`])
    /// has still to read. A host lets a script that prints or logs wait (without its interpreter lock) while
    /// this is above [`OUTPUT_BACKLOG`], so that its output is slowed down rather than lost.
    pub fn output_backlog(&self) -> u64 {
        self.shared.events.backlog()
    }

    /// Logs as the state's logger `rafcon.<state name>`.
    pub fn log(&self, level: LogLevel, message: impl Into<String>) {
        self.log_as(format!("rafcon.{}", self.act.state.name), level, message);
    }

    /// Logs under any logger name, tagged with this state.
    pub fn log_as(&self, logger: impl Into<String>, level: LogLevel, message: impl Into<String>) {
        if self.log_enabled(level) {
            self.shared.emit(EventKind::Log {
                path: Some(self.act.path.clone()),
                level,
                logger: logger.into(),
                message: message.into(),
            });
        }
    }

    pub fn gvm(&self) -> &Arc<GlobalVariableManager> {
        &self.shared.gvm
    }

    /// The barrier children's results, for a decider.
    pub fn decider(&self) -> Option<&DeciderInfo> {
        self.decider.as_deref()
    }

    /// The parent state, if any.
    pub fn parent_state(&self) -> Option<&Arc<State>> {
        self.parent.as_ref().map(|p| &p.state)
    }

    pub fn parent_path(&self) -> Option<&Arc<StatePath>> {
        self.parent.as_ref().map(|p| &p.path)
    }

    /// The parent's preempted flag (`self.parent.preempted`).
    pub fn parent_preempted(&self) -> bool {
        self.parent.as_ref().is_some_and(|p| p.preempted())
    }

    /// The sibling that ran just before this state in the same container run (spec 4.4
    /// `get_previously_executed_state`; the parent when this state is the first).
    pub fn previously_executed_state(&self) -> Option<&Arc<State>> {
        self.previous.as_ref().or(self.parent_state())
    }

    /// Lets the engine interrupt this script when it ignores preemption (the host raises an asynchronous
    /// exception in the script's thread). Cleared by the engine when the script returns.
    pub fn set_interrupt(&self, interrupt: Interrupt) {
        self.act.set_interrupt(Some(interrupt));
    }

    /// The path by state names (`root/child`), looked up in the current model.
    pub fn path_names(&self) -> String {
        let model = self.shared.model.read().unwrap_or_else(std::sync::PoisonError::into_inner);
        model.names_of(&self.act.path)
    }

    /// For hosts that implement [`crate::ScriptHost::interrupt`]: the script starts on `thread` (the host's
    /// own thread identifier). Call it, [`ScriptContext::script_finished`] and
    /// [`ScriptContext::claim_interrupt`] only while holding the host's interpreter lock, so that an
    /// interrupt never reaches a script that has already returned.
    pub fn script_started(&self, thread: u64) {
        self.act.script_started(thread);
    }

    /// The script returned; `true` if it was interrupted meanwhile (the host should withdraw a pending
    /// interrupt).
    pub fn script_finished(&self) -> bool {
        self.act.script_finished()
    }

    /// In [`crate::ScriptHost::interrupt`]: the thread of the running script, now marked interrupted, or
    /// `None` if no script of this state runs.
    pub fn claim_interrupt(&self) -> Option<u64> {
        self.act.claim_interrupt()
    }

    /// Withdraws the interrupt offered by [`ScriptContext::set_interrupt`] (the script returned). A host
    /// must make sure an interrupt requested concurrently has no effect afterwards.
    pub fn clear_interrupt(&self) {
        self.act.set_interrupt(None);
    }

    /// Stops the machine this state runs in, as the engine's `stop` does (RAFCON scripts call
    /// `state_machine_execution_engine.stop()`): everything is preempted, preemption handlers run.
    pub fn stop_machine(&self) {
        self.shared.request_stop();
    }

    /// The state at `path` in the machine as it is now (edits included).
    pub fn state_at(&self, path: &StatePath) -> Option<Arc<State>> {
        let model = self.shared.model.read().unwrap_or_else(std::sync::PoisonError::into_inner);
        model.state(path).ok().cloned()
    }

    /// Changes the machine this state runs in (`self.parent.add_state(...)` and friends, spec 4.4): applied
    /// live, as every other edit of a running machine, by the engine's [`crate::MachineEditor`].
    pub fn edit_machine(&self, edit: Edit) -> Result<Applied, String> {
        self.shared.editor.apply(edit)
    }

    /// The content and version of a library, for a library state a script makes.
    pub fn library(&self, library_path: &str, library_name: &str) -> Result<(Arc<State>, Option<String>), String> {
        self.shared.editor.library(library_path, library_name)
    }

    /// Puts a question to the operator (the generic dialog libraries) and waits for the answer: `None` if
    /// the state is preempted first. Blocks the calling thread: a host must release its interpreter lock
    /// around it. The request's id and state are filled in here.
    pub fn ask(&self, mut request: crate::DialogRequest) -> Option<crate::DialogAnswer> {
        // A library's content asks in the name of the library state (the name the machine gave it).
        let asking = match self.parent.as_ref().filter(|p| p.state.library().is_some()) {
            Some(library_state) => library_state,
            None => &self.act,
        };
        request.state_path = asking.path.to_string();
        request.state_name = asking.state.name.clone();
        crate::dialog::ask(self.shared.editor.dialogs.as_ref(), &self.act, request, |r| {
            self.log(
                LogLevel::WARNING,
                format!(
                    "dialog {:?}: no one to answer it (no terminal, no GUI connected); closed without an answer",
                    if r.title.is_empty() { &r.text } else { &r.title }
                ),
            )
        })
    }

    /// A key that identifies the state across runs (for `persistent_variables`): its path.
    pub fn persistence_key(&self) -> String {
        self.act.path.to_string()
    }
}
