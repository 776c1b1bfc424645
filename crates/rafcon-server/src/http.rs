//! HTTP routes: the WebSocket, a few JSON endpoints, and the embedded GUI for every other path.

use crate::Server;
use crate::auth::Grant;
use crate::commands::{self, Caller};
use crate::protocol::{Reply, ServerMessage};
use axum::Router;
use axum::extract::ws::WebSocketUpgrade;
use axum::extract::{Query, State};
use axum::http::{HeaderMap, StatusCode, Uri, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use std::collections::HashMap;
use std::sync::Arc;

#[derive(rust_embed::RustEmbed)]
#[folder = "../../gui/dist"]
#[allow_missing = true]
struct Gui;

pub fn router(server: Arc<Server>) -> Router {
    Router::new()
        .route("/ws", get(ws))
        .route(
            "/api/health",
            get(|| async { axum::Json(serde_json::json!({"ok": true, "protocol": crate::session::PROTOCOL})) }),
        )
        .route("/api/snapshot", get(snapshot))
        .route("/api/command", post(command))
        .route("/api/{*rest}", get(api_unknown).post(api_unknown))
        .fallback(gui)
        .with_state(server)
}

/// The token of a request: `?token=`, `Authorization: Bearer`, or a `token.<TOKEN>` WebSocket subprotocol.
fn presented_token(query: &HashMap<String, String>, headers: &HeaderMap) -> Option<String> {
    if let Some(t) = query.get("token") {
        return Some(t.clone());
    }
    if let Some(v) = headers.get(header::AUTHORIZATION).and_then(|v| v.to_str().ok())
        && let Some(t) = v.strip_prefix("Bearer ")
    {
        return Some(t.trim().to_string());
    }
    let protocols = headers.get(header::SEC_WEBSOCKET_PROTOCOL).and_then(|v| v.to_str().ok())?;
    protocols.split(',').map(str::trim).find_map(|p| p.strip_prefix("token.")).map(String::from)
}

fn authorize(server: &Server, query: &HashMap<String, String>, headers: &HeaderMap) -> Result<Grant, Response> {
    presented_token(query, headers)
        .and_then(|t| server.tokens.grant_of(&t))
        .ok_or_else(|| (StatusCode::UNAUTHORIZED, "a valid token is required (?token=…)\n").into_response())
}

async fn ws(
    State(server): State<Arc<Server>>,
    Query(q): Query<HashMap<String, String>>,
    headers: HeaderMap,
    upgrade: WebSocketUpgrade,
) -> Response {
    let grant = match authorize(&server, &q, &headers) {
        Ok(g) => g,
        Err(resp) => return resp,
    };
    // Messages above the protocol's limit get an error reply; ones above twice the limit close the
    // connection (the server buffers no more than that for one client).
    let upgrade = upgrade
        .max_message_size(crate::session::MAX_COMMAND_BYTES * 2)
        .max_frame_size(crate::session::MAX_COMMAND_BYTES * 2);
    let upgrade =
        if headers.get(header::SEC_WEBSOCKET_PROTOCOL).is_some() { upgrade.protocols(["rafcon.v1"]) } else { upgrade };
    upgrade.on_upgrade(move |socket| crate::session::run(server, grant, socket))
}

async fn snapshot(
    State(server): State<Arc<Server>>,
    Query(q): Query<HashMap<String, String>>,
    headers: HeaderMap,
) -> Response {
    let grant = match authorize(&server, &q, &headers) {
        Ok(g) => g,
        Err(resp) => return resp,
    };
    let user = grant.user.as_deref().unwrap_or("http");
    ([(header::CONTENT_TYPE, "application/json")], server.hub.snapshot(false, user).to_string()).into_response()
}

/// One command over plain HTTP (for scripts without a WebSocket library); the body is the command.
async fn command(
    State(server): State<Arc<Server>>,
    Query(q): Query<HashMap<String, String>>,
    headers: HeaderMap,
    body: String,
) -> Response {
    let grant = match authorize(&server, &q, &headers) {
        Ok(g) => g,
        Err(resp) => return resp,
    };
    let msg: serde_json::Value = match serde_json::from_str(&body) {
        Ok(v @ serde_json::Value::Object(_)) => v,
        _ => return (StatusCode::BAD_REQUEST, "the body must be one JSON command object\n").into_response(),
    };
    let id = msg.get("id").cloned().unwrap_or(serde_json::Value::Null);
    // A token without a user: all its HTTP commands are one user's, "http".
    let caller = Caller { role: grant.role, name: grant.user.unwrap_or_else(|| "http".into()) };
    let reply = Reply::new(id, commands::handle(&server, &caller, msg).await);
    axum::Json(ServerMessage::Reply(reply)).into_response()
}

async fn api_unknown(
    State(server): State<Arc<Server>>,
    Query(q): Query<HashMap<String, String>>,
    headers: HeaderMap,
) -> Response {
    if let Err(resp) = authorize(&server, &q, &headers) {
        return resp;
    }
    (StatusCode::NOT_FOUND, "no such API endpoint\n").into_response()
}

async fn gui(uri: Uri) -> Response {
    let path = uri.path().trim_start_matches('/');
    let path = if path.is_empty() { "index.html" } else { path };
    match Gui::get(path).or_else(|| if path.contains('.') { None } else { Gui::get("index.html") }) {
        Some(f) => ([(header::CONTENT_TYPE, f.metadata.mimetype().to_string())], f.data).into_response(),
        None if path == "index.html" => (
            StatusCode::OK,
            [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
            "<!doctype html><title>rafcon-rs</title><p>The GUI is not part of this build: run <code>npm ci &amp;&amp; npm run build</code> in <code>gui/</code> and rebuild. The protocol is served at <code>/ws</code>.</p>",
        )
            .into_response(),
        None => (StatusCode::NOT_FOUND, "not found\n").into_response(),
    }
}
