//! Protocol commands (docs/protocol.md section 6): parsing, the role each needs, and what they do.

use crate::Server;
use crate::auth::Role;
use crate::files;
use crate::lock;
use crate::machines::{self, Change, Entry};
use rafcon_model::{Edit, LibraryState, StateMachine, StatePath, StateType};
use serde_json::{Value as J, json};
use std::path::Path;
use std::sync::{Arc, Mutex};

/// A command's failure, sent as `{"ok": false, "error": {...}}`.
#[derive(Debug)]
pub struct CommandError {
    pub code: &'static str,
    pub message: String,
    pub details: Option<J>,
}

impl CommandError {
    pub fn new(code: &'static str, message: impl Into<String>) -> CommandError {
        CommandError { code, message: message.into(), details: None }
    }

    pub fn to_json(&self) -> J {
        let mut e = json!({"code": self.code, "message": self.message});
        if let Some(d) = &self.details {
            e["diagnostics"] = d.clone();
        }
        e
    }
}

pub type CmdResult = Result<J, CommandError>;

fn bad(msg: impl Into<String>) -> CommandError {
    CommandError::new("bad_request", msg)
}

/// Who sends a command.
pub struct Caller {
    pub role: Role,
    pub name: String,
}

/// The role each command needs; `None` for unknown commands.
pub fn required_role(cmd: &str) -> Option<Role> {
    Some(match cmd {
        "hello"
        | "ping"
        | "get_script"
        | "list_libraries"
        | "get_library_content"
        | "list_global_variables"
        | "list_runs"
        | "get_history"
        | "list_machines"
        | "list_folder" => Role::Viewer,
        "start"
        | "pause"
        | "resume"
        | "stop"
        | "step_into"
        | "step_over"
        | "step_out"
        | "step_back"
        | "run_to"
        | "run_only"
        | "run_selected"
        | "start_from_history"
        | "add_breakpoint"
        | "remove_breakpoint"
        | "enable_breakpoint"
        | "set_global_variable"
        | "delete_global_variable"
        | "answer_dialog" => Role::Operator,
        "edit" | "undo" | "redo" | "set_script" | "insert_library" | "new_machine" | "open_machine"
        | "close_machine" | "save_machine" | "save_machine_as" => Role::Editor,
        _ => return None,
    })
}

fn str_field<'a>(msg: &'a J, name: &str) -> Result<&'a str, CommandError> {
    msg.get(name).and_then(J::as_str).ok_or_else(|| bad(format!("field `{name}` is required (a string)")))
}

fn path_field(msg: &J, name: &str) -> Result<StatePath, CommandError> {
    let s = str_field(msg, name)?;
    StatePath::parse(s).ok_or_else(|| bad(format!("field `{name}`: {s:?} is not a state path (ids joined by '/')")))
}

fn entry(server: &Server, msg: &J) -> Result<Arc<Mutex<Entry>>, CommandError> {
    let id = str_field(msg, "machine_id")?;
    server.machines.get(id).ok_or_else(|| CommandError::new("not_found", format!("no open machine {id:?}")))
}

fn edit_error(e: rafcon_model::EditError) -> CommandError {
    let details = match &e {
        rafcon_model::EditError::Violates(d) => serde_json::to_value(d).ok(),
        _ => None,
    };
    CommandError { code: "edit_refused", message: e.to_string(), details }
}

