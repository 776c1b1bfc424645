//! Dialogs on the terminal (`rafcon run` with a terminal on stdin): the question on stderr, the answer
//! read from stdin, one question at a time. A question whose state was preempted meanwhile is dropped.

use rafcon_engine::{DialogAnswer, DialogReply, DialogRequest, Dialogs};
use std::io::{BufRead, IsTerminal, Write};
use std::sync::Mutex;
use std::sync::mpsc::{Sender, channel};

/// Answers dialogs on the terminal; one thread reads stdin for every question, in order.
pub struct TerminalDialogs {
    questions: Mutex<Sender<(DialogRequest, DialogReply)>>,
}

impl TerminalDialogs {
    /// Dialogs on the terminal, if stdin is one.
    pub fn if_terminal() -> Option<TerminalDialogs> {
        if !std::io::stdin().is_terminal() {
            return None;
        }
        let (tx, rx) = channel::<(DialogRequest, DialogReply)>();
        std::thread::Builder::new()
            .name("dialogs".into())
            .spawn(move || {
                let stdin = std::io::stdin();
                let mut lines = stdin.lock().lines();
                for (request, reply) in rx {
                    if reply.is_closed() {
                        continue;
                    }
                    match ask_on(&request, &mut lines) {
                        Some(answer) if !reply.is_closed() => reply.answer(answer),
                        Some(_) => eprintln!("(the state was preempted: answer ignored)"),
                        None => reply.answer(DialogAnswer {
                            checked: vec![false; request.checkboxes.len()],
                            ..DialogAnswer::default()
                        }),
                    }
                }
            })
            .ok()?;
        Some(TerminalDialogs { questions: Mutex::new(tx) })
    }
}

impl Dialogs for TerminalDialogs {
    fn ask(&self, request: DialogRequest, reply: DialogReply) {
        let tx = self.questions.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Err(back) = tx.send((request, reply)) {
            let (request, reply) = back.0;
            reply.answer(DialogAnswer { checked: vec![false; request.checkboxes.len()], ..DialogAnswer::default() });
        }
    }

    fn withdraw(&self, _id: u64) {
        eprintln!("(the dialog's state was preempted: the question is withdrawn)");
    }
}

/// Asks one question; `None` at the end of input.
fn ask_on(r: &DialogRequest, lines: &mut impl Iterator<Item = std::io::Result<String>>) -> Option<DialogAnswer> {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "\n── dialog of state {:?} [{}] ──", r.state_name, r.state_path);
    for line in [&r.title, &r.text] {
        if !line.is_empty() {
            let _ = writeln!(err, "{line}");
        }
    }
    let mut answer = DialogAnswer { checked: vec![false; r.checkboxes.len()], ..DialogAnswer::default() };
    if let Some(initial) = &r.entry {
        let _ = write!(err, "text{}: ", if initial.is_empty() { String::new() } else { format!(" [{initial}]") });
        let _ = err.flush();
        let text = lines.next()?.ok()?;
        answer.text = Some(if text.is_empty() { initial.clone() } else { text });
    }
    if !r.checkboxes.is_empty() {
        for (i, c) in r.checkboxes.iter().enumerate() {
            let _ = writeln!(err, "  [{}] {c}", i + 1);
        }
        let _ = write!(err, "checked (numbers separated by spaces, empty: none): ");
        let _ = err.flush();
        let line = lines.next()?.ok()?;
        for n in line.split_whitespace().filter_map(|w| w.parse::<usize>().ok()) {
            if let Some(slot) = answer.checked.get_mut(n.wrapping_sub(1)) {
                *slot = true;
            }
        }
    }
    for (i, o) in r.options.iter().enumerate() {
        let _ = writeln!(err, "  {}) {o}", i + 1);
    }
    loop {
        let _ = write!(err, "answer 1-{} (empty: close without an answer): ", r.options.len());
        let _ = err.flush();
        let line = lines.next()?.ok()?;
        let line = line.trim();
        if line.is_empty() {
            return Some(answer);
        }
        // A number, or the text of an option.
        let chosen = line
            .parse::<usize>()
            .ok()
            .filter(|n| (1..=r.options.len()).contains(n))
            .map(|n| n - 1)
            .or_else(|| r.options.iter().position(|o| o.eq_ignore_ascii_case(line)));
        match chosen {
            Some(i) => {
                answer.option = Some(i);
                return Some(answer);
            }
            None => {
                let _ = writeln!(err, "{line:?} is none of the options");
            }
        }
    }
}
