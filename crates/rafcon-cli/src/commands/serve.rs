//! `rafcon serve [DIR]...`: the HTTP + WebSocket server with the GUI (docs/protocol.md).

use crate::machine_args::LibraryArgs;
use rafcon_format::SaveOptions;
use rafcon_server::{Role, ServeOptions, Tokens};
use std::net::SocketAddr;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// State machine folders to open.
    pub dirs: Vec<PathBuf>,
    /// Address to listen on; port 0 picks a free port.
    #[arg(long, default_value = "127.0.0.1:8766")]
    pub bind: SocketAddr,
    /// Token with the editor role, printed in the URL (default: an editor token of --token-file, else a
    /// random one).
    #[arg(long, value_name = "TOKEN")]
    pub token: Option<String>,
    /// File with `ROLE TOKEN` lines (roles: viewer, operator, editor) for more tokens.
    #[arg(long, value_name = "F")]
    pub token_file: Option<PathBuf>,
    /// A folder in which machines may be opened and saved (repeatable), besides the opened machines'
    /// folders and the library roots.
    #[arg(long, value_name = "DIR")]
    pub workspace: Vec<PathBuf>,
    #[command(flatten)]
    pub libs: LibraryArgs,
}

pub fn run(args: Args) -> u8 {
    let setup = match args.libs.setup() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("rafcon serve: {e}");
            return 2;
        }
    };
    for d in &setup.diagnostics {
        eprintln!("{d}");
    }
    let mut tokens = Tokens::new();
    if let Some(f) = &args.token_file
        && let Err(e) = tokens.add_file(f)
    {
        eprintln!("rafcon serve: {e}");
        return 2;
    }
    if let Some(t) = &args.token {
        if t.len() < 16 {
            eprintln!("rafcon serve: --token must be at least 16 characters");
            return 2;
        }
        tokens.add(t, Role::Editor);
    }
    // The printed URL carries an editor token: --token, else one from the token file, else a random one.
    if args.token.is_none() && tokens.any_with(Role::Editor).is_none() {
        tokens.add(&rafcon_server::auth::random_token(), Role::Editor);
    }
    let shown = args.token.clone().or_else(|| tokens.any_with(Role::Editor).map(String::from)).unwrap_or_default();
    // The server's threads yield the CPU to the engine's (rafcon_server::priority).
    let rt = match tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .on_thread_start(rafcon_server::priority::lower_this_thread)
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("rafcon serve: {e}");
            return 1;
        }
    };
    let host = match crate::execution::python_host() {
        Ok(h) => h,
        Err(e) => {
            eprintln!("rafcon serve: cannot start Python for the scripts: {e}");
            return 1;
        }
    };
    let config = crate::execution::engine_config(&setup.config);
    host.set_log_level(config.log_level);
    let execution = rafcon_server::engine_exec::EngineExecution::new(host, rafcon_python::shared_gvm(), config);
    let opts = ServeOptions {
        bind: args.bind,
        tokens,
        machines: args.dirs.clone(),
        workspaces: args.workspace.clone(),
        loader: setup.loader,
        save_options: SaveOptions::from(&setup.config),
        execution: Box::new(execution),
    };
    rt.block_on(async move {
        let (running, diagnostics) = match rafcon_server::start(opts).await {
            Ok(r) => r,
            Err(rafcon_server::ServeError::Load(path, diags)) => {
                for d in diags {
                    eprintln!("{d}");
                }
                eprintln!("rafcon serve: {} could not be loaded", path.display());
                return 1;
            }
            Err(e) => {
                eprintln!("rafcon serve: {e}");
                return if matches!(e, rafcon_server::ServeError::Bind(..)) { 1 } else { 2 };
            }
        };
        crate::output::println(&format!("rafcon serve: listening on http://{}/?token={shown}", running.addr));
        for d in diagnostics {
            eprintln!("{d}");
        }
        let _ = tokio::signal::ctrl_c().await;
        eprintln!("rafcon serve: shutting down");
        running.shutdown().await;
        0
    })
}
