//! Dialogs of running machines (the generic dialog libraries) put to the GUI: a `dialog` event asks, the
//! `answer_dialog` command answers, a `dialog_closed` event tells every client it is over. Open dialogs are
//! part of the view, so a client that connects later still sees them.

use crate::commands::{Caller, CmdResult, CommandError};
use crate::{Server, lock};
use rafcon_engine::{DialogAnswer, DialogReply, DialogRequest, Dialogs};
use serde_json::{Value as J, json};
use std::collections::HashMap;
use std::sync::{Mutex, Weak};

/// The questions waiting for an answer, by dialog id (unique in the process).
static PENDING: Mutex<Option<HashMap<u64, DialogReply>>> = Mutex::new(None);

/// The dialogs of one open machine.
pub struct ServerDialogs {
    server: Weak<Server>,
    machine_id: String,
}

impl ServerDialogs {
    pub fn new(server: Weak<Server>, machine_id: &str) -> ServerDialogs {
        ServerDialogs { server, machine_id: machine_id.to_string() }
    }
}

fn closed(server: &Server, machine_id: &str, id: u64, reason: &str, by: Option<&str>) {
    let event = json!({"kind": "dialog_closed", "machine_id": machine_id, "id": id, "reason": reason, "by": by});
    server.hub.publish(event, |w| {
        w.dialogs.remove(&id);
    });
}

impl Dialogs for ServerDialogs {
    fn ask(&self, r: DialogRequest, reply: DialogReply) {
        let Some(server) = self.server.upgrade() else {
            reply.answer(DialogAnswer { checked: vec![false; r.checkboxes.len()], ..DialogAnswer::default() });
            return;
        };
        let dialog = json!({
            "id": r.id, "machine_id": self.machine_id, "state_path": r.state_path, "state_name": r.state_name,
            "title": r.title, "text": r.text, "options": r.options, "entry": r.entry, "checkboxes": r.checkboxes,
        });
        lock(&PENDING).get_or_insert_with(HashMap::new).insert(r.id, reply);
        let event = json!({"kind": "dialog", "machine_id": self.machine_id, "dialog": dialog.clone()});
        server.hub.publish(event, |w| {
            w.dialogs.insert(r.id, dialog);
        });
    }

    fn withdraw(&self, id: u64) {
        let was_open = lock(&PENDING).as_mut().and_then(|p| p.remove(&id)).is_some();
        if let (true, Some(server)) = (was_open, self.server.upgrade()) {
            closed(&server, &self.machine_id, id, "withdrawn", None);
        }
    }
}

/// `answer_dialog`: `dialog_id`, `option` (index of the button, or null: closed without one), `text`, `checked`.
pub fn answer(server: &Server, caller: &Caller, msg: &J) -> CmdResult {
    let id = msg
        .get("dialog_id")
        .and_then(J::as_u64)
        .ok_or_else(|| CommandError::new("bad_request", "field `dialog_id` (the `id` of a dialog) is required"))?;
    let option = match msg.get("option") {
        None | Some(J::Null) => None,
        Some(v) => Some(
            v.as_u64()
                .ok_or_else(|| CommandError::new("bad_request", "field `option` must be a button index or null"))?,
        ),
    };
    let options = server.hub.view().1.dialogs.get(&id).map(|d| d["options"].as_array().map_or(0, Vec::len));
    let Some(count) = options else {
        return Err(CommandError::new("not_found", format!("no open dialog {id}")));
    };
    if option.is_some_and(|o| o as usize >= count) {
        return Err(CommandError::new("bad_request", format!("dialog {id} has {count} options")));
    }
    let text = msg.get("text").and_then(J::as_str).map(str::to_string);
    let checked =
        msg.get("checked").and_then(J::as_array).map(|a| a.iter().map(|b| b.as_bool().unwrap_or(false)).collect());
    let Some(reply) = lock(&PENDING).as_mut().and_then(|p| p.remove(&id)) else {
        return Err(CommandError::new("not_found", format!("no open dialog {id}")));
    };
    let machine_id = server
        .hub
        .view()
        .1
        .dialogs
        .get(&id)
        .and_then(|d| d["machine_id"].as_str().map(str::to_string))
        .unwrap_or_default();
    reply.answer(DialogAnswer { option: option.map(|o| o as usize), text, checked: checked.unwrap_or_default() });
    closed(server, &machine_id, id, "answered", Some(&caller.name));
    Ok(json!({}))
}
