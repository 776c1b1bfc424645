//! The `result` of each command's successful reply (docs/protocol.md section 6, the tables' `result`
//! column), one type each, and [`CommandResult`], which is any of them.

use super::event::{HistoryItem, OutcomeRef};
use super::value::Values;
use rafcon_model::{Diagnostic, Edit, State, StatePath};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;
use ts_rs::TS;

/// `hello`: who the server is and what the connection may do (section 2.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct Welcome {
    pub protocol: u64,
    /// `viewer`, `operator` or `editor`.
    pub role: String,
    /// `rafcon-rs <version>`.
    pub server: String,
    pub session: String,
    /// Names this run of the server; snapshots carry it too.
    pub instance: String,
    /// The session's user: the token's name, else hello's `client`. Its edits are its own to undo.
    pub user: String,
}

/// `ping`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct Pong {
    /// The sequence number of the last event.
    pub seq: u64,
}

/// `list_machines`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct MachineList {
    pub machines: Vec<String>,
}

/// `list_folder` without `path`: the folders the server may use.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct FolderRoots {
    pub roots: Vec<FolderRoot>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct FolderRoot {
    pub path: PathBuf,
    pub is_machine: bool,
}

/// `list_folder` with `path`: the folder and its sub-folders.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct FolderListing {
    pub path: PathBuf,
    pub is_machine: bool,
    pub folders: Vec<FolderEntry>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct FolderEntry {
    pub name: String,
    pub path: PathBuf,
    pub is_machine: bool,
}

/// `get_script`: the `script.py` source (null: the file is missing).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct Script {
    pub script: Option<String>,
}

/// A library under the library roots, as `list_libraries` and the snapshot name it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct LibraryRef {
    pub library_path: String,
    pub library_name: String,
}

/// A library root: its name (the first part of `library_path`) and folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct LibraryRoot {
    pub name: String,
    pub folder: PathBuf,
}

/// `list_libraries`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct LibraryList {
    pub libraries: Vec<LibraryRef>,
    pub roots: Vec<LibraryRoot>,
}

/// `get_library_content`: the library's root state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct LibraryContent {
    pub state: Arc<State>,
}

/// `list_global_variables`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct GlobalVariables {
    pub global_variables: Values,
}

/// `list_runs`: the machine's last run, whose history is kept.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct RunList {
    pub runs: Vec<RunSummary>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct RunSummary {
    pub run_id: Option<String>,
    pub started: Option<f64>,
    /// Null while the run goes on.
    pub finished: Option<f64>,
    pub outcome: Option<OutcomeRef>,
    /// How many history items the run has.
    pub items: usize,
}

/// `get_history`: the records of the run, oldest first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct History {
    pub items: Vec<HistoryItem>,
}

/// `edit` and `set_script`: the edit as applied (ids filled in) and the state whose subtree changed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct EditApplied {
    pub edit: Edit,
    pub scope: Option<StatePath>,
}

/// `insert_library`: the new library state's path, and the edit that inserted it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct LibraryInserted {
    pub path: String,
    pub edit: Edit,
    pub scope: Option<StatePath>,
}

/// `undo` and `redo`: the description of the edit undone or redone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct Undone {
    pub description: String,
}

/// `new_machine` and `open_machine`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct MachineOpened {
    pub machine_id: String,
    /// `open_machine` of a folder that is open already: its machine.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub already_open: Option<bool>,
    /// `open_machine`: what loading the folder found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diagnostics: Option<Vec<Diagnostic>>,
}

/// `save_machine` and `save_machine_as`: the folder written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct SavedTo {
    pub path: PathBuf,
}

/// `start`, the step commands, `run_to`, `run_only`, `run_selected` and `start_from_history`: the run
/// started (null: none started, e.g. a step of a run that goes on).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, TS)]
pub struct RunStartedReply {
    pub run_id: Option<String>,
    /// `start` on a running machine resumed it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resumed: Option<bool>,
}

/// The result of the commands whose result is `{}`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, TS)]
pub struct Done {}

/// The `result` of any command's successful reply (written as the result itself).
#[derive(Clone, Debug, PartialEq, Serialize, TS)]
#[serde(untagged)]
pub enum CommandResult {
    Welcome(Welcome),
    Pong(Pong),
    MachineList(MachineList),
    FolderRoots(FolderRoots),
    FolderListing(FolderListing),
    Script(Script),
    LibraryList(LibraryList),
    LibraryContent(LibraryContent),
    GlobalVariables(GlobalVariables),
    RunList(RunList),
    History(History),
    EditApplied(EditApplied),
    LibraryInserted(LibraryInserted),
    Undone(Undone),
    MachineOpened(MachineOpened),
    SavedTo(SavedTo),
    RunStartedReply(RunStartedReply),
    Done(Done),
}

macro_rules! results {
    ($($t:ident),*) => {$(
        impl From<$t> for CommandResult {
            fn from(r: $t) -> CommandResult {
                CommandResult::$t(r)
            }
        }
    )*};
}
results!(
    Welcome,
    Pong,
    MachineList,
    FolderRoots,
    FolderListing,
    Script,
    LibraryList,
    LibraryContent,
    GlobalVariables,
    RunList,
    History,
    EditApplied,
    LibraryInserted,
    Undone,
    MachineOpened,
    SavedTo,
    RunStartedReply,
    Done
);

/// The result of each command, by the command's name: the table of docs/protocol.md section 6 as a type, for
/// clients (the GUI's `CommandResults`). Never built; `every_command_has_its_result_type` keeps it complete.
#[derive(TS)]
pub struct CommandResults {
    pub hello: Welcome,
    pub ping: Pong,
    pub list_machines: MachineList,
    pub list_folder: FolderRootsOrListing,
    pub get_script: Script,
    pub list_libraries: LibraryList,
    pub get_library_content: LibraryContent,
    pub list_global_variables: GlobalVariables,
    pub list_runs: RunList,
    pub get_history: History,
    pub start: RunStartedReply,
    pub pause: Done,
    pub resume: Done,
    pub stop: Done,
    pub step_into: RunStartedReply,
    pub step_over: RunStartedReply,
    pub step_out: RunStartedReply,
    pub step_back: Done,
    pub run_to: RunStartedReply,
    pub run_only: RunStartedReply,
    pub run_selected: RunStartedReply,
    pub start_from_history: RunStartedReply,
    pub add_breakpoint: Done,
    pub remove_breakpoint: Done,
    pub enable_breakpoint: Done,
    pub set_global_variable: Done,
    pub delete_global_variable: Done,
    pub answer_dialog: Done,
    pub edit: EditApplied,
    pub undo: Undone,
    pub redo: Undone,
    pub set_script: EditApplied,
    pub insert_library: LibraryInserted,
    pub new_machine: MachineOpened,
    pub open_machine: MachineOpened,
    pub close_machine: Done,
    pub save_machine: SavedTo,
    pub save_machine_as: SavedTo,
}

/// `list_folder`: the roots without `path`, the folder's listing with it.
#[derive(TS)]
#[ts(untagged)]
pub enum FolderRootsOrListing {
    Roots(FolderRoots),
    Listing(FolderListing),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::command::CommandName;
    use strum::IntoEnumIterator;

    #[test]
    fn every_command_has_its_result_type() {
        let table = CommandResults::inline(&ts_rs::Config::new());
        for name in CommandName::iter() {
            assert!(table.contains(&format!(" {}: ", name.as_str())), "CommandResults has no field {}", name.as_str());
        }
    }
}
