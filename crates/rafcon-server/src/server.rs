//! The server's shared state ([`Server`]: the hub, the open machines, the loader, the allowed folders, the
//! execution backend, the problem checker) and the [`Execution`] trait through which execution reaches
//! it.

use crate::auth::Tokens;
use crate::problems::{self, Due, Problems};
use crate::protocol::{Caller, CmdResult, Command, CommandError, ErrorCode, Event, LibraryRef};
use crate::sync::lock;
use crate::{files, hub, machines};
use rafcon_format::{Loader, SaveOptions};
use rafcon_model::{Diagnostic, Edit, State, StatePath};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::Ordering;

/// The execution side of the protocol (execution control, breakpoints, global variables, history), behind
/// a trait so that the protocol layer does not depend on how machines are run. One real implementation,
/// `engine_exec::EngineExecution`; the trait stays for `execution::NoExecution`, the editing-only server
/// of the tests of files, links and hostile input.
pub trait Execution: Send + Sync {
    /// Execution, breakpoint, global-variable and history commands.
    fn command(&self, server: &Arc<Server>, caller: &Caller, cmd: Command) -> CmdResult;
    /// Whether an edit (or undo/redo, `None`) may be applied to machine `machine_id` now (`edit_refused`
    /// if not).
    fn check_live_edit(&self, machine_id: &str, edit: Option<&Edit>) -> Result<(), CommandError>;
    /// The model of `machine_id` changed (containers waiting for a transition re-check it).
    fn model_changed(&self, machine_id: &str);
    /// Stops the machine if it runs and forgets its engine (before closing it).
    fn stop(&self, machine_id: &str) -> Result<(), CommandError>;
    /// The machine was saved: its states' folders (breakpoint keys, script files) are these now.
    fn folders_changed(&self, _machine_id: &str, _folders: &HashMap<StatePath, PathBuf>) {}
}

/// Everything the server shares between connections.
pub struct Server {
    pub hub: hub::Hub,
    pub tokens: Tokens,
    pub machines: machines::Machines,
    pub loader: Loader,
    /// Folders that may be read and written through the server (canonical).
    pub roots: Vec<PathBuf>,
    pub save_options: SaveOptions,
    pub execution: Box<dyn Execution>,
    pub problems: problems::Checker,
}

impl Server {
    pub fn confine(&self, path: &Path, must_exist: bool) -> Result<PathBuf, CommandError> {
        files::confine(&self.roots, path, must_exist)
    }

    /// The libraries under the library roots, for the library manager (those a link leads out to are left
    /// out: they cannot be loaded through the server).
    pub fn library_list(&self) -> Vec<LibraryRef> {
        self.loader
            .libraries()
            .libraries()
            .into_iter()
            .filter(|l| std::fs::canonicalize(&l.folder).is_ok_and(|f| files::inside(&self.roots, &f)))
            .map(|l| LibraryRef { library_path: l.library_path, library_name: l.library_name })
            .collect()
    }

    /// Loads a machine folder, with its problems if it could be built. Refused if the folder, or a folder
    /// read for it (its libraries' included), leads out of the allowed folders through a symbolic link.
    pub fn load_machine(&self, folder: &Path) -> Result<(rafcon_format::Loaded, Option<Problems>), CommandError> {
        files::check_links(&self.roots, folder, true)?;
        let loaded = self.loader.load(folder);
        files::check_loaded(&self.roots, &loaded)?;
        let problems = loaded.machine.is_some().then(|| Problems::of_load(&loaded));
        Ok((loaded, problems))
    }

    /// Loads a library's root state (cached by the loader).
    pub async fn load_library(
        self: &Arc<Self>,
        library_path: &str,
        library_name: &str,
    ) -> Result<(Arc<State>, Option<String>), CommandError> {
        let (s, lp, ln) = (self.clone(), library_path.to_string(), library_name.to_string());
        tokio::task::spawn_blocking(move || s.load_library_now(&lp, &ln))
            .await
            .map_err(|e| CommandError::new(ErrorCode::IoError, e.to_string()))?
    }

    /// [`Server::load_library`] on the calling thread.
    pub fn load_library_now(
        &self,
        library_path: &str,
        library_name: &str,
    ) -> Result<(Arc<State>, Option<String>), CommandError> {
        let folder = self
            .loader
            .libraries()
            .resolve(library_path, library_name)
            .map_err(|e| CommandError::not_found(e.to_string()))?;
        let (loaded, _) = self.load_machine(&folder)?;
        match loaded.machine {
            Some(sm) => Ok((sm.root.clone(), sm.version.clone().filter(|v| v != "None"))),
            None => Err(CommandError {
                code: ErrorCode::LoadFailed,
                message: format!("library {library_path}/{library_name} could not be loaded"),
                details: Some(loaded.diagnostics.clone()),
            }),
        }
    }

    /// The errors of open machine `machine_id` as it is now, checked afresh (not the last list published):
    /// what refuses a start. `None`: no such machine.
    pub fn errors_now(&self, machine_id: &str) -> Option<Vec<Diagnostic>> {
        let (_, now) = self.checked_now(machine_id)?;
        Some(now.into_iter().filter(Diagnostic::is_error).collect())
    }

    /// The problems of an open machine as the view has them, and as they are now.
    fn checked_now(&self, machine_id: &str) -> Option<(Problems, Vec<Diagnostic>)> {
        let e = self.machines.get(machine_id)?;
        let (sm, folders) = {
            let g = lock(&e);
            (g.snapshot(), g.folders.clone())
        };
        let known = self.hub.update(|w| w.machines.get(machine_id).map(|v| v.problems.clone()))?;
        let now = known.recheck(&sm, &folders);
        Some((known, now))
    }

    /// Checks machine `machine_id` again soon, unless a check is already on its way (`due`, its entry's);
    /// publishes a `problems` event if the list changed. Called after every change of the model (edit,
    /// undo, redo), from any thread; the checks run one at a time ([`problems::Checker`]).
    pub fn schedule_check(self: &Arc<Self>, machine_id: &str, due: &Due) {
        if due.swap(true, Ordering::AcqRel) {
            return;
        }
        let runtime = self.problems.runtime.clone();
        let serial = self.problems.one_at_a_time.clone();
        let (server, id, due) = (self.clone(), machine_id.to_string(), due.clone());
        runtime.spawn(async move {
            tokio::time::sleep(problems::SETTLE).await;
            let _one = serial.lock().await;
            // Changes from here on schedule a check of their own.
            due.store(false, Ordering::Release);
            let (s, id2) = (server.clone(), id.clone());
            let Ok(Some(problems)) = tokio::task::spawn_blocking(move || {
                let (known, now) = s.checked_now(&id2)?;
                (now != known.now).then_some(now)
            })
            .await
            else {
                return;
            };
            let event = Event::Problems { machine_id: id.clone(), problems: problems.clone() };
            server.hub.publish(event, |w| {
                if let Some(v) = w.machines.get_mut(&id) {
                    v.problems.now = problems;
                }
            });
        });
    }
}
