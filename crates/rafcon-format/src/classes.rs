//! What RAFCON 2.5.2's JSON decoder resolves (spec 1.5, 2.3): the `__jsonqualname__` of every object is
//! imported and constructed, every `__type__` resolved, in any position of a file (default values too).
//! This module knows which names resolve and to what, so that a file RAFCON cannot decode is an error here.

use rafcon_model::Json;
use rafcon_model::fxhash::FxHashMap;

/// The classes of RAFCON's own modules a file may name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Class {
    ExecutionState,
    HierarchyState,
    BarrierConcurrencyState,
    DeciderState,
    PreemptiveConcurrencyState,
    LibraryState,
    /// Abstract: loads, but cannot run.
    ContainerState,
    /// Abstract: its constructor refuses the fields of a state.
    ConcurrencyState,
    /// Abstract: `from_dict` raises `NotImplementedError`.
    State,
    Income,
    Outcome,
    DataPort,
    InputDataPort,
    OutputDataPort,
    ScopedVariable,
    ScopedData,
    Transition,
    DataFlow,
    /// Abstract state element classes.
    StateElement,
    LogicalPort,
}

/// RAFCON compat (spec 1.5, verified 2.5.2): the exact legacy names RAFCON 2.5 maps
/// (`rafcon.utils.storage_utils.substitute_modules`), to the names they stand for.
const LEGACY: &[(&str, &str)] = &[
    ("rafcon.statemachine.data_flow.DataFlow", "rafcon.core.state_elements.data_flow.DataFlow"),
    ("rafcon.statemachine.data_port.DataPort", "rafcon.core.state_elements.data_port.DataPort"),
    ("rafcon.statemachine.data_port.InputDataPort", "rafcon.core.state_elements.data_port.InputDataPort"),
    ("rafcon.statemachine.data_port.OutputDataPort", "rafcon.core.state_elements.data_port.OutputDataPort"),
    ("rafcon.statemachine.scope.ScopedData", "rafcon.core.state_elements.scope.ScopedData"),
    ("rafcon.statemachine.scope.ScopedVariable", "rafcon.core.state_elements.scope.ScopedVariable"),
    ("rafcon.statemachine.state_element.StateElement", "rafcon.core.state_elements.state_element.StateElement"),
    ("rafcon.statemachine.transition.Transition", "rafcon.core.state_elements.transition.Transition"),
    ("rafcon.statemachine.outcome.Outcome", "rafcon.core.state_elements.logical_port.Outcome"),
    ("rafcon.statemachine.state_elements.data_flow.DataFlow", "rafcon.core.state_elements.data_flow.DataFlow"),
    ("rafcon.statemachine.state_elements.data_port.DataPort", "rafcon.core.state_elements.data_port.DataPort"),
    (
        "rafcon.statemachine.state_elements.data_port.InputDataPort",
        "rafcon.core.state_elements.data_port.InputDataPort",
    ),
    (
        "rafcon.statemachine.state_elements.data_port.OutputDataPort",
        "rafcon.core.state_elements.data_port.OutputDataPort",
    ),
    ("rafcon.statemachine.state_elements.scope.ScopedData", "rafcon.core.state_elements.scope.ScopedData"),
    ("rafcon.statemachine.state_elements.scope.ScopedVariable", "rafcon.core.state_elements.scope.ScopedVariable"),
    (
        "rafcon.statemachine.state_elements.state_element.StateElement",
        "rafcon.core.state_elements.state_element.StateElement",
    ),
    ("rafcon.statemachine.state_elements.transition.Transition", "rafcon.core.state_elements.transition.Transition"),
    ("rafcon.statemachine.state_elements.outcome.Outcome", "rafcon.core.state_elements.logical_port.Outcome"),
    (
        "rafcon.statemachine.states.barrier_concurrency_state.BarrierConcurrencyState",
        "rafcon.core.states.barrier_concurrency_state.BarrierConcurrencyState",
    ),
    (
        "rafcon.statemachine.states.barrier_concurrency_state.DeciderState",
        "rafcon.core.states.barrier_concurrency_state.DeciderState",
    ),
    (
        "rafcon.statemachine.states.concurrency_state.ConcurrencyState",
        "rafcon.core.states.concurrency_state.ConcurrencyState",
    ),
    ("rafcon.statemachine.states.container_state.ContainerState", "rafcon.core.states.container_state.ContainerState"),
    ("rafcon.statemachine.states.execution_state.ExecutionState", "rafcon.core.states.execution_state.ExecutionState"),
    ("rafcon.statemachine.states.hierarchy_state.HierarchyState", "rafcon.core.states.hierarchy_state.HierarchyState"),
    ("rafcon.statemachine.states.library_state.LibraryState", "rafcon.core.states.library_state.LibraryState"),
    (
        "rafcon.statemachine.states.preemptive_concurrency_state.PreemptiveConcurrencyState",
        "rafcon.core.states.preemptive_concurrency_state.PreemptiveConcurrencyState",
    ),
    ("rafcon.statemachine.states.state.State", "rafcon.core.states.state.State"),
    ("rafcon.core.state_elements.outcome.Outcome", "rafcon.core.state_elements.logical_port.Outcome"),
];

