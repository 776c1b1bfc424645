//! The robot's side of the link (`rafcon serve DIR... --fleet-connect ENDPOINT --robot NAME`): every event
//! of the server's hub goes into the [`EventCache`] and is published under `rafcon/<robot>/<machine>/event`;
//! queryables answer `ping`, `snapshot`, `events?after=N` from the cache and `command`s carrying a token; a
//! liveliness token says the robot is there.
//!
//! Architecture Invariant: nothing here can slow a run. The hub's tap only pushes into the cache; the
//! publisher drops what the link cannot take (stations fetch it later from the cache); commands are
//! answered on the server's runtime, like a WebSocket client's.

use crate::cache::{Cached, EventCache};
use crate::wire::{CommandRequest, EventsHeader, Ping};
use crate::{FleetError, LinkOptions, keys, zconfig};
use rafcon_server::Server;
use rafcon_server::commands::{self, Caller};
use rafcon_server::protocol::{CommandError, ErrorCode, Reply, ServerMessage};
use serde_json::Value as J;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard};
use tokio::sync::Notify;
use zenoh::qos::CongestionControl;
use zenoh::query::Query;

/// How a robot joins the fleet.
#[derive(Clone, Debug)]
pub struct RobotOptions {
    /// The robot's name: one chunk of a key expression.
    pub robot: String,
    pub link: LinkOptions,
    /// The cache's budget of event text, in bytes.
    pub cache_bytes: usize,
}

/// At most this much event text in one answer to `events` (a station asks again for the rest).
pub const PAGE_BYTES: usize = 4 * 1024 * 1024;

/// The robot's link; dropping it leaves the fleet (the liveliness token goes with the session).
pub struct RobotLink {
    session: zenoh::Session,
    tasks: Vec<tokio::task::JoinHandle<()>>,
}

impl RobotLink {
    /// Closes the session: stations see the robot vanish.
    pub async fn close(self) {
        for t in &self.tasks {
            t.abort();
        }
        let _ = self.session.close().await;
    }
}

/// The events of the server for the link: filled by the hub's tap from the server's first event on.
pub struct Feed {
    cache: Mutex<EventCache>,
    news: Notify,
}

impl Feed {
    pub fn new(cache_bytes: usize) -> Arc<Feed> {
        Arc::new(Feed { cache: Mutex::new(EventCache::new(cache_bytes)), news: Notify::new() })
    }

    /// The hub's tap (`ServeOptions::hub_tap`): a push into the cache.
    pub fn tap(self: &Arc<Self>) -> rafcon_server::hub::Tap {
        let feed = self.clone();
        Box::new(move |seq, event, text| {
            let machine = event.machine_id().map(Arc::from);
            feed.cache().push(Cached { seq, machine, text: Arc::from(text.as_str()) });
            feed.news.notify_one();
        })
    }

    fn cache(&self) -> MutexGuard<'_, EventCache> {
        self.cache.lock().unwrap_or_else(|e| e.into_inner())
    }
}

struct Shared {
    server: Arc<Server>,
    robot: String,
    feed: Arc<Feed>,
    /// Per station: the id of the last command applied and its reply.
    applied: tokio::sync::Mutex<HashMap<String, (u64, String)>>,
}

impl Shared {
    fn cache(&self) -> MutexGuard<'_, EventCache> {
        self.feed.cache()
    }
}

/// Checks the options before the server starts (a bad name or endpoint is an error of the command line).
pub fn check(opts: &RobotOptions) -> Result<(), FleetError> {
    keys::check_name(&opts.robot)?;
    zconfig::build(&opts.link, "peer").map(|_| ())
}

/// Joins the fleet with the server whose hub taps `feed`: opens the Zenoh session (connecting in the
/// background while the link is down: the robot runs without it), declares the queryables and the
/// liveliness token.
pub async fn start(server: Arc<Server>, feed: Arc<Feed>, opts: RobotOptions) -> Result<RobotLink, FleetError> {
    keys::check_name(&opts.robot)?;
    let config = zconfig::build(&opts.link, "peer")?;
    let shared = Arc::new(Shared {
        server: server.clone(),
        robot: opts.robot.clone(),
        feed,
        applied: tokio::sync::Mutex::new(HashMap::new()),
    });
    let session = zenoh::open(config).await.map_err(FleetError::zenoh)?;
    let robot = &opts.robot;
    let token = session.liveliness().declare_token(keys::service(robot, "alive")).await.map_err(FleetError::zenoh)?;
    let mut tasks = vec![tokio::spawn(publish(session.clone(), shared.clone()))];
    for what in ["ping", "snapshot", "events", "command"] {
        let q = session.declare_queryable(keys::service(robot, what)).await.map_err(FleetError::zenoh)?;
        let shared = shared.clone();
        tasks.push(tokio::spawn(async move {
            while let Ok(query) = q.recv_async().await {
                answer(&shared, what, query).await;
            }
        }));
    }
    // The token lives as long as the session's tasks.
    tasks.push(tokio::spawn(async move {
        let _token = token;
        std::future::pending::<()>().await;
    }));
    Ok(RobotLink { session, tasks })
}

