//! What the protocol's commands (docs/protocol.md section 6, [`Command`]) do to the open machines; the
//! execution commands are the execution backend's (`engine_exec`).

use crate::Server;
use crate::auth::Role;
use crate::files;
use crate::machines::{self, Change, Entry};
use crate::protocol::{
    ChangeKind, Command, CommandName, Done, EditApplied, Event, FolderEntry, FolderListing, FolderRoot, FolderRoots,
    LibraryContent, LibraryInserted, LibraryList, LibraryRoot, MachineList, MachineOpened, Pong, SavedTo, Script,
    Undone,
};
use crate::sync::lock;
use rafcon_model::{Edit, LibraryState, StateMachine, StatePath, StateType};
use serde_json::Value as J;
use std::path::Path;
use std::sync::{Arc, Mutex};

pub use crate::protocol::{Caller, CmdResult, CommandError, ErrorCode};

fn bad(msg: impl Into<String>) -> CommandError {
    CommandError::bad(msg)
}

/// The role command `cmd` needs; `None` for unknown commands.
pub fn required_role(cmd: &str) -> Option<Role> {
    CommandName::parse(cmd).map(CommandName::required_role)
}

fn entry(server: &Server, machine_id: &str) -> Result<Arc<Mutex<Entry>>, CommandError> {
    server.machines.get(machine_id).ok_or_else(|| CommandError::not_found(format!("no open machine {machine_id:?}")))
}

fn edit_error(e: rafcon_model::EditError) -> CommandError {
    let details = match &e {
        rafcon_model::EditError::Violates(d) => Some(d.clone()),
        _ => None,
    };
    CommandError { code: ErrorCode::EditRefused, message: e.to_string(), details }
}

/// Runs a client's message: the command it names is checked against the caller's role before its fields are
/// read. `hello` is the session's.
pub async fn handle(server: &Arc<Server>, caller: &Caller, msg: J) -> CmdResult {
    let name = Command::name_of(&msg)?;
    let need = name.required_role();
    if caller.role < need {
        return Err(CommandError::new(
            ErrorCode::Forbidden,
            format!(
                "{} needs the {} role; this connection has the {} role",
                name.as_str(),
                need.name(),
                caller.role.name()
            ),
        ));
    }
    match Command::from_message(msg)? {
        Command::Hello { .. } => Err(bad("hello is the first message of a WebSocket session, and only that")),
        Command::Ping {} => Ok(Pong { seq: server.hub.seq() }.into()),
        Command::ListMachines {} => Ok(MachineList { machines: server.machines.ids() }.into()),
        Command::GetScript { machine_id, path } => get_script(server, &machine_id, &path),
        Command::Edit { machine_id, edit, layout } => {
            Ok(apply_edit(server, &machine_id, caller, *edit, layout)?.into())
        }
        Command::SetScript { machine_id, path, script, layout } => {
            let edit = Edit::SetScript { path, script: Some(script) };
            Ok(apply_edit(server, &machine_id, caller, edit, layout)?.into())
        }
        Command::Undo { machine_id } => undo_redo(server, caller, &machine_id, ChangeKind::Undo),
        Command::Redo { machine_id } => undo_redo(server, caller, &machine_id, ChangeKind::Redo),
        Command::NewMachine { name, state_type } => new_machine(server, name, state_type),
        Command::OpenMachine { path } => open_machine(server, &path).await,
        Command::CloseMachine { machine_id, force } => close_machine(server, &machine_id, force == Some(true)),
        Command::SaveMachine { machine_id } => save_machine(server, &machine_id, None).await,
        Command::SaveMachineAs { machine_id, path } => save_machine(server, &machine_id, Some(&path)).await,
        Command::ListFolder { path } => list_folder(server, path.as_deref()),
        Command::ListLibraries {} => {
            let libraries = server.library_list();
            let roots = server.loader.libraries().roots().iter();
            let roots = roots.map(|(n, f)| LibraryRoot { name: n.clone(), folder: f.clone() }).collect();
            Ok(LibraryList { libraries, roots }.into())
        }
        Command::GetLibraryContent { library_path, library_name } => {
            let (content, _) = server.load_library(&library_path, &library_name).await?;
            Ok(LibraryContent { state: content }.into())
        }
        insert @ Command::InsertLibrary { .. } => insert_library(server, caller, insert).await,
        // Execution, breakpoints, global variables and history are the execution backend's.
        execution => server.execution.command(server, caller, execution),
    }
}

fn get_script(server: &Server, machine_id: &str, path: &StatePath) -> CmdResult {
    let e = entry(server, machine_id)?;
    let st = machines::state_at(&lock(&e), path).map_err(|e| CommandError::not_found(e.to_string()))?;
    match st.script() {
        Some(s) => Ok(Script { script: Some(s.to_string()) }.into()),
        None if st.state_type().has_script() => Ok(Script { script: None }.into()),
        None => Err(bad(format!("state {path} ({:?}) has no script", st.name))),
    }
}