/// Every name under `rafcon.core` that resolves to one of its state or state element classes in RAFCON
/// 2.5.2: each class in its own module, and where a module of RAFCON imports it, under that module too
/// (`rafcon.core.states.barrier_concurrency_state.ExecutionState` loads; `…hierarchy_state.ExecutionState`
/// does not). Found by listing the attributes of every module of `rafcon.core`.
const NAMES: &[(&str, Class)] = &[
    ("rafcon.core.states.execution_state.ExecutionState", Class::ExecutionState),
    ("rafcon.core.states.barrier_concurrency_state.ExecutionState", Class::ExecutionState),
    ("rafcon.core.states.hierarchy_state.HierarchyState", Class::HierarchyState),
    ("rafcon.core.states.barrier_concurrency_state.BarrierConcurrencyState", Class::BarrierConcurrencyState),
    ("rafcon.core.states.barrier_concurrency_state.DeciderState", Class::DeciderState),
    ("rafcon.core.states.preemptive_concurrency_state.PreemptiveConcurrencyState", Class::PreemptiveConcurrencyState),
    ("rafcon.core.states.library_state.LibraryState", Class::LibraryState),
    ("rafcon.core.states.container_state.LibraryState", Class::LibraryState),
    ("rafcon.core.states.container_state.ContainerState", Class::ContainerState),
    ("rafcon.core.states.barrier_concurrency_state.ContainerState", Class::ContainerState),
    ("rafcon.core.states.concurrency_state.ContainerState", Class::ContainerState),
    ("rafcon.core.states.hierarchy_state.ContainerState", Class::ContainerState),
    ("rafcon.core.states.concurrency_state.ConcurrencyState", Class::ConcurrencyState),
    ("rafcon.core.states.barrier_concurrency_state.ConcurrencyState", Class::ConcurrencyState),
    ("rafcon.core.states.preemptive_concurrency_state.ConcurrencyState", Class::ConcurrencyState),
    ("rafcon.core.states.state.State", Class::State),
    ("rafcon.core.states.container_state.State", Class::State),
    ("rafcon.core.states.execution_state.State", Class::State),
    ("rafcon.core.states.library_state.State", Class::State),
    ("rafcon.core.state_elements.logical_port.Income", Class::Income),
    ("rafcon.core.states.state.Income", Class::Income),
    ("rafcon.core.state_elements.logical_port.Outcome", Class::Outcome),
    ("rafcon.core.states.barrier_concurrency_state.Outcome", Class::Outcome),
    ("rafcon.core.states.concurrency_state.Outcome", Class::Outcome),
    ("rafcon.core.states.container_state.Outcome", Class::Outcome),
    ("rafcon.core.states.execution_state.Outcome", Class::Outcome),
    ("rafcon.core.states.hierarchy_state.Outcome", Class::Outcome),
    ("rafcon.core.states.preemptive_concurrency_state.Outcome", Class::Outcome),
    ("rafcon.core.states.state.Outcome", Class::Outcome),
    ("rafcon.core.storage.storage.Outcome", Class::Outcome),
    ("rafcon.core.state_elements.logical_port.LogicalPort", Class::LogicalPort),
    ("rafcon.core.state_elements.data_port.DataPort", Class::DataPort),
    ("rafcon.core.state_elements.scope.DataPort", Class::DataPort),
    ("rafcon.core.states.state.DataPort", Class::DataPort),
    ("rafcon.core.state_elements.data_port.InputDataPort", Class::InputDataPort),
    ("rafcon.core.states.state.InputDataPort", Class::InputDataPort),
    ("rafcon.core.storage.storage.InputDataPort", Class::InputDataPort),
    ("rafcon.core.state_elements.data_port.OutputDataPort", Class::OutputDataPort),
    ("rafcon.core.states.container_state.OutputDataPort", Class::OutputDataPort),
    ("rafcon.core.states.state.OutputDataPort", Class::OutputDataPort),
    ("rafcon.core.storage.storage.OutputDataPort", Class::OutputDataPort),
    ("rafcon.core.state_elements.scope.ScopedVariable", Class::ScopedVariable),
    ("rafcon.core.states.container_state.ScopedVariable", Class::ScopedVariable),
    ("rafcon.core.state_elements.scope.ScopedData", Class::ScopedData),
    ("rafcon.core.states.container_state.ScopedData", Class::ScopedData),
    ("rafcon.core.states.state.ScopedData", Class::ScopedData),
    ("rafcon.core.state_elements.transition.Transition", Class::Transition),
    ("rafcon.core.states.container_state.Transition", Class::Transition),
    ("rafcon.core.state_elements.data_flow.DataFlow", Class::DataFlow),
    ("rafcon.core.states.container_state.DataFlow", Class::DataFlow),
    ("rafcon.core.state_elements.state_element.StateElement", Class::StateElement),
    ("rafcon.core.state_elements.data_flow.StateElement", Class::StateElement),
    ("rafcon.core.state_elements.data_port.StateElement", Class::StateElement),
    ("rafcon.core.state_elements.logical_port.StateElement", Class::StateElement),
    ("rafcon.core.state_elements.scope.StateElement", Class::StateElement),
    ("rafcon.core.state_elements.transition.StateElement", Class::StateElement),
    ("rafcon.core.states.container_state.StateElement", Class::StateElement),
    ("rafcon.core.states.state.StateElement", Class::StateElement),
];

