//! Dialogs of running machines (the generic dialog libraries) put to the GUI: a `dialog` event asks, the
//! `answer_dialog` command answers, a `dialog_closed` event tells every client it is over. Open dialogs are
//! part of the view, so a client that connects later still sees them.

use crate::Server;
use crate::protocol::{Caller, CmdResult};
use crate::protocol::{CommandError, Dialog, Event};
use crate::sync::lock;
use rafcon_engine::{DialogAnswer, DialogReply, DialogRequest, Dialogs};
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
    let event = Event::DialogClosed {
        machine_id: machine_id.to_string(),
        id,
        reason: reason.to_string(),
        by: by.map(str::to_string),
    };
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
        let dialog = Dialog {
            id: r.id,
            machine_id: self.machine_id.clone(),
            state_path: r.state_path,
            state_name: r.state_name,
            title: r.title,
            text: r.text,
            options: r.options,
            entry: r.entry,
            checkboxes: r.checkboxes,
        };
        lock(&PENDING).get_or_insert_with(HashMap::new).insert(r.id, reply);
        let event = Event::Dialog { machine_id: self.machine_id.clone(), dialog: dialog.clone() };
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
pub fn answer(
    server: &Server,
    caller: &Caller,
    id: u64,
    option: Option<u64>,
    text: Option<String>,
    checked: Option<Vec<bool>>,
) -> CmdResult {
    let open = server.hub.view().1.dialogs.get(&id).map(|d| (d.options.len(), d.machine_id.clone()));
    let Some((count, machine_id)) = open else {
        return Err(CommandError::not_found(format!("no open dialog {id}")));
    };
    if option.is_some_and(|o| o as usize >= count) {
        return Err(CommandError::bad(format!("dialog {id} has {count} options")));
    }
    let Some(reply) = lock(&PENDING).as_mut().and_then(|p| p.remove(&id)) else {
        return Err(CommandError::not_found(format!("no open dialog {id}")));
    };
    reply.answer(DialogAnswer { option: option.map(|o| o as usize), text, checked: checked.unwrap_or_default() });
    closed(server, &machine_id, id, "answered", Some(&caller.name));
    Ok(crate::protocol::Done {}.into())
}
