//! Data of a run (spec 5.4): inputs and their defaults, a container's scoped data, a child's outputs
//! merged into it, a container's outputs at its end, and the type checks that only log.

use super::RunShared;
use crate::bus::lock;
use crate::index::ContainerIndex;
use crate::ports::PortValues;
use crate::scoped::{ScopedChange, ScopedData, fan_in};
use crate::status::LogLevel;
use rafcon_model::{DataPort, DataPortId, State, StatePath, Value};
use std::sync::Arc;

/// RAFCON compat (spec 5.9): RAFCON stores an error under the key `error` of a state's input or output
/// data; if the state has a port named `error`, that port gets it.
pub(super) fn put_error(ports: &rafcon_model::IdMap<DataPortId, DataPort>, values: &mut PortValues, error: Value) {
    match ports.values().find(|p| p.name == "error") {
        Some(p) => {
            values.set(p.id, error.clone());
            values.error = Some(error);
        }
        None => values.error = Some(error),
    }
}

/// A `$name` default: the name of the global variable it refers to (spec 1.4).
pub(super) fn gvm_reference(v: &Value) -> Option<&str> {
    match v {
        Value::Str(s) if s.len() > 1 && s.starts_with('$') => Some(&s[1..]),
        _ => None,
    }
}

/// Whether a value visibly does not fit its port's type (only logged, spec 5.4); `int` and `float` are not
/// reported as mismatching each other. Decided without allocating for the common cases: this runs for
/// every port of every state.
pub(super) fn type_mismatch(v: &Value, port: &DataPort) -> bool {
    let t = port.data_type.name();
    let fits = match v {
        Value::None => true,
        _ if t == "object" => true,
        Value::Int(_) | Value::Float(_) | Value::BigInt(_) => matches!(t, "int" | "float" | "long"),
        Value::Bool(_) => matches!(t, "bool" | "int" | "float"),
        Value::Str(_) => matches!(t, "str" | "unicode" | "basestring"),
        Value::List(_) | Value::Numbers(_) => t == "list",
        Value::Tuple(_) => t == "tuple",
        Value::Dict(_) => t == "dict",
        _ => return v.fits_type(&port.data_type) == Some(false),
    };
    !fits
}

pub(super) fn short_repr(v: &Value) -> String {
    let r = v.repr();
    if r.chars().count() > 80 { format!("{}…", r.chars().take(80).collect::<String>()) } else { r }
}

impl RunShared {
    /// The value an input starts from: its default (a library state's runtime value per its flag), with a
    /// `$name` reference resolved against the global variables.
    pub(super) fn input_default(&self, state: &State, port: &DataPort, path: &Arc<StatePath>) -> Value {
        let v = match state.library() {
            Some(l) => l.effective_input_default(port),
            None => &port.default_value,
        };
        match gvm_reference(v) {
            Some(name) => match self.gvm.get(name) {
                Some(v) => v,
                None => {
                    self.log(
                        Some(path),
                        LogLevel::ERROR,
                        format!(
                            "input {:?} of state {:?} refers to global variable {name:?}, which does not exist; None is used",
                            port.name, state.name
                        ),
                    );
                    Value::None
                }
            },
            None => v.clone(),
        }
    }

    pub(super) fn output_defaults(state: &State) -> PortValues {
        PortValues::from_ports(&state.output_data_ports, |p| match state.library() {
            Some(l) => l.effective_output_default(p).clone(),
            None => p.default_value.clone(),
        })
    }

    /// The root's inputs: defaults with `$` resolution (spec 5.2).
    pub fn root_inputs(&self, root: &State, path: &Arc<StatePath>) -> PortValues {
        PortValues::from_ports(&root.input_data_ports, |p| self.input_default(root, p, path))
    }

    /// A child's inputs: defaults, overridden by the newest value flowing in (spec 5.4). `pos`: the child's
    /// position in the index.
    pub(super) fn child_inputs(
        &self,
        idx: &ContainerIndex,
        pos: Option<u32>,
        child: &State,
        scoped: &ScopedData,
        path: &Arc<StatePath>,
    ) -> PortValues {
        PortValues::from_ports(&child.input_data_ports, |p| {
            let sources = pos.map_or(&[][..], |pos| idx.sources_at(pos, p.id));
            // A source that was not written (not run yet, or a dangling flow) offers nothing.
            let newest =
                fan_in(sources.iter().filter_map(|(s, k)| scoped.get_port(s, *k))).filter(|e| !e.value.is_none());
            match newest {
                Some(e) => e.value.clone(),
                None => self.input_default(child, p, path),
            }
        })
    }

