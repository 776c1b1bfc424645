//! Reading the elements of a `core_data.json` as strictly as RAFCON 2.5.2 does: the [`Reader`] with its
//! diagnostics, outcomes, ports, transitions, data flows, runtime values — each element's class, keys and types.

use crate::classes::{self, Class, Resolved};
use rafcon_model::{
    DataFlow, DataFlowId, DataPort, DataPortId, DataType, Diagnostic, IdMap, Json, Outcome, OutcomeId, StateId,
    StateType, Transition, TransitionId, Value, reserved_outcomes,
    value::{convert_default, parse_python_int},
};
use std::collections::BTreeMap;
use std::path::Path;

pub(super) const QUALNAME: &str = "__jsonqualname__";
pub(super) const Q_INCOME: &str = "rafcon.core.state_elements.logical_port.Income";
pub(super) const Q_OUTCOME: &str = "rafcon.core.state_elements.logical_port.Outcome";
pub(super) const Q_INPUT: &str = "rafcon.core.state_elements.data_port.InputDataPort";
pub(super) const Q_OUTPUT: &str = "rafcon.core.state_elements.data_port.OutputDataPort";
pub(super) const Q_SCOPED: &str = "rafcon.core.state_elements.scope.ScopedVariable";
pub(super) const Q_TRANSITION: &str = "rafcon.core.state_elements.transition.Transition";
pub(super) const Q_DATA_FLOW: &str = "rafcon.core.state_elements.data_flow.DataFlow";

/// Messages quote values; a huge value is cut to this many characters.
pub(super) const QUOTE_MAX: usize = 200;

/// Collects the problems of one file.
pub(crate) struct Reader<'a> {
    pub file: &'a Path,
    pub diags: Vec<Diagnostic>,
    pub fatal: bool,
    /// Config `LIBRARY_RECOVERY_MODE`: default values of any type are kept.
    pub recovery: bool,
}

impl<'a> Reader<'a> {
    pub fn new(file: &'a Path) -> Reader<'a> {
        Reader { file, diags: Vec::new(), fatal: false, recovery: false }
    }

    pub fn error(&mut self, code: &str, msg: String) {
        self.diags.push(Diagnostic::error(code, msg).in_file(self.file));
        self.fatal = true;
    }

    /// An error the state is still built with, because a repair is known (what `rafcon save --force` then
    /// writes, as the message says).
    pub fn error_repaired(&mut self, code: &str, msg: String) {
        self.diags.push(Diagnostic::error(code, msg).in_file(self.file));
    }

    pub fn warn(&mut self, code: &str, msg: String) {
        self.diags.push(Diagnostic::warning(code, msg).in_file(self.file));
    }

    /// RAFCON compat (spec 2.3): reports what RAFCON's JSON decoder cannot decode anywhere in the file (an
    /// unknown `__jsonqualname__` or `__type__`, also inside default values).
    pub fn decoder_problems(&mut self, j: &Json) {
        for (code, p) in classes::decoder_problems(j) {
            self.error(code, format!("RAFCON cannot decode {p}"));
        }
    }
}

/// A message's rendering of a value, cut if huge.
pub(super) fn quote(s: &str) -> String {
    match s.char_indices().nth(QUOTE_MAX) {
        Some((cut, _)) => format!("{}…", &s[..cut]),
        None => s.to_string(),
    }
}

/// The state type a `__jsonqualname__` names (the legacy names included; spec 1.5).
pub(crate) fn state_type_of(q: &str) -> Option<StateType> {
    Some(match classes::resolve(q).ok()? {
        Resolved::Rafcon(Class::ExecutionState) => StateType::Execution,
        Resolved::Rafcon(Class::HierarchyState) => StateType::Hierarchy,
        Resolved::Rafcon(Class::PreemptiveConcurrencyState) => StateType::PreemptiveConcurrency,
        Resolved::Rafcon(Class::BarrierConcurrencyState) => StateType::BarrierConcurrency,
        Resolved::Rafcon(Class::DeciderState) => StateType::Decider,
        Resolved::Rafcon(Class::LibraryState) => StateType::Library,
        _ => return None,
    })
}

/// The entries of a JSON object, taken apart field by field (Python's dict semantics: the last of
/// repeated keys counts).
pub(super) struct Fields(pub(super) Vec<(String, Json)>);

impl Fields {
    pub(super) fn get(&self, key: &str) -> Option<&Json> {
        self.0.iter().rev().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    pub(super) fn has(&self, key: &str) -> bool {
        self.0.iter().any(|(k, _)| k == key)
    }

    /// Removes the key and returns its (last) value.
    pub(super) fn take(&mut self, key: &str) -> Option<Json> {
        let mut found = None;
        self.0.retain_mut(|(k, v)| {
            if k == key {
                found = Some(std::mem::replace(v, Json::Null));
                false
            } else {
                true
            }
        });
        found
    }

    pub(super) fn class(&self) -> Option<Result<Resolved, String>> {
        match self.get(QUALNAME)? {
            Json::Str(q) => Some(classes::resolve(q)),
            // Reported by the decoder check.
            _ => Some(Err(String::new())),
        }
    }
}

/// Python's `int` for an id: JSON ints only (bools are not ids).
pub(super) fn int_of(j: &Json) -> Option<i64> {
    match j {
        Json::Int(i) => Some(*i),
        _ => None,
    }
}

pub(super) fn opt_int(j: Option<&Json>) -> Result<Option<i64>, ()> {
    match j {
        None | Some(Json::Null) => Ok(None),
        Some(Json::Int(i)) => Ok(Some(*i)),
        _ => Err(()),
    }
}

pub(super) fn opt_str(j: Option<&Json>) -> Result<Option<String>, ()> {
    match j {
        None | Some(Json::Null) => Ok(None),
        Some(Json::Str(s)) => Ok(Some(s.clone())),
        _ => Err(()),
    }
}

impl Reader<'_> {
    /// The fields of an element of class `expected` (one of them), or `None` after reporting why it is not
    /// one. RAFCON constructs every element from its `__jsonqualname__`; one without is a plain dict, which
    /// RAFCON's state refuses.
    pub(super) fn element(&mut self, j: Json, what: &str, expected: &[Class]) -> Option<(Class, Fields)> {
        let Json::Object(entries) = j else {
            self.error("element-invalid", format!("{what} must be an object, found {}", j.kind()));
            return None;
        };
        let fields = Fields(entries);
        match fields.class() {
            None => {
                self.error("element-invalid", format!("{what} has no __jsonqualname__"));
                None
            }
            Some(Ok(Resolved::Rafcon(c))) if expected.contains(&c) => Some((c, fields)),
            Some(Ok(_)) => {
                let q = fields.get(QUALNAME).and_then(Json::as_str).unwrap_or_default();
                self.error("unknown-class", format!("{what}: __jsonqualname__ {q:?} is no {:?}", expected[0]));
                None
            }
            // Already reported by the decoder check.
            Some(Err(_)) => {
                self.fatal = true;
                None
            }
        }
    }