fn undo_error(e: crate::undo::UndoError) -> CommandError {
    match e {
        crate::undo::UndoError::Edit(e) => edit_error(e),
        crate::undo::UndoError::Redo { edit, reason } => {
            CommandError { message: format!("cannot redo {edit}: {reason}"), ..edit_error(*reason) }
        }
        conflict => CommandError::new(ErrorCode::UndoConflict, conflict.to_string()),
    }
}

/// Undoes or redoes the caller's own newest edit (docs/protocol.md, "undo"): planned on a copy, judged by the
/// running engine, then made, or refused with nothing changed.
fn undo_redo(server: &Arc<Server>, caller: &Caller, machine_id: &str, change: ChangeKind) -> CmdResult {
    let e = entry(server, machine_id)?;
    let mut g = lock(&e);
    let undo = change == ChangeKind::Undo;
    let Some(plan) = machines::plan(&g, &caller.name, undo).map_err(undo_error)? else {
        let (code, what) = if undo { (ErrorCode::NothingToUndo, "undo") } else { (ErrorCode::NothingToRedo, "redo") };
        return Err(CommandError::new(code, format!("{} has nothing to {what}", caller.name)));
    };
    server.execution.check_live_edit(&g.id, Some(&plan.edit))?;
    let change = Change::of_plan(change, &plan);
    let description = plan.description.clone();
    machines::commit(&mut g, plan);
    server.execution.model_changed(&g.id);
    machines::publish_change(&server.hub, &g, change, &caller.name);
    server.schedule_check(&g.id, &g.problems_due);
    Ok(Undone { description }.into())
}

fn new_machine(server: &Server, name: Option<String>, state_type: Option<String>) -> CmdResult {
    let name = name.unwrap_or_else(|| "new state machine".to_string());
    let ty = match state_type {
        None => StateType::Hierarchy,
        Some(t) => StateType::parse(&t)
            .filter(|t| !matches!(t, StateType::Library | StateType::Decider))
            .ok_or_else(|| bad(format!("unknown state_type {t:?}")))?,
    };
    if name.is_empty() || name.contains('/') {
        return Err(bad("a state name must not be empty nor contain '/'"));
    }
    let mut root = rafcon_model::State::new(ty, name);
    root.meta = rafcon_model::Value::None;
    let mut sm = StateMachine::new(root);
    sm.creation_time = rafcon_format::creation_time_now();
    let problems = crate::problems::Problems::of_new(&sm);
    let id = server.machines.add(&server.hub, sm, None, Default::default(), problems);
    Ok(MachineOpened { machine_id: id, already_open: None, diagnostics: None }.into())
}

async fn open_machine(server: &Arc<Server>, path: &str) -> CmdResult {
    let path = server.confine(Path::new(path), true)?;
    if let Some(id) = server.machines.find_path(&path) {
        return Ok(MachineOpened { machine_id: id, already_open: Some(true), diagnostics: None }.into());
    }
    let s = server.clone();
    let p = path.clone();
    let (loaded, problems) = tokio::task::spawn_blocking(move || s.load_machine(&p))
        .await
        .map_err(|e| CommandError::new(ErrorCode::IoError, e.to_string()))??;
    let (Some(sm), Some(problems)) = (loaded.machine, problems) else {
        return Err(CommandError {
            code: ErrorCode::LoadFailed,
            message: format!("{} could not be loaded", path.display()),
            details: Some(loaded.diagnostics),
        });
    };
    let id = server.machines.add(&server.hub, sm, Some(path), loaded.folders, problems);
    Ok(MachineOpened { machine_id: id, already_open: None, diagnostics: Some(loaded.diagnostics) }.into())
}

fn close_machine(server: &Server, machine_id: &str, force: bool) -> CmdResult {
    let e = entry(server, machine_id)?;
    let (id, dirty) = {
        let g = lock(&e);
        (g.id.clone(), g.dirty())
    };
    if dirty && !force {
        return Err(CommandError::new(
            ErrorCode::UnsavedChanges,
            format!("machine {id} has unsaved changes; save it or close with \"force\": true"),
        ));
    }
    server.execution.stop(&id).ok();
    server.machines.remove(&server.hub, &id);
    Ok(Done {}.into())
}

