//! `rafcon serve`: one authenticated JSON-over-WebSocket protocol (docs/protocol.md) for the browser GUI,
//! monitoring ground stations and anybody's own client, plus the embedded GUI itself.
//!
//! Architecture Invariant: no Python here. Execution reaches the server through the [`Execution`] trait;
//! the CLI wires the engine (and its script host) in.
//!
//! The modules import each other without a circle: [`protocol`], `sync`, [`auth`], [`files`], [`problems`]
//! and [`hub`] are leaves or near them; [`server::Server`] holds what connections share; the commands,
//! sessions and the execution backend use it; this root only starts the server.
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
mod forward;
mod http;
pub mod hub;
pub mod machines;
pub mod priority;
pub mod problems;
pub mod protocol;
pub mod server;
mod session;
mod sync;
pub mod undo;

pub use auth::{Role, Tokens};
pub use execution::NoExecution;
pub use server::{Execution, Server};

use rafcon_format::{Loader, SaveOptions};
use rafcon_model::Diagnostic;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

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
    start_tapped(opts, None).await
}

/// [`start`] with a [`hub::Tap`] that sees every event from the first on (the fleet link's cache,
/// crates/rafcon-fleet).
pub async fn start_tapped(
    opts: ServeOptions,
    hub_tap: Option<hub::Tap>,
) -> Result<(Running, Vec<Diagnostic>), ServeError> {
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
    if let Some(tap) = hub_tap {
        server.hub.set_tap(tap);
    }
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
