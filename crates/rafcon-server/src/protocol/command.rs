//! The commands of docs/protocol.md section 6, one variant each, with the role each needs
//! ([`CommandName::required_role`]) and how a client's message becomes one ([`Command::from_message`]).
//!
//! Fields the server has always read leniently (a value of another type counts as absent: `force`, `layout`,
//! `name`, …) are `lenient`; a mistyped required field is `bad_request`.

use super::error::{CommandError, ErrorCode};
use crate::auth::Role;
use rafcon_model::{Edit, StatePath, Value};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize};
use serde_json::Value as J;

/// A command as a client sends it (`{"cmd": "pause", "machine_id": "m1"}`; `id` is the session's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, strum::EnumDiscriminants, ts_rs::TS)]
#[serde(tag = "cmd", rename_all = "snake_case")]
#[strum_discriminants(name(CommandName), derive(Serialize, Deserialize, strum::IntoStaticStr, strum::EnumIter))]
#[strum_discriminants(serde(rename_all = "snake_case"), strum(serialize_all = "snake_case"))]
pub enum Command {
    // Session (viewer)
    Hello {
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        protocol: Option<u64>,
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        last_seq: Option<u64>,
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        client: Option<String>,
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        instance: Option<String>,
    },
    Ping {},
    ListMachines {},
    /// Without `path`: the folders the server may use.
    ListFolder {
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        path: Option<String>,
    },
    GetScript {
        machine_id: String,
        path: StatePath,
    },
    ListLibraries {},
    GetLibraryContent {
        library_path: String,
        library_name: String,
    },
    ListGlobalVariables {},
    ListRuns {
        machine_id: String,
    },
    GetHistory {
        machine_id: String,
        #[serde(default)]
        #[ts(optional = nullable)]
        run_id: Option<String>,
    },
    // Execution (operator). State paths are resolved as typed (ids, names or a mix).
    Start {
        machine_id: String,
        #[serde(default)]
        #[ts(optional = nullable)]
        start_from: Option<String>,
    },
    Pause {
        machine_id: String,
    },
    Resume {
        machine_id: String,
    },
    Stop {
        machine_id: String,
    },
    StepInto {
        machine_id: String,
    },
    StepOver {
        machine_id: String,
    },
    StepOut {
        machine_id: String,
    },
    StepBack {
        machine_id: String,
    },
    /// `path` is required (checked once the machine may run).
    RunTo {
        machine_id: String,
        #[serde(default)]
        #[ts(optional = nullable)]
        path: Option<String>,
    },
    RunOnly {
        machine_id: String,
        #[serde(default)]
        #[ts(optional = nullable)]
        path: Option<String>,
    },
    RunSelected {
        machine_id: String,
        #[serde(default)]
        #[ts(optional = nullable)]
        path: Option<String>,
    },
    /// `item` is required: the id of a `call` item of the last run's history.
    StartFromHistory {
        machine_id: String,
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        run_id: Option<String>,
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        item: Option<u64>,
    },
    AddBreakpoint {
        machine_id: String,
        #[serde(default)]
        #[ts(optional = nullable)]
        path: Option<String>,
    },
    RemoveBreakpoint {
        machine_id: String,
        #[serde(default)]
        #[ts(optional = nullable)]
        path: Option<String>,
    },
    EnableBreakpoint {
        machine_id: String,
        #[serde(default)]
        #[ts(optional = nullable)]
        path: Option<String>,
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        enabled: Option<bool>,
    },
    SetGlobalVariable {
        name: String,
        #[serde(default)]
        #[ts(optional = nullable)]
        value: Option<Value>,
    },
    DeleteGlobalVariable {
        name: String,
    },
    AnswerDialog {
        dialog_id: u64,
        /// The index of the button; null: closed without one.
        #[serde(default)]
        #[ts(optional = nullable)]
        option: Option<u64>,
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        text: Option<String>,
        #[serde(default, deserialize_with = "lenient_bools")]
        #[ts(optional = nullable)]
        checked: Option<Vec<bool>>,
    },
    // Model (editor)
    Edit {
        machine_id: String,
        edit: Box<Edit>,
        /// The automatic layout of a machine opened without one (leaves it unsaved as it was).
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        layout: Option<bool>,
    },
    Undo {
        machine_id: String,
    },
    Redo {
        machine_id: String,
    },
    SetScript {
        machine_id: String,
        path: StatePath,
        script: String,
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        layout: Option<bool>,
    },
    InsertLibrary {
        machine_id: String,
        parent: StatePath,
        library_path: String,
        library_name: String,
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        name: Option<String>,
        /// The new state's meta data (its meta_data.json object).
        #[serde(default)]
        #[ts(optional = nullable)]
        #[ts(as = "Option<rafcon_model::Value>")]
        meta: Option<J>,
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        layout: Option<bool>,
    },
    NewMachine {
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        name: Option<String>,
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        state_type: Option<String>,
    },
    OpenMachine {
        path: String,
    },
    CloseMachine {
        machine_id: String,
        /// Discard unsaved changes.
        #[serde(default, deserialize_with = "lenient")]
        #[ts(optional = nullable)]
        force: Option<bool>,
    },
    SaveMachine {
        machine_id: String,
    },
    SaveMachineAs {
        machine_id: String,
        path: String,
    },
}

