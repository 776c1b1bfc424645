//! The Python exceptions every part of the crate raises: a `ValueError` for bad input, RAFCON's invalid-element
//! `ValueError` for a refused edit, and `PreemptedError` for a script that keeps running after its preemption.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rafcon_model::EditError;

pyo3::create_exception!(
    rafcon,
    PreemptedError,
    pyo3::exceptions::PyBaseException,
    "Raised into a script that keeps running after its state was preempted (the engine's escalation)."
);

/// A `ValueError` saying `e`.
pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An edit the model refused, as the exception RAFCON raises for an invalid element: a `ValueError`, whose
/// `rule` names the broken rule (e.g. `transition-outcome-missing`; `edit-refused` for an edit the model
/// cannot make at all) and `diagnostics` lists every problem it would add as (rule, message, state path).
/// (rule, message, state path) of one problem an edit would add.
type ProblemTuple = (String, String, Option<String>);

pub fn edit_error(py: Python<'_>, e: EditError) -> PyErr {
    let (message, rule, list): (String, String, Vec<ProblemTuple>) = match &e {
        EditError::Violates(diags) => (
            diags.first().map(|d| d.message.clone()).unwrap_or_else(|| "the edit breaks a rule".into()),
            diags.first().map(|d| d.code.clone()).unwrap_or_default(),
            diags
                .iter()
                .map(|d| (d.code.clone(), d.message.clone(), d.state_path.as_ref().map(|p| p.to_string())))
                .collect(),
        ),
        EditError::Refused(m) => (m.clone(), "edit-refused".into(), Vec::new()),
        EditError::Path(p) => (p.to_string(), "state-path".into(), Vec::new()),
    };
    let err = PyValueError::new_err(message);
    let value = err.value(py);
    let _ = value.setattr("rule", rule);
    let _ = value.setattr("diagnostics", list);
    err
}
