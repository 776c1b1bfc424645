//! `self` of a running script, engine side: the flags and waits of spec 4.4, logging tagged with the state,
//! the global variable manager, the decider's view of the barrier's children, the other states a script
//! looks at (`self.parent`, `get_previously_executed_state()`) and the engine controls it may call.

use crate::activation::{Activation, Interrupt};
use crate::bus::lock;
use crate::events::EventKind;
use crate::gvm::GlobalVariableManager;
use crate::options::{LibraryError, ScriptEditError};
use crate::ports::PortValues;
use crate::run::outcome::outcome_of;
use crate::run::scope::RunScope;
use crate::scoped::ScopedChange;
use crate::status::{EngineMode, LogLevel, StateStatus};
use rafcon_model::{Applied, Edit, Outcome, OutcomeId, State, StateId, StatePath, Value};
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

/// The state whose record precedes a state's call record in RAFCON's execution history (spec 4.4
/// `get_previously_executed_state`).
#[derive(Clone)]
pub(crate) enum Previous {
    /// The sibling that ran before, with the outcome it finished with.
    Finished(Arc<Activation>, OutcomeId),
    /// A state still running: the container of its first child, a concurrency state for its branches and
    /// its decider, a root execution state for itself. Its final outcome is that of its previous run.
    Running(Arc<Activation>),
    /// No record precedes (the content root of a library state that is the machine's root).
    Nothing,
}

/// Another state of the running machine as a script sees it: its model as it is now, where it is, its
/// activation if it runs (or ran just before), and the outcome it last finished with.
#[derive(Clone)]
pub struct StateRef {
    pub state: Arc<State>,
    pub path: Arc<StatePath>,
    act: Option<Arc<Activation>>,
    /// RAFCON's `final_outcome`: the outcome it last finished with, if known (see docs/scripts.md).
    pub final_outcome: Option<Outcome>,
}

impl StateRef {
    pub fn preempted(&self) -> bool {
        self.act.as_ref().is_some_and(|a| a.preempted())
    }

    pub fn paused(&self) -> bool {
        self.act.as_ref().is_some_and(|a| a.paused())
    }

    pub fn started(&self) -> bool {
        self.act.as_ref().is_some_and(|a| a.started())
    }

    /// Waits until the state is preempted (`true`) or `timeout` passed; `false` at once if it does not run.
    pub fn preemptive_wait(&self, timeout: Option<Duration>) -> bool {
        self.act.as_ref().is_some_and(|a| a.preemptive_wait(timeout))
    }

    /// Waits until the state is paused or preempted.
    pub fn wait_for_interruption(&self, timeout: Option<Duration>) -> bool {
        self.act.as_ref().is_some_and(|a| a.wait_for_interruption(timeout))
    }

    /// Waits until the state is resumed or preempted.
    pub fn wait_for_unpause(&self, timeout: Option<Duration>) -> bool {
        self.act.as_ref().is_some_and(|a| a.wait_for_unpause(timeout))
    }

    pub fn status(&self) -> StateStatus {
        self.act.as_ref().map_or(StateStatus::Inactive, |a| a.status())
    }

    /// RAFCON's run id of the activation, if it runs or ran.
    pub fn run_id(&self) -> Option<u64> {
        self.act.as_ref().map(|a| a.id)
    }

    /// The inputs of its (last) activation.
    pub fn inputs(&self) -> Option<&Arc<PortValues>> {
        self.act.as_ref()?.inputs()
    }

    /// The outputs of its last activation, once it finished.
    pub fn outputs(&self) -> Option<&Arc<PortValues>> {
        self.act.as_ref()?.outputs()
    }
}

