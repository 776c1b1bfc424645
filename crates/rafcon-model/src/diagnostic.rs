//! Diagnostics: problems found in a machine, each naming the state path, the element and (when it came from
//! disk) the file.

use crate::ids::{DataFlowId, DataPortId, OutcomeId, StateId, StatePath, TransitionId};
use crate::state::PortKind;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub enum Severity {
    Error,
    Warning,
}

/// The element of a state a diagnostic is about.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(tag = "kind", content = "id", rename_all = "snake_case")]
pub enum Element {
    State,
    Child(StateId),
    Outcome(OutcomeId),
    Port(PortKind, DataPortId),
    Transition(TransitionId),
    DataFlow(DataFlowId),
    Script,
    Library,
    File,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "ts", derive(ts_rs::TS))]
pub struct Diagnostic {
    pub severity: Severity,
    /// Stable kebab-case identifier, e.g. `transition-target-invalid`.
    pub code: String,
    pub message: String,
    /// The file the problem was read from, when known.
    pub file: Option<PathBuf>,
    /// `ROOTID/CHILDID/…` of the state concerned.
    pub state_path: Option<StatePath>,
    /// The names along `state_path` (`counter demo/Init`).
    pub state_names: Option<String>,
    #[serde(skip)]
    pub element: Option<Element>,
}

impl Diagnostic {
    pub fn new(severity: Severity, code: &str, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity,
            code: code.to_string(),
            message: message.into(),
            file: None,
            state_path: None,
            state_names: None,
            element: None,
        }
    }

    pub fn error(code: &str, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(Severity::Error, code, message)
    }

    pub fn warning(code: &str, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(Severity::Warning, code, message)
    }

    pub fn at(mut self, path: &StatePath) -> Diagnostic {
        self.state_path = Some(path.clone());
        self
    }

    pub fn on(mut self, element: Element) -> Diagnostic {
        self.element = Some(element);
        self
    }

    pub fn in_file(mut self, file: impl Into<PathBuf>) -> Diagnostic {
        self.file = Some(file.into());
        self
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// What identifies "the same problem" before and after an edit: the code, the state's own id and the
    /// element (not the whole path, because grouping moves states between levels).
    pub fn identity(&self) -> (String, Option<StateId>, Option<Element>) {
        (self.code.clone(), self.state_path.as_ref().and_then(|p| p.last().cloned()), self.element.clone())
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sev = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(f, "{sev}[{}]: {}", self.code, self.message)?;
        if let Some(p) = &self.state_path {
            write!(f, "\n  state: {p}")?;
            if let Some(n) = &self.state_names {
                write!(f, " ({n})")?;
            }
        }
        if let Some(file) = &self.file {
            write!(f, "\n  file: {}", file.display())?;
        }
        Ok(())
    }
}
