//! RAFCON's execution enumerations (spec 5.14) with the numbers its monitoring plugin puts on the wire.

use std::fmt;

/// The execution status of one state (spec 5.1, 5.14).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StateStatus {
    Inactive,
    /// An execution, decider or library state is running.
    Active,
    /// A container is busy with its children.
    ExecuteChildren,
    /// Finished; the parent is choosing the successor.
    WaitForNextState,
}

impl StateStatus {
    /// Wire number of spec 5.14.
    pub fn number(self) -> u8 {
        match self {
            StateStatus::Inactive => 1,
            StateStatus::Active => 2,
            StateStatus::ExecuteChildren => 3,
            StateStatus::WaitForNextState => 4,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            StateStatus::Inactive => "INACTIVE",
            StateStatus::Active => "ACTIVE",
            StateStatus::ExecuteChildren => "EXECUTE_CHILDREN",
            StateStatus::WaitForNextState => "WAIT_FOR_NEXT_STATE",
        }
    }

    pub(crate) fn from_number(n: u8) -> StateStatus {
        match n {
            2 => StateStatus::Active,
            3 => StateStatus::ExecuteChildren,
            4 => StateStatus::WaitForNextState,
            _ => StateStatus::Inactive,
        }
    }
}

impl fmt::Display for StateStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The mode of an execution engine (spec 5.10, 5.14). This engine uses `Started`, `Stopped` and
/// `Finished`; the others are the debugging modes the controller adds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EngineMode {
    Started,
    #[default]
    Stopped,
    Paused,
    Finished,
    StepMode,
    ForwardInto,
    ForwardOver,
    ForwardOut,
    Backward,
    RunToSelectedState,
    RunSelectedState,
    RunOnlySelectedState,
}

impl EngineMode {
    /// Wire number of spec 5.14.
    pub fn number(self) -> u8 {
        match self {
            EngineMode::Started => 1,
            EngineMode::Stopped => 2,
            EngineMode::Paused => 3,
            EngineMode::Finished => 4,
            EngineMode::StepMode => 5,
            EngineMode::ForwardInto => 6,
            EngineMode::ForwardOver => 7,
            EngineMode::ForwardOut => 8,
            EngineMode::Backward => 9,
            EngineMode::RunToSelectedState => 10,
            EngineMode::RunSelectedState => 11,
            EngineMode::RunOnlySelectedState => 12,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            EngineMode::Started => "STARTED",
            EngineMode::Stopped => "STOPPED",
            EngineMode::Paused => "PAUSED",
            EngineMode::Finished => "FINISHED",
            EngineMode::StepMode => "STEP_MODE",
            EngineMode::ForwardInto => "FORWARD_INTO",
            EngineMode::ForwardOver => "FORWARD_OVER",
            EngineMode::ForwardOut => "FORWARD_OUT",
            EngineMode::Backward => "BACKWARD",
            EngineMode::RunToSelectedState => "RUN_TO_SELECTED_STATE",
            EngineMode::RunSelectedState => "RUN_SELECTED_STATE",
            EngineMode::RunOnlySelectedState => "RUN_ONLY_SELECTED_STATE",
        }
    }

    /// True while a run is alive (not stopped or finished).
    pub fn is_running(self) -> bool {
        !matches!(self, EngineMode::Stopped | EngineMode::Finished)
    }
}

impl fmt::Display for EngineMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The call type of a history record (spec 5.13).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CallType {
    /// Written by a parent around each child (and by a root execution state itself).
    Execute,
    /// Written by a container around its own run.
    Container,
}

impl CallType {
    pub fn number(self) -> u8 {
        match self {
            CallType::Execute => 1,
            CallType::Container => 2,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            CallType::Execute => "EXECUTE",
            CallType::Container => "CONTAINER",
        }
    }
}

/// Log levels of RAFCON's Python logging, with its extra `VERBOSE` (spec 5.13).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LogLevel(pub u8);

impl LogLevel {
    pub const VERBOSE: LogLevel = LogLevel(5);
    pub const DEBUG: LogLevel = LogLevel(10);
    pub const INFO: LogLevel = LogLevel(20);
    pub const WARNING: LogLevel = LogLevel(30);
    pub const ERROR: LogLevel = LogLevel(40);
    pub const CRITICAL: LogLevel = LogLevel(50);

    pub fn name(self) -> &'static str {
        match self.0 {
            0..=5 => "VERBOSE",
            6..=10 => "DEBUG",
            11..=20 => "INFO",
            21..=30 => "WARNING",
            31..=40 => "ERROR",
            _ => "CRITICAL",
        }
    }

    /// Parses `verbose`, `debug`, `info`, `warning`/`warn`, `error`, `critical` or a number.
    pub fn parse(s: &str) -> Option<LogLevel> {
        Some(match s.trim().to_ascii_lowercase().as_str() {
            "verbose" => LogLevel::VERBOSE,
            "debug" => LogLevel::DEBUG,
            "info" => LogLevel::INFO,
            "warning" | "warn" => LogLevel::WARNING,
            "error" => LogLevel::ERROR,
            "critical" => LogLevel::CRITICAL,
            other => LogLevel(other.parse().ok()?),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_those_of_rafcons_monitoring_wire_format() {
        assert_eq!(StateStatus::Inactive.number(), 1);
        assert_eq!(StateStatus::WaitForNextState.number(), 4);
        assert_eq!(EngineMode::Started.number(), 1);
        assert_eq!(EngineMode::Finished.number(), 4);
        assert_eq!(EngineMode::RunOnlySelectedState.number(), 12);
        assert_eq!(CallType::Container.number(), 2);
        for n in 1..=4 {
            assert_eq!(StateStatus::from_number(n).number(), n);
        }
    }

    #[test]
    fn log_levels_parse_by_name_and_number() {
        assert_eq!(LogLevel::parse("Warn"), Some(LogLevel::WARNING));
        assert_eq!(LogLevel::parse("verbose"), Some(LogLevel::VERBOSE));
        assert_eq!(LogLevel::parse("15"), Some(LogLevel(15)));
        assert_eq!(LogLevel::parse("loud"), None);
        assert_eq!(LogLevel(15).name(), "INFO");
    }
}