impl CommandName {
    /// The role a connection needs for the command (docs/protocol.md section 1, "Roles").
    pub fn required_role(self) -> Role {
        use CommandName::*;
        match self {
            Hello | Ping | ListMachines | ListFolder | GetScript | ListLibraries | GetLibraryContent
            | ListGlobalVariables | ListRuns | GetHistory => Role::Viewer,
            Start | Pause | Resume | Stop | StepInto | StepOver | StepOut | StepBack | RunTo | RunOnly
            | RunSelected | StartFromHistory | AddBreakpoint | RemoveBreakpoint | EnableBreakpoint
            | SetGlobalVariable | DeleteGlobalVariable | AnswerDialog => Role::Operator,
            Edit | Undo | Redo | SetScript | InsertLibrary | NewMachine | OpenMachine | CloseMachine | SaveMachine
            | SaveMachineAs => Role::Editor,
        }
    }

    /// The command's name as sent (`"step_into"`).
    pub fn as_str(self) -> &'static str {
        self.into()
    }

    /// The command called `name`, if there is one.
    pub fn parse(name: &str) -> Option<CommandName> {
        serde_json::from_value(J::String(name.to_string())).ok()
    }
}

impl Command {
    pub fn name(&self) -> CommandName {
        self.into()
    }

    /// The role a connection needs to send this command.
    pub fn required_role(&self) -> Role {
        self.name().required_role()
    }

    /// The command named by a client's message, or the error reply: `bad_request` without a string `cmd`,
    /// `unknown_command` for a name not in the protocol. Its fields are read by [`Command::from_message`]
    /// (after the role is checked: a connection whose role is too low learns nothing about the fields).
    pub fn name_of(msg: &J) -> Result<CommandName, CommandError> {
        let cmd = msg
            .get("cmd")
            .and_then(J::as_str)
            .ok_or_else(|| CommandError::bad("every command needs a string field `cmd`"))?;
        CommandName::parse(cmd)
            .ok_or_else(|| CommandError::new(ErrorCode::UnknownCommand, format!("unknown command {cmd:?}")))
    }

    /// A client's message as a command; a missing or mistyped field is `bad_request`, naming the field.
    pub fn from_message(msg: J) -> Result<Command, CommandError> {
        let name = Command::name_of(&msg)?;
        Command::deserialize(&msg).map_err(|e| CommandError::bad(field_error(name, &msg, &e.to_string())))
    }
}

