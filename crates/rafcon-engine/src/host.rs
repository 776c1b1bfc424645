//! The `ScriptHost` trait: how the engine runs the behaviour of execution and decider states. The Python
//! host (`rafcon-python`) runs `script.py`; [`NativeHost`] runs Rust closures registered by name.

use crate::context::ScriptContext;
use crate::ports::PortValues;
use rafcon_model::fxhash::FxHashMap;
use rafcon_model::{DataPortId, OutcomeId, State, StatePath, Value};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One call of a state's behaviour.
pub struct ScriptCall<'a> {
    pub state: &'a Arc<State>,
    pub path: &'a StatePath,
    /// The `script.py` file of each state loaded from disk: see [`ScriptCall::script_file`].
    pub(crate) script_files: &'a FxHashMap<StatePath, PathBuf>,
    /// Inputs by port id; `inputs.error` is the `error` key handed over from an aborted predecessor.
    pub inputs: &'a PortValues,
    /// Outputs, pre-filled with the defaults; the behaviour overwrites them.
    pub outputs: PortValues,
    /// Keys the behaviour wrote that are no output port (other than `error`), with their values: a
    /// container ignores them with a warning; a root state's outputs keep them (spec 4.2).
    pub unknown_outputs: Vec<(String, Value)>,
    /// `self` of the script: flags, waits, logging, global variables, decider queries.
    pub context: &'a ScriptContext,
}

impl<'a> ScriptCall<'a> {
    /// The `script.py` the state was loaded from, if known (for tracebacks and `__file__`). Looked up
    /// only when asked: most calls never need it.
    pub fn script_file(&self) -> Option<&'a Path> {
        self.script_files.get(self.path).map(PathBuf::as_path)
    }

    /// The input named `name` (`error` included).
    pub fn input(&self, name: &str) -> Option<&Value> {
        if name == "error" && self.state.input_data_ports.values().all(|p| p.name != "error") {
            return self.inputs.error.as_ref();
        }
        self.inputs.get_named(&self.state.input_data_ports, name)
    }

    /// The current value of the output named `name`.
    pub fn output(&self, name: &str) -> Option<&Value> {
        self.outputs.get_named(&self.state.output_data_ports, name)
    }

    /// The output port id of `name`.
    pub fn output_id(&self, name: &str) -> Option<DataPortId> {
        self.state.output_data_ports.values().find(|p| p.name == name).map(|p| p.id)
    }

    /// Writes an output by name, as a script assigns `outputs[name] = value`.
    pub fn set_output(&mut self, name: &str, value: Value) {
        match self.output_id(name) {
            Some(id) => self.outputs.set(id, value),
            None if name == "error" => self.outputs.error = Some(value),
            None => self.unknown_outputs.push((name.to_string(), value)),
        }
    }
}

/// An error raised by a behaviour (RAFCON: an exception escaping `execute`, or a script that does not
/// compile).
#[derive(Clone, Debug)]
pub struct ScriptError {
    /// `Type: message`, e.g. `ZeroDivisionError: division by zero`.
    pub message: String,
    /// The full traceback with file and line, if the host has one.
    pub traceback: Option<String>,
    /// What the state's `error` output gets: the exception object for Python, a string otherwise.
    pub value: Value,
}

impl ScriptError {
    pub fn new(message: impl Into<String>) -> ScriptError {
        let message = message.into();
        ScriptError { value: Value::Str(message.clone()), message, traceback: None }
    }
}

/// What a behaviour's `execute` produced.
#[derive(Clone, Debug)]
pub enum ScriptOutcome {
    /// The returned value, mapped to an outcome by the engine: id first, then name (spec 4.3).
    Returned(Value),
    /// The host resolved the returned value itself (e.g. with Python equality for objects).
    Outcome(OutcomeId),
    /// The returned value matches no outcome (its `repr`): the state aborts without `error` output.
    Unknown(String),
    /// An exception: the state aborts with output `error`.
    Failed(ScriptError),
}

/// Runs the behaviour of execution and decider states. Implementations are shared by all branches of all
/// runs, so they must be thread-safe; blocking calls a behaviour offers (waits) must not hold locks that
/// other branches need (for Python: the GIL).
pub trait ScriptHost: Send + Sync {
    /// A short name for messages (`python`, `native`).
    fn name(&self) -> &str;