/// What a `__jsonqualname__` resolves to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Resolved {
    /// One of RAFCON's classes.
    Rafcon(Class),
    /// A builtin (`__builtin__.tuple`, `__builtin__.set`, …).
    Builtin,
    /// A class of another module (`numpy.ndarray`): whether it exists only Python knows.
    Foreign,
}

/// Resolves a `__jsonqualname__` as RAFCON does: the legacy names mapped, then the class imported. `Err`
/// says why RAFCON cannot (an unknown `rafcon` module or class, a name that is no dotted path, an unknown
/// builtin).
pub(crate) fn resolve(qualname: &str) -> Result<Resolved, String> {
    static TABLE: std::sync::OnceLock<FxHashMap<&'static str, Class>> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        let mut m: FxHashMap<&'static str, Class> = NAMES.iter().copied().collect();
        for (old, new) in LEGACY {
            if let Some(c) = m.get(new).copied() {
                m.insert(old, c);
            }
        }
        m
    });
    if let Some(class) = table.get(qualname) {
        return Ok(Resolved::Rafcon(*class));
    }
    let q = qualname;
    let Some((module, class)) = q.rsplit_once('.') else {
        return Err(format!("{qualname:?} names no module"));
    };
    if module == "__builtin__" || module == "builtins" {
        return if BUILTINS.contains(&class) || is_builtin_type(class) {
            Ok(Resolved::Builtin)
        } else {
            Err(format!("builtins have no {class:?}"))
        };
    }
    if module == "rafcon" || module.starts_with("rafcon.") {
        return Err(format!("RAFCON 2.5.2 has no class {qualname:?}"));
    }
    if !module.split('.').all(is_identifier) || !is_identifier(class) {
        return Err(format!("{qualname:?} is no importable name"));
    }
    Ok(Resolved::Foreign)
}