/// Runs a command; `hello` is handled by the session.
pub async fn handle(server: &Arc<Server>, caller: &Caller, msg: &J) -> CmdResult {
    let cmd = msg.get("cmd").and_then(J::as_str).ok_or_else(|| bad("every command needs a string field `cmd`"))?;
    let need =
        required_role(cmd).ok_or_else(|| CommandError::new("unknown_command", format!("unknown command {cmd:?}")))?;
    if caller.role < need {
        return Err(CommandError::new(
            "forbidden",
            format!("{cmd} needs the {} role; this connection has the {} role", need.name(), caller.role.name()),
        ));
    }
    match cmd {
        "ping" => Ok(json!({"seq": server.hub.seq()})),
        "list_machines" => Ok(json!({"machines": server.machines.ids()})),
        "get_script" => {
            let e = entry(server, msg)?;
            let path = path_field(msg, "path")?;
            let st = machines::state_at(&lock(&e), &path).map_err(|e| CommandError::new("not_found", e.to_string()))?;
            match st.script() {
                Some(s) => Ok(json!({"script": &**s})),
                None if st.state_type().has_script() => Ok(json!({"script": null})),
                None => Err(bad(format!("state {path} ({:?}) has no script", st.name))),
            }
        }
        "edit" => {
            let edit: Edit =
                serde_json::from_value(msg.get("edit").cloned().ok_or_else(|| bad("field `edit` is required"))?)
                    .map_err(|e| bad(format!("field `edit`: {e}")))?;
            apply_edit(server, msg, caller, edit)
        }
        "set_script" => {
            let path = path_field(msg, "path")?;
            let script =
                msg.get("script").and_then(J::as_str).ok_or_else(|| bad("field `script` is required (a string)"))?;
            apply_edit(server, msg, caller, Edit::SetScript { path, script: Some(script.to_string()) })
        }
        "undo" | "redo" => {
            let e = entry(server, msg)?;
            let mut g = lock(&e);
            // What undo or redo will apply, for the running engine to judge.
            let next = if cmd == "undo" {
                g.history.done().last().map(|a| a.inverse.clone())
            } else {
                g.history.undone().last().map(|a| a.edit.clone())
            };
            server.execution.check_live_edit(&g.id, next.as_ref()).map_err(|m| CommandError::new("edit_refused", m))?;
            let r = if cmd == "undo" { machines::undo(&mut g) } else { machines::redo(&mut g) };
            match r.map_err(edit_error)? {
                None => Err(CommandError::new(
                    if cmd == "undo" { "nothing_to_undo" } else { "nothing_to_redo" },
                    format!("nothing to {cmd}"),
                )),
                Some(a) => {
                    server.execution.model_changed(&g.id);
                    let change = if cmd == "undo" { Change::Undo(&a) } else { Change::Redo(&a) };
                    machines::publish_change(&server.hub, &g, change, &caller.name);
                    crate::problems::schedule(server, &g);
                    Ok(json!({"description": a.edit.describe()}))
                }
            }
        }
        "new_machine" => {
            let name = msg.get("name").and_then(J::as_str).unwrap_or("new state machine");
            let ty = match msg.get("state_type").and_then(J::as_str) {
                None => StateType::Hierarchy,
                Some(t) => StateType::parse(t)
                    .filter(|t| !matches!(t, StateType::Library | StateType::Decider))
                    .ok_or_else(|| bad(format!("unknown state_type {t:?}")))?,
            };
            let mut root = rafcon_model::State::new(ty, name);
            if name.is_empty() || name.contains('/') {
                return Err(bad("a state name must not be empty nor contain '/'"));
            }
            root.meta = rafcon_model::Value::None;
            let mut sm = StateMachine::new(root);
            sm.creation_time = rafcon_format::creation_time_now();
            let problems = crate::problems::Problems::of_new(&sm);
            let id = server.machines.add(&server.hub, sm, None, Default::default(), problems);
            Ok(json!({"machine_id": id}))
        }
        "open_machine" => {
            let path = server.confine(Path::new(str_field(msg, "path")?), true)?;
            if let Some(id) = server.machines.find_path(&path) {
                return Ok(json!({"machine_id": id, "already_open": true}));
            }
            let s = server.clone();
            let p = path.clone();
            let (loaded, problems) = tokio::task::spawn_blocking(move || s.load_machine(&p))
                .await
                .map_err(|e| CommandError::new("io_error", e.to_string()))??;
            let diags = serde_json::to_value(&loaded.diagnostics).unwrap_or(J::Null);
            let (Some(sm), Some(problems)) = (loaded.machine, problems) else {
                return Err(CommandError {
                    code: "load_failed",
                    message: format!("{} could not be loaded", path.display()),
                    details: Some(diags),
                });
            };
            let id = server.machines.add(&server.hub, sm, Some(path), loaded.folders, problems);
            Ok(json!({"machine_id": id, "diagnostics": diags}))
        }
        "close_machine" => {
            let e = entry(server, msg)?;
            let (id, dirty) = {
                let g = lock(&e);
                (g.id.clone(), g.dirty())
            };
            if dirty && !msg.get("force").and_then(J::as_bool).unwrap_or(false) {
                return Err(CommandError::new(
                    "unsaved_changes",
                    format!("machine {id} has unsaved changes; save it or close with \"force\": true"),
                ));
            }
            server.execution.stop(&id).ok();
            server.machines.remove(&server.hub, &id);
            Ok(json!({}))
        }
        "save_machine" | "save_machine_as" => {
            let e = entry(server, msg)?;
            let target = if cmd == "save_machine_as" {
                let p = server.confine(Path::new(str_field(msg, "path")?), false)?;
                // Only into a new or empty folder, or over a state machine.
                if let Some(existing) = files::Dir::open(&server.roots, &p, false).ok()
                    && existing.entries().is_ok_and(|e| !e.is_empty())
                    && !existing.has_file("statemachine.json")
                {
                    return Err(CommandError::new(
                        "forbidden_path",
                        format!("{} exists and is not a state machine folder", p.display()),
                    ));
                }
                p
            } else {
                lock(&e).path.clone().ok_or_else(|| bad("this machine has no folder yet: use save_machine_as"))?
            };
            let (sm, id) = {
                let g = lock(&e);
                (g.snapshot(), g.id.clone())
            };
            let opts = server.save_options;
            let (s, t, sm2) = (server.clone(), target.clone(), sm.clone());
            tokio::task::spawn_blocking(move || files::save_machine(&s.roots, &sm2, &t, opts))
                .await
                .map_err(|e| CommandError::new("io_error", e.to_string()))??;
            let saved_path = std::fs::canonicalize(&target).unwrap_or(target);
            let mut g = lock(&e);
            g.saved_root = sm.root.clone();
            g.path = Some(saved_path.clone());
            g.folders = rafcon_format::folders_of(&sm, &saved_path, opts);
            server.execution.folders_changed(&id, &g.folders);
            let dirty = g.dirty();
            server.hub.publish(json!({"kind": "saved", "machine_id": id, "path": saved_path}), |w| {
                if let Some(v) = w.machines.get_mut(&id) {
                    v.dirty = dirty;
                    v.path = Some(saved_path.clone());
                }
            });
            Ok(json!({"path": saved_path}))
        }
        "list_folder" => {
            // Without a path: the folders the server may use.
            let Some(path) = msg.get("path").and_then(J::as_str) else {
                let roots: Vec<J> = server
                    .roots
                    .iter()
                    .map(|r| json!({"path": r, "is_machine": r.join("statemachine.json").is_file()}))
                    .collect();
                return Ok(json!({"roots": roots}));
            };
            let dir = server.confine(Path::new(path), true)?;
            let opened = files::Dir::open(&server.roots, &dir, false)?;
            let mut entries = Vec::new();
            for (name, ty) in opened.entries()? {
                if name.to_string_lossy().starts_with('.') {
                    continue;
                }
                let p = dir.join(&name);
                // A linked folder is listed if it leads to an allowed one (then opened there).
                let listed = match ty {
                    rustix::fs::FileType::Directory => true,
                    rustix::fs::FileType::Symlink => {
                        std::fs::canonicalize(&p).is_ok_and(|t| t.is_dir() && files::inside(&server.roots, &t))
                    }
                    _ => false,
                };
                if listed {
                    let is_machine =
                        opened.child(&name, false).ok().flatten().is_some_and(|d| d.has_file("statemachine.json"))
                            || (ty == rustix::fs::FileType::Symlink && p.join("statemachine.json").is_file());
                    entries.push(json!({"name": name.to_string_lossy(), "path": p, "is_machine": is_machine}));
                }
            }
            Ok(json!({"path": dir, "is_machine": opened.has_file("statemachine.json"), "folders": entries}))
        }
        "list_libraries" => {
            let libs = server.library_list();
            let roots: Vec<J> =
                server.loader.libraries().roots().iter().map(|(n, f)| json!({"name": n, "folder": f})).collect();
            Ok(json!({"libraries": libs, "roots": roots}))
        }
        "get_library_content" => {
            let (lp, ln) = (str_field(msg, "library_path")?, str_field(msg, "library_name")?);
            let (content, _) = server.load_library(lp, ln).await?;
            Ok(json!({"state": serde_json::to_value(&*content).unwrap_or(J::Null)}))
        }
        "insert_library" => {
            let parent = path_field(msg, "parent")?;
            let (lp, ln) = (str_field(msg, "library_path")?, str_field(msg, "library_name")?);
            let (content, version) = server.load_library(lp, ln).await?;
            let mut lib = LibraryState::new(lp, ln);
            lib.version = version;
            let name = msg.get("name").and_then(J::as_str).unwrap_or(ln).to_string();
            let mut state = rafcon_model::edit::library_state(name, lib, content);
            if let Some(meta) = msg.get("meta") {
                state.meta = rafcon_model::Value::from_meta_json(
                    serde_json::from_value(meta.clone()).map_err(|e| bad(format!("field `meta`: {e}")))?,
                );
            }
            let reply = apply_edit(
                server,
                msg,
                caller,
                Edit::AddState { parent: parent.clone(), state: Box::new(state), index: None },
            )?;
            let id = reply["edit"]["state"]["id"].as_str().unwrap_or_default().to_string();
            Ok(json!({"path": format!("{parent}/{id}"), "edit": reply["edit"], "scope": reply["scope"]}))
        }
        // Execution, breakpoints, global variables and history are the execution backend's.
        _ => server.execution.command(server, caller, cmd, msg),
    }
}