/// `save_machine` (into the machine's folder) or, with a path, `save_machine_as`.
async fn save_machine(server: &Arc<Server>, machine_id: &str, save_as: Option<&str>) -> CmdResult {
    let e = entry(server, machine_id)?;
    let target = if let Some(path) = save_as {
        let p = server.confine(Path::new(path), false)?;
        // Only into a new or empty folder, or over a state machine.
        if let Some(existing) = files::Dir::open(&server.roots, &p, false).ok()
            && existing.entries().is_ok_and(|e| !e.is_empty())
            && !existing.has_file("statemachine.json")
        {
            return Err(CommandError::new(
                ErrorCode::ForbiddenPath,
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
        .map_err(|e| CommandError::new(ErrorCode::IoError, e.to_string()))??;
    let saved_path = std::fs::canonicalize(&target).unwrap_or(target);
    let mut g = lock(&e);
    g.saved_root = sm.root.clone();
    g.path = Some(saved_path.clone());
    g.folders = rafcon_format::folders_of(&sm, &saved_path, opts);
    server.execution.folders_changed(&id, &g.folders);
    let dirty = g.dirty();
    server.hub.publish(Event::Saved { machine_id: id.clone(), path: saved_path.clone() }, |w| {
        if let Some(v) = w.machines.get_mut(&id) {
            v.dirty = dirty;
            v.path = Some(saved_path.clone());
        }
    });
    Ok(SavedTo { path: saved_path }.into())
}

fn list_folder(server: &Server, path: Option<&str>) -> CmdResult {
    // Without a path: the folders the server may use.
    let Some(path) = path else {
        let roots = server.roots.iter();
        let roots = roots.map(|r| FolderRoot { path: r.clone(), is_machine: r.join("statemachine.json").is_file() });
        return Ok(FolderRoots { roots: roots.collect() }.into());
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
            let is_machine = opened.child(&name, false).ok().flatten().is_some_and(|d| d.has_file("statemachine.json"))
                || (ty == rustix::fs::FileType::Symlink && p.join("statemachine.json").is_file());
            entries.push(FolderEntry { name: name.to_string_lossy().into_owned(), path: p, is_machine });
        }
    }
    Ok(FolderListing { is_machine: opened.has_file("statemachine.json"), path: dir, folders: entries }.into())
}

async fn insert_library(server: &Arc<Server>, caller: &Caller, cmd: Command) -> CmdResult {
    let Command::InsertLibrary { machine_id, parent, library_path, library_name, name, meta, layout } = cmd else {
        return Err(bad("not insert_library"));
    };
    let (content, version) = server.load_library(&library_path, &library_name).await?;
    let mut lib = LibraryState::new(&library_path, &library_name);
    lib.version = version;
    let name = name.unwrap_or_else(|| library_name.clone());
    let mut state = rafcon_model::edit::library_state(name, lib, content);
    if let Some(meta) = meta {
        state.meta = rafcon_model::Value::from_meta_json(
            serde_json::from_value(meta).map_err(|e| bad(format!("field `meta`: {e}")))?,
        );
    }
    let edit = Edit::AddState { parent: parent.clone(), state: Box::new(state), index: None };
    let EditApplied { edit, scope } = apply_edit(server, &machine_id, caller, edit, layout)?;
    let id = match &edit {
        Edit::AddState { state, .. } => state.id.as_str().to_string(),
        _ => String::new(),
    };
    Ok(LibraryInserted { path: format!("{parent}/{id}"), edit, scope }.into())
}

fn apply_edit(
    server: &Arc<Server>,
    machine_id: &str,
    caller: &Caller,
    edit: Edit,
    layout: Option<bool>,
) -> Result<EditApplied, CommandError> {
    let e = entry(server, machine_id)?;
    let applied = edit_entry(server, &e, edit, Some(&caller.name), layout == Some(true))?;
    Ok(EditApplied { edit: applied.edit, scope: applied.scope })
}

/// Applies an edit to an open machine as a client's edit is: checked against the running execution, kept
/// in the modification history (in `user`'s undo; `None`: a script's, nobody's), announced to every client.
fn edit_entry(
    server: &Arc<Server>,
    e: &Arc<Mutex<Entry>>,
    edit: Edit,
    user: Option<&str>,
    layout: bool,
) -> Result<rafcon_model::Applied, CommandError> {
    let mut g = lock(e);
    server.execution.check_live_edit(&g.id, Some(&edit))?;
    check_depth(&g, &edit)?;
    let was_clean = !g.dirty();
    let (applied, change) = machines::apply_edit(&mut g, edit, user).map_err(edit_error)?;
    // The automatic layout of a machine opened without one leaves it unsaved as it was (RAFCON does
    // not mark a machine changed for the layout it makes up on opening).
    if was_clean && layout {
        g.saved_root = g.snapshot().root.clone();
    }
    server.execution.model_changed(&g.id);
    machines::publish_change(&server.hub, &g, change, user.unwrap_or(crate::auth::SCRIPT_USER));
    server.schedule_check(&g.id, &g.problems_due);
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
            ErrorCode::EditRefused,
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
/// client's edit, announced as made by `script`, in nobody's undo.
pub fn script_edit(server: &Arc<Server>, machine_id: &str, edit: Edit) -> Result<rafcon_model::Applied, CommandError> {
    let e = entry(server, machine_id)?;
    edit_entry(server, &e, edit, None, false)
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