/// serde's message, worded as the server's: ``field `path` is required`` for a missing field, ``field
/// `path`: invalid type: …`` for a mistyped one. serde does not name the field of a wrong type inside a
/// tagged enum: it is the one without which the message parses, or lacks just that field.
fn field_error(name: CommandName, msg: &J, serde_message: &str) -> String {
    if let Some(field) = serde_message.strip_prefix("missing field ") {
        return format!("field {field} is required");
    }
    let culprit = msg.as_object().and_then(|fields| {
        fields.keys().filter(|k| *k != "cmd").find(|k| {
            let mut without = fields.clone();
            without.remove(*k);
            match Command::deserialize(&J::Object(without)) {
                Ok(_) => true,
                Err(e) => e.to_string() == format!("missing field `{k}`"),
            }
        })
    });
    match culprit {
        Some(field) => format!("field `{field}`: {serde_message}"),
        None => format!("{}: {serde_message}", name.as_str()),
    }
}

/// A field the server reads leniently: absent, null or of another type, it is `None`.
fn lenient<'de, D: Deserializer<'de>, T: DeserializeOwned>(d: D) -> Result<Option<T>, D::Error> {
    Ok(serde_json::from_value(J::deserialize(d)?).ok())
}

/// `checked` of `answer_dialog`: a list whose items other than `true` count as unchecked.
fn lenient_bools<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<bool>>, D::Error> {
    Ok(match J::deserialize(d)? {
        J::Array(items) => Some(items.iter().map(|b| b.as_bool().unwrap_or(false)).collect()),
        _ => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn every_command_has_its_role_beside_it() {
        assert_eq!(CommandName::parse("edit").map(CommandName::required_role), Some(Role::Editor));
        assert_eq!(CommandName::parse("pause").map(CommandName::required_role), Some(Role::Operator));
        assert_eq!(CommandName::parse("get_script").map(CommandName::required_role), Some(Role::Viewer));
        assert_eq!(CommandName::parse("format_disk"), None);
    }

    #[test]
    fn a_message_names_its_command_or_gets_the_error_reply() {
        assert_eq!(Command::name_of(&json!({"x": 1})).unwrap_err().code, ErrorCode::BadRequest);
        assert_eq!(Command::name_of(&json!({"cmd": 3})).unwrap_err().code, ErrorCode::BadRequest);
        assert_eq!(Command::name_of(&json!({"cmd": "dance"})).unwrap_err().code, ErrorCode::UnknownCommand);
        assert_eq!(Command::name_of(&json!({"cmd": "step_into"})).unwrap(), CommandName::StepInto);
    }

    #[test]
    fn a_missing_or_mistyped_field_is_a_bad_request_naming_the_field() {
        let e = Command::from_message(json!({"cmd": "get_script", "path": "A"})).unwrap_err();
        assert_eq!(e.code, ErrorCode::BadRequest);
        assert!(e.message.contains("`machine_id` is required"), "{}", e.message);
        let e = Command::from_message(json!({"cmd": "pause", "machine_id": 1})).unwrap_err();
        assert_eq!(e.code, ErrorCode::BadRequest);
        assert!(e.message.starts_with("field `machine_id`: invalid type"), "{}", e.message);
        let e = Command::from_message(json!({"cmd": "get_history", "machine_id": "m1", "run_id": 7})).unwrap_err();
        assert!(e.message.starts_with("field `run_id`: invalid type"), "{}", e.message);
    }

    #[test]
    fn lenient_fields_of_another_type_count_as_absent() {
        let c = Command::from_message(json!({"cmd": "close_machine", "machine_id": "m1", "force": "yes"})).unwrap();
        assert_eq!(c, Command::CloseMachine { machine_id: "m1".into(), force: None });
        let c = Command::from_message(json!({"id": 4, "cmd": "new_machine", "name": 5})).unwrap();
        assert_eq!(c, Command::NewMachine { name: None, state_type: None });
    }
}