/// Whether a `__type__` string (or a `data_type` given as a string, with `plain`: then `None` is NoneType
/// too) resolves to a type (jsonconversion `string2type`, RAFCON `convert_string_to_type`). `Err` says why
/// not.
pub(crate) fn check_type_name(s: &str, plain: bool) -> Result<(), String> {
    if s.ends_with("NoneType") || (plain && s == "None") || is_builtin_type(s) {
        return Ok(());
    }
    let Some((module, name)) = s.rsplit_once('.') else {
        return Err(format!("{s:?} is no type"));
    };
    if module == "__builtin__" || module == "builtins" {
        return if is_builtin_type(name) { Ok(()) } else { Err(format!("{s:?} is no builtin type")) };
    }
    if module == "rafcon" || module.starts_with("rafcon.") {
        return match resolve(s) {
            Ok(_) => Ok(()),
            Err(e) => Err(e),
        };
    }
    if module.split('.').all(is_identifier) && is_identifier(name) {
        Ok(())
    } else {
        Err(format!("{s:?} is no importable type name"))
    }
}

fn is_builtin_type(name: &str) -> bool {
    static SET: std::sync::OnceLock<FxHashMap<&'static str, ()>> = std::sync::OnceLock::new();
    SET.get_or_init(|| BUILTIN_TYPES.iter().map(|n| (*n, ())).collect()).contains_key(name)
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(|c| c.is_alphabetic() || c == '_') && chars.all(|c| c.is_alphanumeric() || c == '_')
}

/// The types among Python 3.11's builtins (`type(getattr(builtins, n)) is type`).
const BUILTIN_TYPES: &[&str] = &[
    "ArithmeticError",
    "AssertionError",
    "AttributeError",
    "BaseException",
    "BaseExceptionGroup",
    "BlockingIOError",
    "BrokenPipeError",
    "BufferError",
    "BytesWarning",
    "ChildProcessError",
    "ConnectionAbortedError",
    "ConnectionError",
    "ConnectionRefusedError",
    "ConnectionResetError",
    "DeprecationWarning",
    "EOFError",
    "EncodingWarning",
    "EnvironmentError",
    "Exception",
    "ExceptionGroup",
    "FileExistsError",
    "FileNotFoundError",
    "FloatingPointError",
    "FutureWarning",
    "GeneratorExit",
    "IOError",
    "ImportError",
    "ImportWarning",
    "IndentationError",
    "IndexError",
    "InterruptedError",
    "IsADirectoryError",
    "KeyError",
    "KeyboardInterrupt",
    "LookupError",
    "MemoryError",
    "ModuleNotFoundError",
    "NameError",
    "NotADirectoryError",
    "NotImplementedError",
    "OSError",
    "OverflowError",
    "PendingDeprecationWarning",
    "PermissionError",
    "ProcessLookupError",
    "RecursionError",
    "ReferenceError",
    "ResourceWarning",
    "RuntimeError",
    "RuntimeWarning",
    "StopAsyncIteration",
    "StopIteration",
    "SyntaxError",
    "SyntaxWarning",
    "SystemError",
    "SystemExit",
    "TabError",
    "TimeoutError",
    "TypeError",
    "UnboundLocalError",
    "UnicodeDecodeError",
    "UnicodeEncodeError",
    "UnicodeError",
    "UnicodeTranslateError",
    "UnicodeWarning",
    "UserWarning",
    "ValueError",
    "Warning",
    "ZeroDivisionError",
    "__loader__",
    "bool",
    "bytearray",
    "bytes",
    "classmethod",
    "complex",
    "dict",
    "enumerate",
    "filter",
    "float",
    "frozenset",
    "int",
    "list",
    "map",
    "memoryview",
    "object",
    "property",
    "range",
    "reversed",
    "set",
    "slice",
    "staticmethod",
    "str",
    "super",
    "tuple",
    "type",
    "zip",
];

