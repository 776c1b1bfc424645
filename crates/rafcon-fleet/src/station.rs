//! A ground station (`rafcon station`): a Zenoh router that keeps, per robot, every event in order and
//! without gaps. Live events are offered to the robot's [`store::RobotStore`]; one task per robot asks its
//! `ping` every second and, whenever events are missing (a gap in the live events, a robot that came back
//! after a blackout, a station that started late), fetches them from the robot's cache. The HTTP side is
//! [`http`].

mod http;
pub mod store;

use crate::wire::{CommandRequest, EventsHeader, Ping};
use crate::{FleetError, LinkOptions, keys, zconfig};
use rafcon_server::Tokens;
use rafcon_server::protocol::{CommandError, ErrorCode, Reply, ServerMessage};
use serde_json::Value as J;
use std::collections::{BTreeMap, HashMap};
use std::net::SocketAddr;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;
use store::{Offer, RobotStore};
use tokio::sync::Notify;
use zenoh::sample::SampleKind;

/// How a station starts.
#[derive(Clone, Debug)]
pub struct StationOptions {
    pub link: LinkOptions,
    pub bind: SocketAddr,
    pub tokens: Tokens,
    /// How many events the station keeps per robot.
    pub events_per_robot: usize,
}

/// How long a query waits for the robot's answer (links may have seconds of delay).
const QUERY_TIMEOUT: Duration = Duration::from_secs(15);
/// How often each robot is asked for its newest sequence number.
const PING_EVERY: Duration = Duration::from_secs(1);

pub(crate) struct Inner {
    session: zenoh::Session,
    /// This run of the station, as robots know it (its commands are numbered per name).
    name: String,
    pub(crate) tokens: Tokens,
    capacity: usize,
    robots: Mutex<BTreeMap<String, RobotStore>>,
    wake: Mutex<HashMap<String, Arc<Notify>>>,
    /// The robots' tasks ([`follow`]), ended with the station.
    followers: Mutex<Vec<tokio::task::JoinHandle<()>>>,
    /// Per robot: the next command id and a command not yet answered (sent again first).
    commands: Mutex<HashMap<String, Arc<tokio::sync::Mutex<Outbox>>>>,
}

#[derive(Default)]
struct Outbox {
    next: u64,
    unanswered: Option<CommandRequest>,
}

/// A running station.
pub struct Station {
    pub addr: SocketAddr,
    inner: Arc<Inner>,
    tasks: Vec<tokio::task::JoinHandle<()>>,
}