fn apply_edit(server: &Arc<Server>, msg: &J, caller: &Caller, edit: Edit) -> CmdResult {
    let e = entry(server, msg)?;
    let layout = msg.get("layout").and_then(J::as_bool) == Some(true);
    let applied = edit_entry(server, &e, edit, &caller.name, layout)?;
    Ok(json!({"edit": applied.edit, "scope": applied.scope}))
}

/// Applies an edit to an open machine as a client's edit is: checked against the running execution, kept
/// in the undo history, announced to every client.
fn edit_entry(
    server: &Arc<Server>,
    e: &Arc<Mutex<Entry>>,
    edit: Edit,
    by: &str,
    layout: bool,
) -> Result<rafcon_model::Applied, CommandError> {
    let mut g = lock(e);
    server.execution.check_live_edit(&g.id, Some(&edit)).map_err(|m| CommandError::new("edit_refused", m))?;
    check_depth(&g, &edit)?;
    let was_clean = !g.dirty();
    let applied = machines::apply_edit(&mut g, edit).map_err(edit_error)?;
    // The automatic layout of a machine opened without one leaves it unsaved as it was (RAFCON does
    // not mark a machine changed for the layout it makes up on opening).
    if was_clean && layout {
        g.saved_root = g.snapshot().root.clone();
    }
    server.execution.model_changed(&g.id);
    machines::publish_change(&server.hub, &g, Change::Edit(&applied), by);
    crate::problems::schedule(server, &g);
    Ok(applied)
}

