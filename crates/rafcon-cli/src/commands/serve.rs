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
    /// Address to listen on: HOST:PORT, HOST a name (localhost) or an address ([::1] for IPv6); port 0
    /// picks a free port.
    #[arg(long, default_value = "127.0.0.1:8766", value_parser = parse_bind)]
    pub bind: SocketAddr,
    /// Token with the editor role, printed in the URL (default: an editor token of --token-file, else a
    /// random one).
    #[arg(long, value_name = "TOKEN")]
    pub token: Option<String>,
    /// File with `ROLE TOKEN [NAME]` lines (roles: viewer, operator, editor) for more tokens; NAME names the
    /// token's user (the history's "who", the owner of an undo history).
    #[arg(long, value_name = "F")]
    pub token_file: Option<PathBuf>,
    /// A folder in which machines may be opened and saved (repeatable), besides the opened machines'
    /// folders and the library roots.
    #[arg(long, value_name = "DIR")]
    pub workspace: Vec<PathBuf>,
    #[command(flatten)]
    pub libs: LibraryArgs,
    #[cfg(feature = "fleet")]
    #[command(flatten)]
    pub fleet: super::serve_fleet::FleetArgs,
}

/// The tokens of `--token` (role editor) and `--token-file`s, and the editor token the printed URL
/// carries: the first `--token`, else one of the files, else a random one (then added).
pub(crate) fn tokens(given: &[String], files: &[PathBuf]) -> Result<(Tokens, String), String> {
    let mut tokens = Tokens::new();
    for f in files {
        tokens.add_file(f).map_err(|e| e.to_string())?;
    }
    for t in given {
        if t.len() < 16 {
            return Err("--token must be at least 16 characters".into());
        }
        if let Some(r) = tokens.role_given(t).filter(|r| *r != Role::Editor) {
            return Err(format!(
                "--token is listed in the token file with the {} role; a token has one role",
                r.name()
            ));
        }
        tokens.add(t, Role::Editor);
    }
    if given.is_empty() && tokens.any_with(Role::Editor).is_none() {
        tokens.add(&rafcon_server::auth::random_token(), Role::Editor);
    }
    let shown = given.first().cloned().or_else(|| tokens.any_with(Role::Editor).map(String::from)).unwrap_or_default();
    Ok((tokens, shown))
}

/// HOST:PORT with HOST a name or an address; a name's IPv4 address is preferred (`localhost` is
/// 127.0.0.1, as browsers and clients try it first).
pub(crate) fn parse_bind(s: &str) -> Result<SocketAddr, String> {
    if let Ok(a) = s.parse() {
        return Ok(a);
    }
    if s.rsplit_once(':').is_none_or(|(_, port)| port.parse::<u16>().is_err()) {
        return Err(format!("{s:?} is not HOST:PORT (e.g. 127.0.0.1:8766, localhost:0, [::1]:8766)"));
    }
    let addrs: Vec<SocketAddr> =
        std::net::ToSocketAddrs::to_socket_addrs(s).map_err(|e| format!("{s:?}: {e}"))?.collect();
    addrs.iter().find(|a| a.is_ipv4()).or(addrs.first()).copied().ok_or_else(|| format!("{s:?} names no address"))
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
    let (tokens, shown) = match tokens(args.token.as_slice(), args.token_file.as_slice()) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("rafcon serve: {e}");
            return 2;
        }
    };
    #[cfg(feature = "fleet")]
    let fleet = match args.fleet.prepare() {
        Ok(f) => f,
        Err(e) => {
            eprintln!("rafcon serve: {e}");
            return 2;
        }
    };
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
        #[cfg(feature = "fleet")]
        let tap = fleet.as_ref().map(|f| f.tap());
        #[cfg(not(feature = "fleet"))]
        let tap = None;
        let (running, diagnostics) = match rafcon_server::start_tapped(opts, tap).await {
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
        #[cfg(feature = "fleet")]
        let link = match fleet {
            Some(f) => match f.join(running.server.clone()).await {
                Ok(link) => Some(link),
                Err(e) => {
                    eprintln!("rafcon serve: {e}");
                    running.shutdown().await;
                    return 2;
                }
            },
            None => None,
        };
        let _ = tokio::signal::ctrl_c().await;
        eprintln!("rafcon serve: shutting down");
        #[cfg(feature = "fleet")]
        if let Some(link) = link {
            link.close().await;
        }
        running.shutdown().await;
        0
    })
}

#[cfg(test)]
mod tests {
    use super::parse_bind;

    #[test]
    fn bind_takes_addresses_and_host_names_with_a_port() {
        assert_eq!(parse_bind("127.0.0.1:0").unwrap().to_string(), "127.0.0.1:0");
        assert_eq!(parse_bind("[::1]:8766").unwrap().to_string(), "[::1]:8766");
        let local = parse_bind("localhost:0").unwrap();
        assert!(local.ip().is_loopback() && local.port() == 0, "{local}");
        assert!(parse_bind("localhost").unwrap_err().contains("HOST:PORT"));
        assert!(parse_bind("localhost:http").unwrap_err().contains("HOST:PORT"));
    }
}
