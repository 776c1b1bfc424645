//! Dialogs a running state puts to its operator (the generic dialog libraries): the question, who answers
//! it ([`Dialogs`]: the terminal, the server's GUI), and the script's wait for the answer, which ends early
//! when the state is preempted. Without anyone to answer, a dialog is closed unanswered (logged).

use crate::activation::Activation;
use crate::bus::lock;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// A question: a message with buttons, optionally a text entry and checkboxes.
#[derive(Clone, Debug, PartialEq)]
pub struct DialogRequest {
    /// Unique in the process.
    pub id: u64,
    /// The asking state: its path of ids and its name.
    pub state_path: String,
    pub state_name: String,
    pub title: String,
    pub text: String,
    /// The buttons, in order; the answer names one by its index.
    pub options: Vec<String>,
    /// `Some(initial text)`: the dialog has a text entry.
    pub entry: Option<String>,
    pub checkboxes: Vec<String>,
}

/// What the operator answered. `option: None` = the dialog was closed without choosing a button.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DialogAnswer {
    pub option: Option<usize>,
    pub text: Option<String>,
    pub checked: Vec<bool>,
}

/// Who answers dialogs of an engine (see [`crate::Engine::set_dialogs`]).
pub trait Dialogs: Send + Sync {
    /// Shows `request`; the answer goes to `reply`, from any thread, once.
    fn ask(&self, request: DialogRequest, reply: DialogReply);
    /// The state stopped waiting without an answer (it was preempted): take the question back.
    fn withdraw(&self, _id: u64) {}
}

struct Slot {
    answered: AtomicBool,
    answer: Mutex<Option<DialogAnswer>>,
}

/// Where the answer to one dialog goes. Cheap to clone; the first answer counts.
#[derive(Clone)]
pub struct DialogReply {
    slot: Arc<Slot>,
    act: Arc<Activation>,
}

impl DialogReply {
    pub fn answer(&self, answer: DialogAnswer) {
        {
            let mut a = lock(&self.slot.answer);
            if a.is_some() {
                return;
            }
            *a = Some(answer);
        }
        self.slot.answered.store(true, Ordering::SeqCst);
        self.act.wake();
    }

    /// Whether the asking state no longer waits (answered, or preempted).
    pub fn is_closed(&self) -> bool {
        self.slot.answered.load(Ordering::SeqCst) || self.act.preempted()
    }
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// Asks through `dialogs` and waits for the answer; `None` if the state was preempted first.
pub(crate) fn ask(
    dialogs: Option<&Arc<dyn Dialogs>>,
    act: &Arc<Activation>,
    mut request: DialogRequest,
    log_unanswered: impl FnOnce(&DialogRequest),
) -> Option<DialogAnswer> {
    request.id = NEXT_ID.fetch_add(1, Ordering::Relaxed);
    let Some(dialogs) = dialogs else {
        log_unanswered(&request);
        return Some(DialogAnswer { checked: vec![false; request.checkboxes.len()], ..DialogAnswer::default() });
    };
    let slot = Arc::new(Slot { answered: AtomicBool::new(false), answer: Mutex::new(None) });
    let id = request.id;
    dialogs.ask(request, DialogReply { slot: slot.clone(), act: act.clone() });
    let preempted = act.wait_for(|| slot.answered.load(Ordering::SeqCst));
    let answer = lock(&slot.answer).take();
    if answer.is_none() && preempted {
        dialogs.withdraw(id);
    }
    answer
}