/// The engine controls a script may call (RAFCON's `state_machine_execution_engine`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MachineControl {
    /// Containers hold at their next decision point until resumed; scripts see `paused`.
    Pause,
    /// Continue a paused or stepping run (RAFCON's `start` while running).
    Resume,
    /// Hold at the next decision point and go on step by step (debugger commands continue it).
    StepMode,
    /// Stop the run as the engine's stop does: everything is preempted, preemption handlers run.
    Stop,
}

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
    pub(crate) shared: Arc<RunScope>,
    pub(crate) decider: Option<Arc<DeciderInfo>>,
    pub(crate) parent: Option<Arc<Activation>>,
    pub(crate) previous: Option<Previous>,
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

    /// How many events sent to the slowest paced reader of this engine's events
    /// ([`crate::Engine::subscribe_paced`]; the CLI's log printer gets only log lines) it has still to read. A host lets a script that prints or logs wait (without its interpreter lock) while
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

    /// The inputs this state was started with.
    pub fn inputs(&self) -> Option<&Arc<PortValues>> {
        self.act.inputs()
    }

    /// The parent state as it runs (`self.parent`); `None` for the root.
    pub fn parent(&self) -> Option<StateRef> {
        self.parent.as_ref().map(|p| self.running_ref(p))
    }

    fn running_ref(&self, act: &Arc<Activation>) -> StateRef {
        StateRef {
            state: act.state.clone(),
            path: act.path.clone(),
            act: Some(act.clone()),
            final_outcome: self.shared.final_outcomes.get(&act.path),
        }
    }

    /// RAFCON's `get_previously_executed_state()` (spec 4.4): the sibling that ran before this state (with
    /// the outcome of that run), else the container (the concurrency state for a branch or the decider), a
    /// root state itself, each with the outcome of its previous completed run. `None` where RAFCON's
    /// history has no preceding record.
    pub fn previously_executed_state(&self) -> Option<StateRef> {
        let prev = match &self.previous {
            Some(p) => p.clone(),
            None => Previous::Running(self.parent.clone().unwrap_or_else(|| self.act.clone())),
        };
        match prev {
            Previous::Finished(a, outcome) => Some(StateRef {
                state: a.state.clone(),
                path: a.path.clone(),
                final_outcome: Some(outcome_of(&a.state, outcome)),
                act: Some(a),
            }),
            Previous::Running(a) => Some(self.running_ref(&a)),
            Previous::Nothing => None,
        }
    }

    /// Any state of the machine as it is now (edits included), with its activation if it runs.
    pub fn state_ref(&self, path: &StatePath) -> Option<StateRef> {
        let state = self.state_at(path)?;
        let root = lock(&self.shared.root).clone();
        let act = root.and_then(|r| r.find(path));
        let path = act.as_ref().map(|a| a.path.clone()).unwrap_or_else(|| Arc::new(path.clone()));
        let final_outcome = self.shared.final_outcomes.get(&path);
        Some(StateRef { state, path, act, final_outcome })
    }

    /// The outcome this state last finished with, if the engine remembers it (containers, library states
    /// and the root; spec 4.4 `final_outcome`).
    pub fn final_outcome(&self) -> Option<Outcome> {
        self.shared.final_outcomes.get(&self.act.path)
    }

    /// The writes that made the scoped data of the running container at `path` as it is now, from the
    /// in-memory history (`None` if the history is off or the container does not run); see
    /// [`History::scoped_writes`](crate::History::scoped_writes).
    pub fn scoped_writes(&self, path: &StatePath) -> Option<Vec<(bool, ScopedChange)>> {
        let history = self.shared.history.as_ref().filter(|h| h.keeps_records())?;
        let root = lock(&self.shared.root).clone()?;
        let act = root.find(path)?;
        Some(history.scoped_writes(act.id))
    }

    /// The folder the state at `path` was loaded from, if known.
    pub fn state_folder(&self, path: &StatePath) -> Option<&Path> {
        self.shared.script_files.get(path).and_then(|f| f.parent())
    }

    /// The engine's mode (RAFCON's `state_machine_execution_engine.status.execution_mode`).
    pub fn machine_mode(&self) -> EngineMode {
        self.shared.controller.mode()
    }

    /// Pauses, resumes, steps or stops the machine this state runs in, as the engine's controls of the
    /// same names do (RAFCON scripts call `state_machine_execution_engine.pause()` and friends).
    pub fn control_machine(&self, control: MachineControl) {
        let root = lock(&self.shared.root).clone();
        match control {
            MachineControl::Pause => {
                self.shared.controller.pause();
                if let Some(r) = root {
                    r.set_paused(true);
                }
            }
            MachineControl::Resume => {
                self.shared.controller.resume();
                if let Some(r) = root {
                    r.set_paused(false);
                }
            }
            MachineControl::StepMode => self.shared.controller.step_mode(),
            MachineControl::Stop => self.shared.request_stop(),
        }
    }

    /// Lets the engine interrupt this script when it ignores preemption (the host raises an asynchronous
    /// exception in the script's thread). Cleared by the engine when the script returns.
    pub fn set_interrupt(&self, interrupt: Interrupt) {
        self.act.set_interrupt(Some(interrupt));
    }

    /// The path by state names (`root/child`), looked up in the current model.
    pub fn path_names(&self) -> String {
        self.names_of(&self.act.path)
    }

    /// The path of any state by names, looked up in the current model.
    pub fn names_of(&self, path: &StatePath) -> String {
        let model = self.shared.model.read().unwrap_or_else(std::sync::PoisonError::into_inner);
        model.names_of(path)
    }

    /// The activation's status (RAFCON's `state_execution_status`).
    pub fn status(&self) -> StateStatus {
        self.act.status()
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

    /// The state at `path` in the machine as it is now (edits included).
    pub fn state_at(&self, path: &StatePath) -> Option<Arc<State>> {
        let model = self.shared.model.read().unwrap_or_else(std::sync::PoisonError::into_inner);
        model.state(path).ok().cloned()
    }

    /// Changes the machine this state runs in (`self.parent.add_state(...)` and friends, spec 4.4): applied
    /// live, as every other edit of a running machine, by the engine's [`crate::MachineEditor`].
    pub fn edit_machine(&self, edit: Edit) -> Result<Applied, ScriptEditError> {
        self.shared.editor.apply(edit)
    }

    /// The content and version of a library, for a library state a script makes.
    pub fn library(
        &self,
        library_path: &str,
        library_name: &str,
    ) -> Result<(Arc<State>, Option<String>), LibraryError> {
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