    /// Container start: scoped variables at their defaults, the inputs, then input → scoped variable flows.
    pub(super) fn setup_scoped(
        &self,
        state: &State,
        inputs: &PortValues,
        scoped: &mut ScopedData,
        mut delta: Option<&mut Vec<ScopedChange>>,
    ) {
        let me = &state.id;
        let Some(c) = state.container() else { return };
        for sv in c.scoped_variables.values() {
            scoped.write((me.clone(), sv.id), sv.default_value.clone(), me, delta.as_deref_mut());
        }
        for (id, v) in &inputs.ports {
            scoped.write((me.clone(), *id), v.clone(), me, delta.as_deref_mut());
        }
        for f in c.data_flows.values() {
            if f.from_state == *me
                && f.to_state == *me
                && state.input_data_ports.contains_key(&f.from_key)
                && c.scoped_variables.contains_key(&f.to_key)
                && let Some(v) = inputs.get(f.from_key)
            {
                scoped.write((me.clone(), f.to_key), v.clone(), me, delta.as_deref_mut());
            }
        }
    }

    /// Writes the scoped data recorded for a replayed container over its fresh table (spec 5.10.2).
    pub(super) fn restore_replayed(
        &self,
        path: &StatePath,
        scoped: &mut ScopedData,
        mut delta: Option<&mut Vec<ScopedChange>>,
    ) {
        let entries = {
            let mut r = lock(&self.replay);
            if r.is_empty() {
                return;
            }
            r.remove(path)
        };
        for (key, value) in entries.into_iter().flatten() {
            let writer = key.0.clone();
            scoped.write(key, value, &writer, delta.as_deref_mut());
        }
    }

    /// Writes a finished child's outputs into the scoped data (spec 5.4 "after a child finished"). `pos`: the
    /// child's position in the index.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn merge_outputs(
        &self,
        idx: &ContainerIndex,
        pos: Option<u32>,
        child: &State,
        outputs: &PortValues,
        scoped: &mut ScopedData,
        mut delta: Option<&mut Vec<ScopedChange>>,
        path: &Arc<StatePath>,
    ) {
        let me = &idx.state.id;
        for (id, v) in &outputs.ports {
            let Some(port) = child.output_data_ports.get(id) else { continue };
            if v.is_none() {
                self.log(
                    Some(path),
                    LogLevel::VERBOSE,
                    format!("The value of output port {:?} of state {:?} is 'None'", port.name, child.name),
                );
            } else if type_mismatch(v, port) {
                self.log(
                    Some(path),
                    LogLevel::ERROR,
                    format!(
                        "output port {:?} of state {:?} has type {} but got a value of type {}: {}",
                        port.name,
                        child.name,
                        port.data_type,
                        v.python_type_name(),
                        short_repr(v)
                    ),
                );
            }
            scoped.write((child.id.clone(), *id), v.clone(), &child.id, delta.as_deref_mut());
            for sv in pos.map_or(&[][..], |pos| idx.scoped_targets_at(pos, *id)) {
                scoped.write((me.clone(), *sv), v.clone(), &child.id, delta.as_deref_mut());
            }
        }
    }

    /// A container's outputs at its end: the newest value flowing into each output (`None` included), else
    /// its initial value. `Err` with the `KeyError` the container aborts with when a flow into an output
    /// comes from a state that is not a child and offers no value (RAFCON compat, spec 5.4: RAFCON looks
    /// the source state up among the children to log that it wrote nothing); the outputs before it are set.
    pub(super) fn container_outputs(
        &self,
        idx: &ContainerIndex,
        scoped: &ScopedData,
        outputs: &mut PortValues,
        path: &Arc<StatePath>,
    ) -> Result<(), Value> {
        let state = &idx.state;
        for port in state.output_data_ports.values() {
            let mut offered = Vec::new();
            for (s, k) in idx.own_sources(port.id) {
                match scoped.get_port(s, *k) {
                    Some(e) => offered.push(e),
                    None if idx.position(s).is_none() => {
                        self.log(
                            Some(path),
                            LogLevel::ERROR,
                            format!(
                                "output {:?} of state {:?} is fed by a data flow from {s} {k}, which is no value of the state or its children",
                                port.name, state.name
                            ),
                        );
                        return Err(self.host.make_exception("KeyError", s.as_str()));
                    }
                    None => {}
                }
            }
            if let Some(e) = fan_in(offered) {
                outputs.set(port.id, e.value.clone());
            }
        }
        self.check_types(state, &state.output_data_ports, outputs, "output", path);
        Ok(())
    }

    pub(super) fn check_types(
        &self,
        state: &State,
        ports: &rafcon_model::IdMap<DataPortId, DataPort>,
        values: &PortValues,
        what: &str,
        path: &Arc<StatePath>,
    ) {
        for (id, v) in &values.ports {
            if let Some(port) = ports.get(id)
                && type_mismatch(v, port)
            {
                self.log(
                    Some(path),
                    LogLevel::ERROR,
                    format!(
                        "{what} port {:?} of state {:?} has type {} but got a value of type {}: {}",
                        port.name,
                        state.name,
                        port.data_type,
                        v.python_type_name(),
                        short_repr(v)
                    ),
                );
            }
        }
    }
}
