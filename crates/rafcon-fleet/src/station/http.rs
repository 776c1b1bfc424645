//! The station's HTTP side: `GET /api/fleet` (every robot, online or not, its machines), `GET
//! /api/fleet/ROBOT/events?after=SEQ` (the events held, one message a line), `POST
//! /api/fleet/ROBOT/command` (a command for the robot, carrying the presented token), `GET
//! /api/fleet/ROBOT/snapshot`, `GET /api/health`, and the fleet page. Every `/api/fleet…` request needs one
//! of the station's tokens (`?token=`, `Authorization: Bearer`).

use super::Inner;
use super::store::MachineInfo;
use axum::Router;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use serde::Serialize;
use std::collections::HashMap;
use std::sync::Arc;

type Params = Query<HashMap<String, String>>;

pub(super) fn router(inner: Arc<Inner>) -> Router {
    Router::new()
        .route("/api/health", get(|| async { axum::Json(serde_json::json!({"ok": true, "fleet": true})) }))
        .route("/api/fleet", get(fleet))
        .route("/api/fleet/{robot}/events", get(events))
        .route("/api/fleet/{robot}/snapshot", get(snapshot))
        .route("/api/fleet/{robot}/command", post(command))
        .fallback(page)
        .with_state(inner)
}

fn presented(q: &HashMap<String, String>, headers: &HeaderMap) -> Option<String> {
    if let Some(t) = q.get("token") {
        return Some(t.clone());
    }
    let v = headers.get(header::AUTHORIZATION)?.to_str().ok()?;
    v.strip_prefix("Bearer ").map(|t| t.trim().to_string())
}

/// The presented token, if the station knows it.
fn authorize(inner: &Inner, q: &HashMap<String, String>, headers: &HeaderMap) -> Result<String, Response> {
    presented(q, headers)
        .filter(|t| inner.tokens.role_of(t).is_some())
        .ok_or_else(|| (StatusCode::UNAUTHORIZED, "a valid token is required (?token=…)\n").into_response())
}

#[derive(Serialize)]
struct Fleet {
    robots: Vec<RobotInfo>,
}

#[derive(Serialize)]
struct RobotInfo {
    name: String,
    online: bool,
    /// When `online` last changed (Unix seconds).
    since: f64,
    /// The newest of the robot's sequence numbers the station holds with every event before it.
    last_seq: u64,
    /// The newest sequence number the robot is known to have: `robot_seq - last_seq` events are being fetched.
    robot_seq: u64,
    /// Events held.
    held: usize,
    last_event_time: Option<f64>,
    machines: Vec<MachineInfo>,
}

async fn fleet(State(inner): State<Arc<Inner>>, Query(q): Params, headers: HeaderMap) -> Response {
    if let Err(r) = authorize(&inner, &q, &headers) {
        return r;
    }
    let robots = inner
        .robots()
        .iter()
        .map(|(name, r)| RobotInfo {
            name: name.clone(),
            online: r.online,
            since: r.since,
            last_seq: r.last_seq,
            robot_seq: r.robot_seq,
            held: r.held(),
            last_event_time: r.last_event_time,
            machines: r.machines.values().cloned().collect(),
        })
        .collect();
    axum::Json(Fleet { robots }).into_response()
}

fn unknown(robot: &str) -> Response {
    (StatusCode::NOT_FOUND, format!("no robot {robot:?} in this fleet\n")).into_response()
}

async fn events(
    State(inner): State<Arc<Inner>>,
    Path(robot): Path<String>,
    Query(q): Params,
    headers: HeaderMap,
) -> Response {
    if let Err(r) = authorize(&inner, &q, &headers) {
        return r;
    }
    let after = match q.get("after").map(|a| a.parse::<u64>()) {
        None => 0,
        Some(Ok(a)) => a,
        Some(Err(_)) => return (StatusCode::BAD_REQUEST, "after must be a sequence number\n").into_response(),
    };
    let Some(texts) = inner.robots().get(&robot).map(|r| r.events_after(after)) else { return unknown(&robot) };
    let mut body = String::with_capacity(texts.iter().map(|t| t.len() + 1).sum());
    for t in texts {
        body.push_str(&t);
        body.push('\n');
    }
    ([(header::CONTENT_TYPE, "application/x-ndjson")], body).into_response()
}

async fn snapshot(
    State(inner): State<Arc<Inner>>,
    Path(robot): Path<String>,
    Query(q): Params,
    headers: HeaderMap,
) -> Response {
    if let Err(r) = authorize(&inner, &q, &headers) {
        return r;
    }
    if !inner.robots().contains_key(&robot) {
        return unknown(&robot);
    }
    match inner.ask(&robot, "snapshot", "", None).await {
        Some(body) => ([(header::CONTENT_TYPE, "application/json")], body).into_response(),
        None => (StatusCode::GATEWAY_TIMEOUT, format!("robot {robot} did not answer in time\n")).into_response(),
    }
}

async fn command(
    State(inner): State<Arc<Inner>>,
    Path(robot): Path<String>,
    Query(q): Params,
    headers: HeaderMap,
    body: String,
) -> Response {
    let token = match authorize(&inner, &q, &headers) {
        Ok(t) => t,
        Err(r) => return r,
    };
    let command: serde_json::Value = match serde_json::from_str(&body) {
        Ok(v @ serde_json::Value::Object(_)) => v,
        _ => return (StatusCode::BAD_REQUEST, "the body must be one JSON command object\n").into_response(),
    };
    if !inner.robots().contains_key(&robot) {
        return unknown(&robot);
    }
    let reply = inner.command(&robot, Some(token), command).await;
    ([(header::CONTENT_TYPE, "application/json")], reply).into_response()
}

/// The fleet page: every robot, online since, its machines, modes and active states, the last event's
/// time, and how many events are still being fetched after a blackout.
async fn page() -> Response {
    ([(header::CONTENT_TYPE, "text/html; charset=utf-8")], include_str!("fleet.html")).into_response()
}