/// Builtins that are no types but may be named by a `__jsonqualname__` (jsonconversion then keeps the
/// object's fields as a plain dict).
const BUILTINS: &[&str] = &["None", "True", "False", "Ellipsis", "NotImplemented"];

/// The problems RAFCON's decoder has with the objects of a parsed file, in any position: a
/// `__jsonqualname__` that is no string or does not resolve, a tuple or set without `items`, a `__type__`
/// that is no type. Each as a diagnostic code and a message naming the path of keys to it.
pub(crate) fn decoder_problems(j: &Json) -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    walk(j, &mut String::new(), &mut out);
    out
}

fn walk(j: &Json, at: &mut String, out: &mut Vec<(&'static str, String)>) {
    use std::fmt::Write;
    match j {
        Json::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                if matches!(v, Json::Array(_) | Json::Object(_)) {
                    let len = at.len();
                    let _ = write!(at, "[{i}]");
                    walk(v, at, out);
                    at.truncate(len);
                }
            }
        }
        Json::Object(entries) => {
            for (k, v) in entries {
                if matches!(v, Json::Array(_) | Json::Object(_)) {
                    let len = at.len();
                    at.push('/');
                    at.push_str(k);
                    walk(v, at, out);
                    at.truncate(len);
                }
            }
            let place = || if at.is_empty() { "the top level".to_string() } else { at.clone() };
            if let Some(q) = j.get("__jsonqualname__") {
                match q {
                    Json::Str(q) => match resolve(q) {
                        Err(e) => out.push(("unknown-class", format!("{}: __jsonqualname__ {e}", place()))),
                        Ok(Resolved::Builtin)
                            if (q.ends_with(".tuple") || q.ends_with(".set"))
                                && !matches!(
                                    j.get("items"),
                                    Some(Json::Array(_) | Json::Numbers(_) | Json::Str(_) | Json::Object(_))
                                ) =>
                        {
                            out.push(("json-object-invalid", format!("{}: a {q} needs its items", place())))
                        }
                        Ok(_) => {}
                    },
                    other => out.push((
                        "json-object-invalid",
                        format!("{}: __jsonqualname__ must be a string, found {}", place(), other.kind()),
                    )),
                }
            } else if let Some(t) = j.get("__type__") {
                match t {
                    Json::Str(s) => {
                        if let Err(e) = check_type_name(s, false) {
                            out.push(("data-type-invalid", format!("{}: __type__ {e}", place())));
                        }
                    }
                    other => out.push((
                        "data-type-invalid",
                        format!("{}: __type__ must be a string, found {}", place(), other.kind()),
                    )),
                }
            }
        }
        _ => {}
    }
}