impl Station {
    /// Stops serving and closes the Zenoh session.
    pub async fn close(self) {
        for t in &self.tasks {
            t.abort();
        }
        for t in lock(&self.inner.followers).drain(..) {
            t.abort();
        }
        let _ = self.inner.session.close().await;
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Starts the router and the HTTP server.
pub async fn start(opts: StationOptions) -> Result<Station, FleetError> {
    let config = zconfig::build(&opts.link, "router")?;
    let listener = tokio::net::TcpListener::bind(opts.bind).await.map_err(|e| FleetError::Bind(opts.bind, e))?;
    let addr = listener.local_addr().map_err(|e| FleetError::Bind(opts.bind, e))?;
    let session = zenoh::open(config).await.map_err(FleetError::zenoh)?;
    let inner = Arc::new(Inner {
        session: session.clone(),
        name: format!("station-{}", &rafcon_server::auth::random_token()[..12]),
        tokens: opts.tokens,
        capacity: opts.events_per_robot,
        robots: Mutex::new(BTreeMap::new()),
        wake: Mutex::new(HashMap::new()),
        followers: Mutex::new(Vec::new()),
        commands: Mutex::new(HashMap::new()),
    });
    let mut tasks = Vec::new();

    // Live events: a callback that only queues, so that Zenoh's receiving never waits for the station.
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<(String, Arc<str>)>();
    let sub = session
        .declare_subscriber(keys::ALL_EVENTS)
        .callback(move |sample| {
            let robot = keys::robot_of(sample.key_expr().as_str()).map(String::from);
            if let (Some(robot), Ok(text)) = (robot, sample.payload().try_to_string()) {
                let _ = tx.send((robot, Arc::from(text.as_ref())));
            }
        })
        .await
        .map_err(FleetError::zenoh)?;
    let i = inner.clone();
    tasks.push(tokio::spawn(async move {
        let _sub = sub;
        while let Some((robot, text)) = rx.recv().await {
            let early = i.with_robot(&robot, |r| r.offer(text) == Offer::Early);
            if early {
                i.wake(&robot);
            }
        }
    }));

    let alive =
        session.liveliness().declare_subscriber(keys::ALL_ALIVE).history(true).await.map_err(FleetError::zenoh)?;
    let i = inner.clone();
    tasks.push(tokio::spawn(async move {
        while let Ok(sample) = alive.recv_async().await {
            let Some(robot) = keys::robot_of(sample.key_expr().as_str()).map(String::from) else { continue };
            let online = sample.kind() == SampleKind::Put;
            i.with_robot(&robot, |r| r.set_online(online));
            if online {
                i.wake(&robot);
            }
        }
    }));

    let app = http::router(inner.clone());
    tasks.push(tokio::spawn(async move {
        let _ = axum::serve(listener, app).await;
    }));
    Ok(Station { addr, inner, tasks })
}

impl Inner {
    /// Runs `f` on the robot's store, made (and its task started) on first sight.
    fn with_robot<R>(self: &Arc<Self>, robot: &str, f: impl FnOnce(&mut RobotStore) -> R) -> R {
        let mut robots = lock(&self.robots);
        if !robots.contains_key(robot) {
            robots.insert(robot.to_string(), RobotStore::new(self.capacity));
            let notify = Arc::new(Notify::new());
            lock(&self.wake).insert(robot.to_string(), notify.clone());
            let task = tokio::spawn(follow(self.clone(), robot.to_string(), notify));
            lock(&self.followers).push(task);
        }
        f(robots.get_mut(robot).expect("inserted above"))
    }

    fn wake(&self, robot: &str) {
        if let Some(n) = lock(&self.wake).get(robot) {
            n.notify_one();
        }
    }

    pub(crate) fn robots(&self) -> MutexGuard<'_, BTreeMap<String, RobotStore>> {
        lock(&self.robots)
    }

    /// One answer to a query of robot `robot`'s service `what` (None: no answer in time).
    async fn ask(&self, robot: &str, what: &str, params: &str, payload: Option<Vec<u8>>) -> Option<Vec<u8>> {
        let selector = if params.is_empty() {
            keys::service(robot, what)
        } else {
            format!("{}?{params}", keys::service(robot, what))
        };
        let get = self.session.get(selector).timeout(QUERY_TIMEOUT);
        let get = match payload {
            Some(p) => get.payload(p),
            None => get,
        };
        let replies = get.await.ok()?;
        while let Ok(reply) = replies.recv_async().await {
            if let Ok(sample) = reply.result() {
                return Some(sample.payload().to_bytes().to_vec());
            }
        }
        None
    }

    /// Brings the robot's store up to the robot's newest event: a new run of the robot's server resets it
    /// (and its snapshot is fetched), missing events are fetched from the robot's cache page by page.
    async fn sync(self: &Arc<Self>, robot: &str, snapshot_of: &mut Option<String>) -> Option<()> {
        let ping: Ping = serde_json::from_slice(&self.ask(robot, "ping", "", None).await?).ok()?;
        self.with_robot(robot, |r| {
            if r.instance.as_deref() != Some(&ping.instance) {
                r.reset(&ping.instance);
            }
            r.robot_seq = r.robot_seq.max(ping.seq);
        });
        if snapshot_of.as_deref() != Some(&ping.instance) {
            let snap: J = serde_json::from_slice(&self.ask(robot, "snapshot", "", None).await?).ok()?;
            if snap.get("instance").and_then(J::as_str) == Some(&ping.instance) {
                self.with_robot(robot, |r| r.set_snapshot(&snap));
                *snapshot_of = Some(ping.instance.clone());
            }
        }
        while self.with_robot(robot, |r| r.behind()) {
            let after = self.with_robot(robot, |r| r.last_seq);
            let page = self.ask(robot, "events", &format!("after={after}"), None).await?;
            let text = String::from_utf8_lossy(&page);
            let mut lines = text.lines();
            let header: EventsHeader = serde_json::from_str(lines.next()?).ok()?;
            let got = self.with_robot(robot, |r| {
                if r.instance.as_deref() != Some(&header.instance) {
                    return None;
                }
                r.robot_seq = r.robot_seq.max(header.newest);
                if header.oldest > r.last_seq + 1 {
                    r.skip_to(header.oldest - 1);
                }
                let mut n = 0;
                for line in lines {
                    r.offer(Arc::from(line));
                    n += 1;
                }
                Some(n)
            })?;
            if got == 0 {
                break;
            }
        }
        Some(())
    }

    /// Sends a command to a robot with the token presented at the station; answers the robot's reply (the
    /// protocol's `{"type":"reply",…}`). Commands to one robot go one at a time, numbered; one that got no
    /// answer is sent again (same number) before the next, so that the robot applies each once, in order.
    pub(crate) async fn command(&self, robot: &str, token: Option<String>, command: J) -> String {
        let outbox = lock(&self.commands).entry(robot.to_string()).or_default().clone();
        let mut outbox = outbox.lock().await;
        if let Some(old) = outbox.unanswered.clone() {
            if self.send(robot, &old).await.is_none() {
                return unreachable(robot, &command);
            }
            outbox.unanswered = None;
        }
        outbox.next += 1;
        let request = CommandRequest { station: self.name.clone(), id: outbox.next, token, command: command.clone() };
        match self.send(robot, &request).await {
            Some(reply) => reply,
            None => {
                outbox.unanswered = Some(request);
                unreachable(robot, &command)
            }
        }
    }

    async fn send(&self, robot: &str, request: &CommandRequest) -> Option<String> {
        let payload = serde_json::to_vec(request).ok()?;
        let reply = self.ask(robot, "command", "", Some(payload)).await?;
        String::from_utf8(reply).ok()
    }
}

fn unreachable(robot: &str, command: &J) -> String {
    let id = command.get("id").cloned().unwrap_or(J::Null);
    let e = CommandError::new(
        ErrorCode::NotAvailable,
        format!("robot {robot} did not answer in time; the command is sent again before the next one"),
    );
    serde_json::to_string(&ServerMessage::Reply(Reply::new(id, Err(e)))).unwrap_or_default()
}

/// One robot's task: syncs when woken (a gap, the robot appearing) and every second while it is online.
async fn follow(inner: Arc<Inner>, robot: String, wake: Arc<Notify>) {
    let mut snapshot_of = None;
    loop {
        let _ = tokio::time::timeout(PING_EVERY, wake.notified()).await;
        if inner.with_robot(&robot, |r| r.online) {
            let _ = inner.sync(&robot, &mut snapshot_of).await;
        }
    }
}