/// Publishes the cache's events in order as they come, one publisher per machine.
async fn publish(session: zenoh::Session, shared: Arc<Shared>) {
    let mut publishers: HashMap<Option<Arc<str>>, zenoh::pubsub::Publisher<'static>> = HashMap::new();
    let mut done = 0u64;
    loop {
        let batch = shared.cache().entries_after(done);
        if batch.is_empty() {
            shared.feed.news.notified().await;
            continue;
        }
        for e in batch {
            done = e.seq;
            if !publishers.contains_key(&e.machine) {
                let key = keys::event(&shared.robot, e.machine.as_deref());
                match session.declare_publisher(key).congestion_control(CongestionControl::Drop).await {
                    Ok(p) => {
                        publishers.insert(e.machine.clone(), p);
                    }
                    Err(err) => {
                        eprintln!("rafcon serve: fleet: cannot publish events of {:?}: {err}", e.machine);
                        continue;
                    }
                }
            }
            if let Some(p) = publishers.get(&e.machine) {
                // Dropped when the link is congested or down: stations fetch it from the cache.
                let _ = p.put(e.text.as_bytes().to_vec()).await;
            }
        }
    }
}

async fn answer(shared: &Arc<Shared>, what: &str, query: Query) {
    let instance = shared.server.hub.instance().to_string();
    let body = match what {
        "ping" => {
            // The hub's lock before the cache's, never both: the hub's tap takes the cache's under the hub's.
            let seq = shared.server.hub.seq();
            let oldest = shared.cache().oldest();
            serde_json::to_string(&Ping { seq, oldest, instance }).unwrap_or_default()
        }
        // A station is no editing user: the snapshot carries nobody's undo lists.
        "snapshot" => shared.server.hub.snapshot(false, "").to_string(),
        "events" => {
            let after = query.parameters().get("after").and_then(|a| a.parse::<u64>().ok()).unwrap_or(0);
            let page = shared.cache().after(after, PAGE_BYTES);
            let header = EventsHeader { oldest: page.oldest, newest: page.newest, instance };
            let mut out = serde_json::to_string(&header).unwrap_or_default();
            for t in page.texts {
                out.push('\n');
                out.push_str(&t);
            }
            out
        }
        _ => command(shared, query.payload().map(|p| p.to_bytes().to_vec()).unwrap_or_default()).await,
    };
    let _ = query.reply(query.key_expr().clone(), body.into_bytes()).await;
}

fn refused(code: ErrorCode, message: String) -> String {
    serde_json::to_string(&ServerMessage::Reply(Reply::new(J::Null, Err(CommandError::new(code, message)))))
        .unwrap_or_default()
}

/// A station's command: refused without one of the server's tokens (and logged), applied with the token's
/// role as a WebSocket client's would be, each station's commands once and in the order of their ids.
async fn command(shared: &Arc<Shared>, payload: Vec<u8>) -> String {
    let request: CommandRequest = match serde_json::from_slice(&payload) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("rafcon serve: fleet: refused a command that is not a fleet command request: {e}");
            return refused(ErrorCode::BadRequest, format!("not a fleet command request: {e}"));
        }
    };
    let name = request.command.get("cmd").and_then(J::as_str).unwrap_or("?").to_string();
    let Some(role) = request.token.as_deref().and_then(|t| shared.server.tokens.role_of(t)) else {
        eprintln!(
            "rafcon serve: fleet: refused command {} ({name}) of station {:?}: no valid token",
            request.id, request.station
        );
        return refused(ErrorCode::Forbidden, "a valid token of this robot is required".into());
    };
    // One command at a time, so that a retry waits for the first try's answer.
    let mut applied = shared.applied.lock().await;
    if let Some((last, reply)) = applied.get(&request.station) {
        if request.id == *last {
            return reply.clone();
        }
        if request.id != last + 1 {
            return refused(
                ErrorCode::Refused,
                format!(
                    "command {} of station {:?} is out of order: the last applied was {last}",
                    request.id, request.station
                ),
            );
        }
    }
    let id = request.command.get("id").cloned().unwrap_or(J::Null);
    let caller = Caller { role, name: format!("station {}", request.station) };
    let result = commands::handle(&shared.server, &caller, request.command).await;
    let reply = serde_json::to_string(&ServerMessage::Reply(Reply::new(id, result))).unwrap_or_default();
    applied.insert(request.station, (request.id, reply.clone()));
    reply
}