/// RAFCON compat (spec 2.4): `used_rafcon_version` is parsed as a PEP 440 version (`packaging.Version`);
/// RAFCON refuses a machine whose version does not parse.
pub(crate) fn is_pep440_version(s: &str) -> bool {
    let s = s.trim().to_ascii_lowercase();
    let b = s.as_bytes();
    let mut i = 0;
    let digits = |i: &mut usize| {
        let start = *i;
        while *i < b.len() && b[*i].is_ascii_digit() {
            *i += 1;
        }
        *i > start
    };
    let sep = |i: &mut usize| {
        if *i < b.len() && matches!(b[*i], b'-' | b'_' | b'.') {
            *i += 1;
        }
    };
    let word = |i: &mut usize, words: &[&str]| -> bool {
        for w in words {
            if s[*i..].starts_with(w) {
                *i += w.len();
                return true;
            }
        }
        false
    };
    if i < b.len() && b[i] == b'v' {
        i += 1;
    }
    // Epoch.
    let save = i;
    if digits(&mut i) && i < b.len() && b[i] == b'!' {
        i += 1;
    } else {
        i = save;
    }
    // Release: N(.N)*
    if !digits(&mut i) {
        return false;
    }
    while i + 1 < b.len() && b[i] == b'.' && b[i + 1].is_ascii_digit() {
        i += 1;
        digits(&mut i);
    }
    // Pre-release.
    let save = i;
    sep(&mut i);
    if word(&mut i, &["alpha", "beta", "preview", "pre", "rc", "a", "b", "c"]) {
        let n = i;
        sep(&mut i);
        if !digits(&mut i) {
            i = n;
        }
    } else {
        i = save;
    }
    // Post-release: -N, or [sep](post|rev|r)[sep][N].
    let save = i;
    if i < b.len() && b[i] == b'-' && {
        i += 1;
        digits(&mut i)
    } {
    } else {
        i = save;
        sep(&mut i);
        if word(&mut i, &["post", "rev", "r"]) {
            let n = i;
            sep(&mut i);
            if !digits(&mut i) {
                i = n;
            }
        } else {
            i = save;
        }
    }
    // Dev release.
    let save = i;
    sep(&mut i);
    if word(&mut i, &["dev"]) {
        let n = i;
        sep(&mut i);
        if !digits(&mut i) {
            i = n;
        }
    } else {
        i = save;
    }
    // Local version: +[a-z0-9]+([-_.][a-z0-9]+)*
    if i < b.len() && b[i] == b'+' {
        i += 1;
        let part = |i: &mut usize| {
            let start = *i;
            while *i < b.len() && b[*i].is_ascii_alphanumeric() {
                *i += 1;
            }
            *i > start
        };
        if !part(&mut i) {
            return false;
        }
        while i + 1 < b.len() && matches!(b[i], b'-' | b'_' | b'.') && b[i + 1].is_ascii_alphanumeric() {
            i += 1;
            part(&mut i);
        }
    }
    i == b.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_parse_as_packaging_parses_them() {
        for ok in
            ["2.4.0", "2.4.0a1", "7", "v1.0", "1!2.0", "2.5.2.post1", "1.0-1", "1.0.dev3", "1.0rc1+local.7", " 2.4 "]
        {
            assert!(is_pep440_version(ok), "{ok}");
        }
        for bad in ["", "None", "not a version", "x y", "/", "1.2.", "1..2", "2.4.0+", "a1"] {
            assert!(!is_pep440_version(bad), "{bad}");
        }
    }

    #[test]
    fn only_rafcons_own_names_and_its_legacy_names_resolve() {
        assert_eq!(
            resolve("rafcon.core.states.hierarchy_state.HierarchyState"),
            Ok(Resolved::Rafcon(Class::HierarchyState))
        );
        assert_eq!(
            resolve("rafcon.statemachine.states.execution_state.ExecutionState"),
            Ok(Resolved::Rafcon(Class::ExecutionState))
        );
        assert_eq!(
            resolve("rafcon.core.states.barrier_concurrency_state.ExecutionState"),
            Ok(Resolved::Rafcon(Class::ExecutionState))
        );
        assert!(resolve("rafcon.core.states.hierarchy_state.ExecutionState").is_err());
        assert!(resolve("rafcon.core.states.no_such.State").is_err());
        assert!(resolve("rafcon.statemachine.states.foo.ExecutionState").is_err());
        assert_eq!(resolve("numpy.ndarray"), Ok(Resolved::Foreign));
        assert_eq!(resolve("__builtin__.tuple"), Ok(Resolved::Builtin));
        assert!(resolve("__builtin__.no_such").is_err());
        assert!(resolve("1.2.3").is_err());
    }

    #[test]
    fn type_names_resolve_as_string2type_resolves_them() {
        for ok in ["__builtin__.int", "int", "builtins.ValueError", "numpy.ndarray", "__builtin__.NoneType"] {
            assert!(check_type_name(ok, false).is_ok(), "{ok}");
        }
        assert!(check_type_name("None", true).is_ok());
        for bad in ["None", "", "foo", "1.2.3.4.5", "__builtin__.unicode", "__builtin__.print"] {
            assert!(check_type_name(bad, false).is_err(), "{bad}");
        }
    }
}