    /// Runs `execute(self, inputs, outputs, gvm)`.
    fn execute(&self, call: &mut ScriptCall<'_>) -> ScriptOutcome;

    /// Runs `backward_execute(self, inputs, outputs, gvm)` if the behaviour has one (spec 5.12); the
    /// return value is ignored.
    fn backward_execute(&self, _call: &mut ScriptCall<'_>) -> Result<(), ScriptError> {
        Ok(())
    }

    /// Interrupts the running script of `context`'s state, which ignores its preemption (an asynchronous
    /// exception for Python). `false` if the host cannot. Hosts may instead offer a closure per run
    /// through [`ScriptContext::set_interrupt`].
    fn interrupt(&self, _context: &ScriptContext) -> bool {
        false
    }

    /// Whether the state has a backward behaviour.
    fn has_backward(&self, _state: &State) -> bool {
        false
    }

    /// The value of an `error` output the engine makes itself (RAFCON: `RuntimeError(message)`).
    fn make_error(&self, message: &str) -> Value {
        Value::Str(format!("RuntimeError: {message}"))
    }

    /// An exception of a builtin class the engine raises where RAFCON's own code raises it (`KeyError(key)`
    /// for a container output fed from a state that is not a child, spec 5.4), as the value of an `error`
    /// output.
    fn make_exception(&self, class: &str, argument: &str) -> Value {
        Value::Str(format!("{class}: {argument}"))
    }

    /// Prepares (compiles) a state's behaviour before a run; problems are reported, never fatal.
    fn prepare(&self, _state: &State, _script_file: Option<&Path>) -> Result<(), ScriptError> {
        Ok(())
    }
}

/// A native behaviour: a Rust closure run in place of a script.
pub type Behaviour = Arc<dyn Fn(&mut ScriptCall<'_>) -> ScriptOutcome + Send + Sync>;

/// The marker that selects a native behaviour in a `script.py`: a comment line
/// `# rafcon-native: NAME` (RAFCON itself would fail on such a script: it has no `execute`).
pub const NATIVE_MARKER: &str = "# rafcon-native:";

/// Runs Rust closures registered by name. A state uses behaviour `NAME` if its script contains the line
/// `# rafcon-native: NAME`, else the behaviour registered under the state's name. Other states go to the
/// fallback host (e.g. Python), or abort if there is none.
#[derive(Default, Clone)]
pub struct NativeHost {
    behaviours: HashMap<String, Behaviour>,
    backward: HashMap<String, Behaviour>,
    fallback: Option<Arc<dyn ScriptHost>>,
}

impl NativeHost {
    pub fn new() -> NativeHost {
        NativeHost::default()
    }

    /// Registers `f` under `name`.
    pub fn register(
        mut self,
        name: impl Into<String>,
        f: impl Fn(&mut ScriptCall<'_>) -> ScriptOutcome + Send + Sync + 'static,
    ) -> NativeHost {
        self.behaviours.insert(name.into(), Arc::new(f));
        self
    }

    /// Registers `f` as the `backward_execute` of behaviour `name` (its return value is ignored).
    pub fn register_backward(
        mut self,
        name: impl Into<String>,
        f: impl Fn(&mut ScriptCall<'_>) -> ScriptOutcome + Send + Sync + 'static,
    ) -> NativeHost {
        self.backward.insert(name.into(), Arc::new(f));
        self
    }

    /// The name a state's behaviour is registered under, if it has one.
    fn behaviour_name<'a>(&self, state: &'a State) -> Option<&'a str> {
        if let Some(script) = state.script()
            && let Some(name) = native_marker(script)
            && self.behaviours.contains_key(name)
        {
            return Some(name);
        }
        self.behaviours.contains_key(&state.name).then_some(state.name.as_str())
    }

    /// States without a native behaviour run on `host`.
    pub fn with_fallback(mut self, host: Arc<dyn ScriptHost>) -> NativeHost {
        self.fallback = Some(host);
        self
    }

    /// The behaviour selected for `state`, if any.
    pub fn behaviour_for(&self, state: &State) -> Option<&Behaviour> {
        self.behaviour_name(state).and_then(|n| self.behaviours.get(n))
    }
}

/// The `NAME` of a `# rafcon-native: NAME` line.
pub fn native_marker(script: &str) -> Option<&str> {
    script.lines().find_map(|l| l.trim().strip_prefix(NATIVE_MARKER)).map(str::trim).filter(|n| !n.is_empty())
}

impl ScriptHost for NativeHost {
    fn name(&self) -> &str {
        "native"
    }

    fn execute(&self, call: &mut ScriptCall<'_>) -> ScriptOutcome {
        match self.behaviour_for(call.state) {
            Some(b) => b(call),
            None => match &self.fallback {
                Some(h) => h.execute(call),
                None => ScriptOutcome::Failed(ScriptError::new(format!(
                    "RuntimeError: no native behaviour registered for state {:?}",
                    call.state.name
                ))),
            },
        }
    }

    fn backward_execute(&self, call: &mut ScriptCall<'_>) -> Result<(), ScriptError> {
        match (self.behaviour_name(call.state), &self.fallback) {
            (None, Some(h)) => h.backward_execute(call),
            (Some(name), _) => match self.backward.get(name) {
                Some(b) => match b(call) {
                    ScriptOutcome::Failed(e) => Err(e),
                    _ => Ok(()),
                },
                None => Ok(()),
            },
            (None, None) => Ok(()),
        }
    }

    fn has_backward(&self, state: &State) -> bool {
        match (self.behaviour_name(state), &self.fallback) {
            (None, Some(h)) => h.has_backward(state),
            (Some(name), _) => self.backward.contains_key(name),
            (None, None) => false,
        }
    }

    fn interrupt(&self, context: &ScriptContext) -> bool {
        match (self.behaviour_for(context.state()), &self.fallback) {
            (None, Some(h)) => h.interrupt(context),
            _ => false,
        }
    }

    fn make_error(&self, message: &str) -> Value {
        match &self.fallback {
            Some(h) => h.make_error(message),
            None => Value::Str(format!("RuntimeError: {message}")),
        }
    }

    fn make_exception(&self, class: &str, argument: &str) -> Value {
        match &self.fallback {
            Some(h) => h.make_exception(class, argument),
            None => Value::Str(format!("{class}: {argument}")),
        }
    }

    fn prepare(&self, state: &State, script_file: Option<&Path>) -> Result<(), ScriptError> {
        match (self.behaviour_for(state), &self.fallback) {
            (None, Some(h)) => h.prepare(state, script_file),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_native_marker_names_a_behaviour() {
        assert_eq!(native_marker("# rafcon-native: add_one\n"), Some("add_one"));
        assert_eq!(native_marker("def execute(self, i, o, g):\n    return 0\n"), None);
        assert_eq!(native_marker("#rafcon-native:\n"), None);
    }
}
