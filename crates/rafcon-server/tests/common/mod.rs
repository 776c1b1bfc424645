//! Test harness: a real server on a loopback port and a small WebSocket client speaking the protocol.

#![allow(clippy::unwrap_used, dead_code)]

use futures_util::{SinkExt, StreamExt};
use rafcon_server::{Role, ServeOptions, Tokens};
use serde_json::{Value as J, json};
use std::path::{Path, PathBuf};
use std::time::Duration;
use tokio_tungstenite::tungstenite::Message;

pub const EDITOR: &str = "editor-token-0123456789";
pub const OPERATOR: &str = "operator-token-0123456789";
pub const VIEWER: &str = "viewer-token-0123456789";

pub fn testdata(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata").join(rel)
}

pub fn copy_dir(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for e in std::fs::read_dir(src).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dst.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), dst.join(e.file_name())).unwrap();
        }
    }
}

/// A server with the three tokens and the given machines open.
pub async fn server(machines: Vec<PathBuf>, workspaces: Vec<PathBuf>) -> rafcon_server::Running {
    let mut tokens = Tokens::new();
    tokens.add(EDITOR, Role::Editor);
    tokens.add(OPERATOR, Role::Operator);
    tokens.add(VIEWER, Role::Viewer);
    let opts = ServeOptions {
        bind: "127.0.0.1:0".parse().unwrap(),
        tokens,
        machines,
        workspaces,
        loader: rafcon_format::Loader::default(),
        save_options: Default::default(),
        execution: Box::new(rafcon_server::NoExecution),
    };
    rafcon_server::start(opts).await.unwrap().0
}

type Ws = tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// A protocol client that remembers every event and snapshot it saw.
pub struct Client {
    ws: Ws,
    next_id: u64,
    pub events: Vec<J>,
    pub snapshots: Vec<J>,
    pub last_seq: u64,
    pub other: Vec<J>,
}

impl Client {
    pub async fn connect(addr: std::net::SocketAddr, token: &str) -> Client {
        let (ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws?token={token}")).await.unwrap();
        Client { ws, next_id: 0, events: Vec::new(), snapshots: Vec::new(), last_seq: 0, other: Vec::new() }
    }

    /// Connects and says hello; waits for the snapshot or the replayed events.
    pub async fn hello(addr: std::net::SocketAddr, token: &str, last_seq: Option<u64>) -> Client {
        let mut c = Client::connect(addr, token).await;
        let r = c.request(json!({"cmd": "hello", "protocol": 1, "last_seq": last_seq, "client": "test"})).await;
        assert_eq!(r["ok"], true, "{r}");
        if last_seq.is_none() {
            c.wait_for(|c| !c.snapshots.is_empty()).await;
        }
        c
    }

    pub async fn send_text(&mut self, text: &str) {
        self.ws.send(Message::Text(text.into())).await.unwrap();
    }

    fn absorb(&mut self, v: J) -> Option<J> {
        match v["type"].as_str() {
            Some("event") => {
                let seq = v["seq"].as_u64().unwrap();
                assert_eq!(seq, self.last_seq + 1, "events arrive in order without gaps: {v}");
                self.last_seq = seq;
                self.events.push(v["event"].clone());
                None
            }
            Some("snapshot") => {
                self.last_seq = v["seq"].as_u64().unwrap();
                self.snapshots.push(v);
                None
            }
            Some("reply") => Some(v),
            _ => {
                self.other.push(v);
                None
            }
        }
    }

    pub async fn recv(&mut self) -> Option<J> {
        match tokio::time::timeout(Duration::from_secs(10), self.ws.next()).await {
            Ok(Some(Ok(Message::Text(t)))) => Some(serde_json::from_str(t.as_str()).unwrap()),
            Ok(Some(Ok(_))) => Some(J::Null),
            _ => None,
        }
    }

    /// Sends a command (an `id` is added) and returns its reply, absorbing events meanwhile.
    pub async fn request(&mut self, mut cmd: J) -> J {
        self.next_id += 1;
        cmd["id"] = json!(self.next_id);
        self.send_text(&cmd.to_string()).await;
        self.reply_for(json!(self.next_id)).await
    }

    pub async fn reply_for(&mut self, id: J) -> J {
        loop {
            let v = self.recv().await.expect("connection closed or silent while waiting for a reply");
            if let Some(r) = self.absorb(v)
                && r["id"] == id
            {
                return r;
            }
        }
    }

    /// Reads messages until `cond` holds (10 s at most).
    pub async fn wait_for(&mut self, cond: impl Fn(&Client) -> bool) {
        self.wait_for_within(Duration::from_secs(10), cond).await
    }

    /// Reads messages until `cond` holds, for at most `limit`.
    pub async fn wait_for_within(&mut self, limit: Duration, cond: impl Fn(&Client) -> bool) {
        let deadline = tokio::time::Instant::now() + limit;
        while !cond(self) {
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            match tokio::time::timeout(left, self.ws.next()).await {
                Ok(Some(Ok(Message::Text(t)))) => {
                    let v: J = serde_json::from_str(t.as_str()).unwrap();
                    self.absorb(v);
                }
                Ok(Some(Ok(_))) => {}
                _ => panic!(
                    "condition not reached; events: {:?}",
                    self.events.iter().map(|e| e["kind"].clone()).collect::<Vec<_>>()
                ),
            }
        }
    }

    pub async fn close(mut self) {
        let _ = self.ws.close(None).await;
    }
}

/// The model of machine `id` in the newest snapshot, with every later edit event applied.
pub fn model_after_events(c: &Client, id: &str) -> J {
    let snap = c.snapshots.last().unwrap();
    let mut model =
        snap["machines"].as_array().unwrap().iter().find(|m| m["machine_id"] == id).unwrap()["model"].clone();
    let start = snap["seq"].as_u64().unwrap();
    let skip = c.events.len() - (c.last_seq - start) as usize;
    for e in &c.events[skip..] {
        if e["kind"] == "edit" && e["machine_id"] == id {
            replace_subtree(&mut model, e["scope"].as_str().unwrap(), e["state"].clone());
        }
    }
    model
}

/// Replaces the state at `scope` (ids joined by '/') in a model JSON.
pub fn replace_subtree(model: &mut J, scope: &str, state: J) {
    let ids: Vec<&str> = scope.split('/').collect();
    let mut cur = &mut model["root"];
    for id in &ids[1..] {
        cur = &mut cur["kind"]["states"][*id];
    }
    *cur = state;
}

/// A `log` event of machine m1 (for tests that publish events of their own into the hub).
pub fn log_event(message: &str) -> rafcon_server::protocol::Event {
    rafcon_server::protocol::Event::Log {
        machine_id: "m1".into(),
        path: None,
        level: "INFO".into(),
        logger: "test".into(),
        message: message.into(),
        time: Some(0.0),
        skipped: None,
    }
}
