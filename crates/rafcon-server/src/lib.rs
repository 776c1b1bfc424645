//! `rafcon serve`: one authenticated JSON-over-WebSocket protocol (docs/protocol.md) for the browser GUI,
//! monitoring ground stations and anybody's own client, plus the embedded GUI itself.
//!
//! Architecture Invariant: no Python here. Execution reaches the server through the [`Execution`] trait;
//! the CLI wires the engine (and its script host) in.
//!
//! Architecture Invariant: the server never waits for a client. Events go into the [`hub::Hub`]'s ring;
//! each client's session reads from it at its own pace and resynchronises from a snapshot if it falls
//! behind.

pub mod auth;
pub mod commands;
pub mod dialogs;
pub mod engine_exec;
pub mod execution;
pub mod files;
mod http;
pub mod hub;
pub mod machines;
pub mod priority;
pub mod problems;
pub mod protocol;
mod session;

pub use auth::{Role, Tokens};
pub use execution::{Execution, NoExecution};

use protocol::{CommandError, ErrorCode};
use rafcon_format::{Loader, SaveOptions};
use rafcon_model::{Diagnostic, State};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Locks a mutex; a panic elsewhere while it was held leaves data the server can still use.
pub(crate) fn lock<T>(m: &std::sync::Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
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
    pub fn library_list(&self) -> Vec<serde_json::Value> {
        self.loader
            .libraries()
            .libraries()
            .into_iter()
            .filter(|l| std::fs::canonicalize(&l.folder).is_ok_and(|f| files::inside(&self.roots, &f)))
            .map(|l| serde_json::json!({"library_path": l.library_path, "library_name": l.library_name}))
            .collect()
    }

    /// Loads a machine folder, with its problems if it could be built. Refused if the folder, or a folder
    /// read for it (its libraries' included), leads out of the allowed folders through a symbolic link.
    pub fn load_machine(
        &self,
        folder: &Path,
    ) -> Result<(rafcon_format::Loaded, Option<problems::Problems>), CommandError> {
        files::check_links(&self.roots, folder, true)?;
        let loaded = self.loader.load(folder);
        files::check_loaded(&self.roots, &loaded)?;
        let problems = loaded.machine.is_some().then(|| problems::Problems::of_load(&loaded));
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
        let folder = self.loader.libraries().resolve(library_path, library_name).map_err(CommandError::not_found)?;
        let (loaded, _) = self.load_machine(&folder)?;
        match loaded.machine {
            Some(sm) => Ok((sm.root.clone(), sm.version.clone().filter(|v| v != "None"))),
            None => Err(CommandError {
                code: ErrorCode::LoadFailed,
                message: format!("library {library_path}/{library_name} could not be loaded"),
                details: serde_json::to_value(&loaded.diagnostics).ok(),
            }),
        }
    }
}

/// How to start a server.
pub struct ServeOptions {
    pub bind: SocketAddr,
    pub tokens: Tokens,
    /// Machines to open at start.
    pub machines: Vec<PathBuf>,
    /// Extra folders in which machines may be opened and saved (besides the opened machines' folders and
    /// the library roots).
    pub workspaces: Vec<PathBuf>,
    pub loader: Loader,
    pub save_options: SaveOptions,
    pub execution: Box<dyn Execution>,
}

#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error("cannot listen on {0}: {1}")]
    Bind(SocketAddr, std::io::Error),
    #[error("{0} could not be loaded")]
    Load(PathBuf, Vec<Diagnostic>),
    #[error("{0}: {1}")]
    Folder(PathBuf, std::io::Error),
    #[error("{0} cannot be opened: {1}")]
    Forbidden(PathBuf, String),
}

/// A running server.
pub struct Running {
    pub addr: SocketAddr,
    pub server: Arc<Server>,
    task: tokio::task::JoinHandle<()>,
    shutdown: tokio::sync::watch::Sender<bool>,
}

impl Running {
    /// Stops accepting connections and ends the server task; open WebSocket sessions are dropped.
    pub async fn shutdown(self) {
        let _ = self.shutdown.send(true);
        if tokio::time::timeout(std::time::Duration::from_millis(500), &mut { self.task }).await.is_err() {
            // Connections still open (WebSockets do not end by themselves): the task is dropped with them.
        }
    }
}

/// Opens the machines, binds and starts serving (inside a tokio runtime). Machines with errors are still
/// opened (so that they can be fixed in the GUI) but cannot run; a machine that cannot be loaded at all is
/// an error.
pub async fn start(opts: ServeOptions) -> Result<(Running, Vec<Diagnostic>), ServeError> {
    let mut roots = Vec::new();
    for m in opts.machines.iter().chain(&opts.workspaces) {
        roots.push(std::fs::canonicalize(m).map_err(|e| ServeError::Folder(m.clone(), e))?);
    }
    for (_, dir) in opts.loader.libraries().roots() {
        roots.push(dir.clone());
    }
    let server = Arc::new(Server {
        hub: hub::Hub::new(),
        tokens: opts.tokens,
        machines: machines::Machines::new(),
        loader: opts.loader,
        roots,
        save_options: opts.save_options,
        execution: opts.execution,
        problems: problems::Checker::new(tokio::runtime::Handle::current()),
    });
    let libraries = server.library_list();
    server.hub.update(|w| w.libraries = libraries);
    let mut diagnostics = Vec::new();
    for m in &opts.machines {
        let path = std::fs::canonicalize(m).map_err(|e| ServeError::Folder(m.clone(), e))?;
        let s = server.clone();
        let p = path.clone();
        let (loaded, problems) = tokio::task::spawn_blocking(move || s.load_machine(&p))
            .await
            .map_err(|e| ServeError::Folder(path.clone(), std::io::Error::other(e)))?
            .map_err(|e| ServeError::Forbidden(path.clone(), e.message))?;
        match (loaded.machine, problems) {
            (Some(sm), Some(problems)) => {
                diagnostics.extend(loaded.diagnostics);
                server.machines.add(&server.hub, sm, Some(path), loaded.folders, problems);
            }
            _ => return Err(ServeError::Load(path, loaded.diagnostics)),
        }
    }
    let listener = tokio::net::TcpListener::bind(opts.bind).await.map_err(|e| ServeError::Bind(opts.bind, e))?;
    let addr = listener.local_addr().map_err(|e| ServeError::Bind(opts.bind, e))?;
    let (shutdown, mut stop) = tokio::sync::watch::channel(false);
    let app = http::router(server.clone());
    let task = tokio::spawn(async move {
        // No Nagle: replies and events are small and must not wait for the peer's delayed ACK.
        let listener = axum::serve::ListenerExt::tap_io(listener, |tcp| {
            let _ = tcp.set_nodelay(true);
        });
        let _ = axum::serve(listener, app)
            .with_graceful_shutdown(async move {
                let _ = stop.changed().await;
            })
            .await;
    });
    Ok((Running { addr, server, task, shutdown }, diagnostics))
}