    /// A required field (RAFCON: `KeyError` when it is missing).
    pub(super) fn required<'f>(&mut self, f: &'f Fields, key: &str, what: &str) -> Option<&'f Json> {
        let v = f.get(key);
        if v.is_none() {
            self.error("key-missing", format!("{what} has no {key:?}"));
        }
        v
    }

    /// Checks that an element's id agrees with its key and is not used twice in the map; returns whether the
    /// element may be inserted. RAFCON refuses a key that is not the element's id, except for data flows.
    pub(super) fn check_id(&mut self, taken: bool, key: &str, id: i64, what: &str, key_must_match: bool) -> bool {
        if parse_python_int(key) != Some(id) {
            if key_must_match {
                self.error("id-key-mismatch", format!("{what} is stored under key {key:?} but has id {id}"));
                return false;
            }
            self.warn("id-key-mismatch", format!("{what} is stored under key {key:?} but has id {id}; the id is used"));
        }
        if taken {
            self.error("id-duplicate", format!("{what}: id {id} is used twice; the second element is ignored"));
            return false;
        }
        true
    }

    /// The entries of a map of elements. RAFCON requires the map (a `KeyError` if missing, a `TypeError` if it
    /// is no dict); `required: false` for the optional ones. Outcomes, ports and scoped variables may be
    /// `null` (none), transitions and data flows may not.
    pub(super) fn entries(&mut self, j: Option<Json>, what: &str, state: &str, required: bool) -> Vec<(String, Json)> {
        let nullable = !matches!(what, "transitions" | "data_flows");
        match j {
            Some(Json::Object(e)) => e,
            None if !required => Vec::new(),
            Some(Json::Null) if nullable => Vec::new(),
            None => {
                self.error("key-missing", format!("state {state}: core_data.json has no {what:?}"));
                Vec::new()
            }
            Some(other) => {
                self.error("wrong-type", format!("state {state}: {what} must be an object, found {}", other.kind()));
                Vec::new()
            }
        }
    }

    /// `checked`: RAFCON checks that each outcome is stored under its id (not for library states, which it
    /// builds without checks).
    pub(super) fn outcomes(&mut self, j: Option<Json>, state: &str, checked: bool) -> IdMap<OutcomeId, Outcome> {
        let mut out = IdMap::new();
        for (key, o) in self.entries(j, "outcomes", state, true) {
            let what = format!("outcome {key:?} of state {state}");
            let Some((_, f)) = self.element(o, &what, &[Class::Outcome]) else { continue };
            let (Some(id), Some(name)) = (self.required(&f, "outcome_id", &what), self.required(&f, "name", &what))
            else {
                continue;
            };
            match (int_of(id), name) {
                (Some(id), Json::Str(name)) if !name.is_empty() => {
                    if self.check_id(out.contains_key(&OutcomeId(id)), &key, id, &what, checked) {
                        out.insert(OutcomeId(id), Outcome { id: OutcomeId(id), name: name.clone() });
                    }
                }
                _ => self.error("outcome-invalid", format!("{what} needs an integer outcome_id and a non-empty name")),
            }
        }
        // RAFCON compat (spec 1.3): the reserved outcomes are always there.
        for (id, o) in reserved_outcomes() {
            out.entry(id).or_insert(o);
        }
        out
    }

    /// A port's `data_type`: `null` (NoneType), a `{"__type__": …}` or a type name.
    pub(super) fn data_type(&mut self, j: Option<&Json>, what: &str) -> DataType {
        match j {
            Some(t) if t.get("__type__").is_some() => match t.get("__type__").and_then(Json::as_str) {
                Some(s) => DataType::from_type_string(s),
                // Reported by the decoder check.
                None => DataType::none_type(),
            },
            Some(Json::Str(s)) => {
                if let Err(e) = classes::check_type_name(s, true) {
                    self.error("data-type-invalid", format!("{what}: data_type {e}"));
                }
                DataType::from_type_string(s)
            }
            None | Some(Json::Null) => DataType::none_type(),
            Some(other) => {
                self.error("data-type-invalid", format!("{what}: data_type must be a type, found {}", other.kind()));
                DataType::none_type()
            }
        }
    }

    pub(super) fn ports(
        &mut self,
        j: Option<Json>,
        group: &str,
        scoped: bool,
        state: &str,
        required: bool,
    ) -> IdMap<DataPortId, DataPort> {
        let mut out = IdMap::new();
        // RAFCON compat (spec 2.3): the input and output maps take any data port class (old machines have
        // plain `DataPort`s); scoped variables must be `ScopedVariable`s.
        let classes: &[Class] = if scoped {
            &[Class::ScopedVariable]
        } else {
            &[Class::DataPort, Class::InputDataPort, Class::OutputDataPort, Class::ScopedVariable]
        };
        for (key, p) in self.entries(j, group, state, required) {
            let what = format!("{group} {key:?} of state {state}");
            let Some((class, mut f)) = self.element(p, &what, classes) else { continue };
            // RAFCON compat (spec 2.5): scoped variables of old files have `scoped_variable_id`.
            let id_key = if class == Class::ScopedVariable && f.has("scoped_variable_id") {
                "scoped_variable_id"
            } else {
                "data_port_id"
            };
            let id = self.required(&f, id_key, &what).map(int_of);
            let name = self.required(&f, "name", &what).map(|n| n.as_str().map(str::to_string));
            let data_type =
                self.required(&f, "data_type", &what).is_some().then(|| self.data_type(f.get("data_type"), &what));
            let Some(default) = f.take("default_value") else {
                self.error("key-missing", format!("{what} has no \"default_value\""));
                continue;
            };
            let (Some(id), Some(name), Some(data_type)) = (id, name, data_type) else { continue };
            let Some(id) = id else {
                self.error("id-key-mismatch", format!("{what} needs an integer {id_key} equal to its key"));
                continue;
            };
            let name = match name {
                Some(n) if !n.is_empty() => n,
                _ => {
                    self.error("port-invalid", format!("{what} needs a non-empty string name"));
                    continue;
                }
            };
            let default_value = match Value::from_json(default) {
                // RAFCON compat (spec 1.4, 2.10): a string default is converted; failing that, the load fails.
                Value::Str(s) => match convert_default(&s, &data_type) {
                    Ok(v) => v,
                    Err(e) => {
                        self.error("default-value-invalid", format!("{what}: {}", quote(&e.to_string())));
                        Value::Str(s)
                    }
                },
                // RAFCON compat (spec 1.4): a scoped variable is built with type checks (ports are not).
                v if scoped && !self.recovery && v.fits_type(&data_type) == Some(false) => {
                    self.error_repaired(
                        "default-type-mismatch",
                        format!(
                            "{what}: default value {} is not of type {data_type}, which RAFCON refuses for a scoped \
                             variable (rafcon save --force writes None)",
                            quote(&v.repr())
                        ),
                    );
                    Value::None
                }
                v => v,
            };
            if self.check_id(out.contains_key(&DataPortId(id)), &key, id, &what, true) {
                out.insert(DataPortId(id), DataPort { id: DataPortId(id), name, data_type, default_value });
            }
        }
        out
    }

    pub(super) fn transitions(
        &mut self,
        j: Option<Json>,
        own: &StateId,
        state: &str,
    ) -> BTreeMap<TransitionId, Transition> {
        let mut out = BTreeMap::new();
        for (key, t) in self.entries(j, "transitions", state, true) {
            let what = format!("transition {key:?} of state {state}");
            let Some((_, f)) = self.element(t, &what, &[Class::Transition]) else { continue };
            let keys = ["transition_id", "from_state", "from_outcome", "to_state", "to_outcome"];
            if keys.iter().map(|k| self.required(&f, k, &what).is_some()).filter(|present| !present).count() > 0 {
                continue;
            }
            let fields = (
                opt_str(f.get("from_state")),
                opt_int(f.get("from_outcome")),
                opt_str(f.get("to_state")),
                opt_int(f.get("to_outcome")),
            );
            match (f.get("transition_id").and_then(int_of), fields) {
                (Some(id), (Ok(fs), Ok(fo), Ok(ts), Ok(to))) => {
                    let mut from_state = fs.map(StateId::new);
                    // RAFCON compat (spec 1.7): from the container itself without outcome = start transition.
                    if from_state.as_ref() == Some(own) && fo.is_none() {
                        from_state = None;
                    }
                    if !self.check_id(out.contains_key(&TransitionId(id)), &key, id, &what, true) {
                        continue;
                    }
                    let id = TransitionId(id);
                    out.insert(
                        id,
                        Transition { id, from_state, from_outcome: fo.map(OutcomeId), to_state: ts.map(StateId::new), to_outcome: to.map(OutcomeId) },
                    );
                }
                _ => self.error(
                    "transition-invalid",
                    format!("{what} needs an integer transition_id, state ids as strings or null and outcome ids as integers or null"),
                ),
            }
        }
        out
    }

    pub(super) fn data_flows(&mut self, j: Option<Json>, state: &str) -> BTreeMap<DataFlowId, DataFlow> {
        let mut out = BTreeMap::new();
        for (key, f) in self.entries(j, "data_flows", state, true) {
            let what = format!("data flow {key:?} of state {state}");
            let Some((_, f)) = self.element(f, &what, &[Class::DataFlow]) else { continue };
            let keys = ["data_flow_id", "from_state", "from_key", "to_state", "to_key"];
            if keys.iter().map(|k| self.required(&f, k, &what).is_some()).filter(|present| !present).count() > 0 {
                continue;
            }
            // RAFCON compat (spec 2.10): a data flow without id gets one (here: its key).
            let id = match f.get("data_flow_id") {
                Some(Json::Null) => parse_python_int(&key),
                other => other.and_then(int_of),
            };
            let fs = f.get("from_state").and_then(Json::as_str);
            let fk = f.get("from_key").and_then(int_of);
            let ts = f.get("to_state").and_then(Json::as_str);
            let tk = f.get("to_key").and_then(int_of);
            match (id, fs, fk, ts, tk) {
                (Some(id), Some(fs), Some(fk), Some(ts), Some(tk)) => {
                    if !self.check_id(out.contains_key(&DataFlowId(id)), &key, id, &what, false) {
                        continue;
                    }
                    let id = DataFlowId(id);
                    out.insert(
                        id,
                        DataFlow {
                            id,
                            from_state: StateId::new(fs),
                            from_key: DataPortId(fk),
                            to_state: StateId::new(ts),
                            to_key: DataPortId(tk),
                        },
                    );
                }
                _ => self.error(
                    "data-flow-invalid",
                    format!(
                        "{what} needs an integer data_flow_id, from_key and to_key and string from_state and to_state"
                    ),
                ),
            }
        }
        out
    }

    pub(super) fn runtime_values(&mut self, j: Option<Json>, what: &str, state: &str) -> IdMap<DataPortId, Value> {
        let mut out = IdMap::new();
        for (key, v) in self.entries(j, what, state, true) {
            match parse_python_int(&key) {
                Some(id) => {
                    out.insert(DataPortId(id), Value::from_json(v));
                }
                None => self.warn("runtime-value-invalid", format!("{what}: key {key:?} is not a port id; ignored")),
            }
        }
        out
    }

    pub(super) fn flags(&mut self, j: Option<Json>, what: &str, state: &str) -> IdMap<DataPortId, bool> {
        let mut out = IdMap::new();
        for (key, v) in self.entries(j, what, state, true) {
            match (parse_python_int(&key), v) {
                (Some(id), Json::Bool(b)) => {
                    out.insert(DataPortId(id), b);
                }
                // RAFCON compat (spec 1.5): an entry for a port the library does not have is deleted from both
                // maps, which fails for a key the runtime values lack.
                (None, _) => self.error(
                    "runtime-value-invalid",
                    format!("{what}: key {key:?} is not a port id (RAFCON fails with a KeyError)"),
                ),
                _ => self.warn(
                    "runtime-value-invalid",
                    format!("{what}: entry {key:?} must map a port id to true or false; ignored"),
                ),
            }
        }
        out
    }
}