/// How deeply states may nest in a machine edited through the server. Real machines nest about ten levels
/// (the loader refuses folders nested deeper than 128); thousands of levels would exhaust a thread's stack
/// in the recursive checks, serialisation and drop of the model.
pub const MAX_STATE_DEPTH: usize = 128;

/// Refuses an edit after which states would nest deeper than [`MAX_STATE_DEPTH`], judged on a copy of the
/// machine (which shares all unchanged states with it).
fn check_depth(entry: &Entry, edit: &Edit) -> Result<(), CommandError> {
    let mut trial = entry.snapshot();
    let Ok(applied) = rafcon_model::apply(&mut trial, edit.clone()) else { return Ok(()) };
    let scope = applied.scope.unwrap_or_else(|| trial.root_path());
    let depth = trial.state(&scope).map_or(0, |s| scope.len() + subtree_depth(s));
    if depth > MAX_STATE_DEPTH {
        dismantle(trial.root);
        return Err(CommandError::new(
            "edit_refused",
            format!("states would nest {depth} levels deep; at most {MAX_STATE_DEPTH} are allowed"),
        ));
    }
    Ok(())
}

/// How many levels of states are below `state` (0 for a state without children), without recursion.
fn subtree_depth(state: &rafcon_model::State) -> usize {
    let mut deepest = 0;
    let mut stack: Vec<(&rafcon_model::State, usize)> = vec![(state, 0)];
    while let Some((s, d)) = stack.pop() {
        deepest = deepest.max(d);
        stack.extend(s.children().map(|c| (&**c, d + 1)));
    }
    deepest
}

/// Drops a model level by level: dropping a very deep one recursively would exhaust the stack.
fn dismantle(root: Arc<rafcon_model::State>) {
    let mut stack = vec![root];
    while let Some(s) = stack.pop() {
        if let Ok(mut state) = Arc::try_unwrap(s)
            && let Some(c) = state.container_mut()
        {
            let children = std::mem::take(&mut c.states);
            stack.extend(children.values().cloned());
        }
    }
}

/// An edit made by a script of the running machine (`self.parent.add_state(...)`): the same path as a
/// client's edit, announced as made by `script`.
pub fn script_edit(server: &Arc<Server>, machine_id: &str, edit: Edit) -> Result<rafcon_model::Applied, String> {
    let e = server.machines.get(machine_id).ok_or_else(|| format!("no open machine {machine_id:?}"))?;
    edit_entry(server, &e, edit, "script", false).map_err(|e| e.message)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_known_command_has_a_role() {
        assert_eq!(required_role("edit"), Some(Role::Editor));
        assert_eq!(required_role("pause"), Some(Role::Operator));
        assert_eq!(required_role("get_script"), Some(Role::Viewer));
        assert_eq!(required_role("format_disk"), None);
    }
}
