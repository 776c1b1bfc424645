//! One WebSocket client: `hello`, then a snapshot or the missed events, then live events interleaved with
//! the replies to its commands. A bad message gets an error reply; a slow client falls behind in the hub's
//! ring, is told it lagged and gets a fresh snapshot.

use crate::Server;
use crate::auth::{Grant, SCRIPT_USER};
use crate::commands::{self, Caller};
use crate::hub::Since;
use crate::hub::to_text;
use crate::protocol::{CmdResult, Command, CommandError, CommandName, ErrorCode, Reply, ServerMessage, Welcome};
use axum::extract::ws::{Message, Utf8Bytes, WebSocket};
use futures_util::{SinkExt, StreamExt};
use serde_json::Value as J;
use std::sync::Arc;
use std::time::Duration;

/// Larger commands are answered with `too_large` (the connection stays open).
pub const MAX_COMMAND_BYTES: usize = 16 * 1024 * 1024;
/// The protocol version of docs/protocol.md.
pub const PROTOCOL: u64 = 1;

fn reply(id: &J, result: CmdResult) -> Utf8Bytes {
    Utf8Bytes::from(to_text(&ServerMessage::Reply(Reply::new(id.clone(), result))))
}

/// Parses one client message: the JSON object and its `id`, or an error reply.
fn parse(text: &str) -> Result<(J, J), Utf8Bytes> {
    if text.len() > MAX_COMMAND_BYTES {
        return Err(reply(
            &J::Null,
            Err(CommandError::new(ErrorCode::TooLarge, format!("commands may have at most {MAX_COMMAND_BYTES} bytes"))),
        ));
    }
    let v: J =
        serde_json::from_str(text).map_err(|e| reply(&J::Null, Err(CommandError::bad(format!("not JSON: {e}")))))?;
    if !v.is_object() {
        return Err(reply(&J::Null, Err(CommandError::bad("a command must be a JSON object"))));
    }
    let id = v.get("id").cloned().unwrap_or(J::Null);
    if !(id.is_null() || id.is_number() || id.is_string()) {
        return Err(reply(&J::Null, Err(CommandError::bad("`id` must be a number or a string"))));
    }
    Ok((v, id))
}

fn is_hello(msg: &J) -> bool {
    Command::name_of(msg).is_ok_and(|n| n == CommandName::Hello)
}

type Tx = futures_util::stream::SplitSink<WebSocket, Message>;

/// Sends every event after `cursor` (or, if they are gone, `lagged` and a snapshot); returns the new cursor.
async fn catch_up(server: &Server, tx: &mut Tx, cursor: u64, user: &str) -> Result<u64, axum::Error> {
    match server.hub.since(cursor) {
        Since::Events(events) => {
            let n = events.len() as u64;
            for e in events {
                tx.feed(Message::Text(e)).await?;
            }
            tx.flush().await?;
            Ok(cursor + n)
        }
        // A cursor is never ahead of the hub; treated as lagging if it were.
        Since::Lagged | Since::Ahead => {
            let lagged = to_text(&ServerMessage::Lagged { seq: cursor });
            tx.feed(Message::Text(Utf8Bytes::from(lagged))).await?;
            let (seq, snap) = server.hub.snapshot_with_seq(true, user);
            tx.send(Message::Text(snap)).await?;
            Ok(seq)
        }
    }
}

pub async fn run(server: Arc<Server>, grant: Grant, socket: WebSocket) {
    let role = grant.role;
    let (mut tx, mut rx) = socket.split();
    // Until hello, commands are refused; after 30 s without hello the connection is closed.
    let hello = tokio::time::timeout(Duration::from_secs(30), async {
        while let Some(Ok(msg)) = rx.next().await {
            let text = match msg {
                Message::Text(t) => t,
                Message::Close(_) => return None,
                Message::Binary(_) => {
                    let r = reply(&J::Null, Err(CommandError::bad("binary messages are not part of the protocol")));
                    if tx.send(Message::Text(r)).await.is_err() {
                        return None;
                    }
                    continue;
                }
                _ => continue,
            };
            match parse(text.as_str()) {
                Err(r) => {
                    if tx.send(Message::Text(r)).await.is_err() {
                        return None;
                    }
                }
                Ok((v, id)) if is_hello(&v) => return Some((v, id)),
                Ok((_, id)) => {
                    let r =
                        reply(&id, Err(CommandError::new(ErrorCode::HelloFirst, "the first command must be hello")));
                    if tx.send(Message::Text(r)).await.is_err() {
                        return None;
                    }
                }
            }
        }
        None
    })
    .await;
    let Ok(Some((hello, id))) = hello else { return };
    // Every field of hello is read leniently, so that it always parses.
    let Ok(Command::Hello { protocol, last_seq, client, instance }) = Command::from_message(hello) else { return };
    if let Some(p) = protocol
        && p != PROTOCOL
    {
        let r = reply(
            &id,
            Err(CommandError::new(
                ErrorCode::ProtocolMismatch,
                format!("this server speaks protocol {PROTOCOL}, not {p}"),
            )),
        );
        let _ = tx.send(Message::Text(r)).await;
        return;
    }
    // The session's user: the token's, else the name hello gives (never the running machine's "script").
    let name = grant.user.unwrap_or_else(|| {
        let client: String = client.as_deref().unwrap_or("client").chars().take(100).collect();
        if client == SCRIPT_USER { format!("{client} (client)") } else { client }
    });
    let caller = Caller { role, name };
    let session = format!("s{}", fastrand::u64(..));
    let r = reply(
        &id,
        Ok(Welcome {
            protocol: PROTOCOL,
            role: role.name().to_string(),
            server: concat!("rafcon-rs ", env!("CARGO_PKG_VERSION")).to_string(),
            session,
            instance: server.hub.instance().to_string(),
            user: caller.name.clone(),
        }
        .into()),
    );
    if tx.send(Message::Text(r)).await.is_err() {
        return;
    }
    let mut wake = server.hub.subscribe();
    // A client that saw another run of the server (its `instance`) resumes from a fresh snapshot.
    let same_server = instance.is_none_or(|i| i == server.hub.instance());
    let resume = last_seq.filter(|_| same_server).map(|s| (s, server.hub.since(s)));
    let mut cursor = match resume {
        Some((s, Since::Events(events))) => {
            let n = events.len() as u64;
            for e in events {
                if tx.feed(Message::Text(e)).await.is_err() {
                    return;
                }
            }
            s + n
        }
        _ => {
            // Resync whenever the client knew anything before: events it missed, or another server run.
            let (seq, snap) = server.hub.snapshot_with_seq(last_seq.is_some(), &caller.name);
            if tx.feed(Message::Text(snap)).await.is_err() {
                return;
            }
            seq
        }
    };
    if tx.flush().await.is_err() {
        return;
    }
    loop {
        tokio::select! {
            msg = rx.next() => {
                let text = match msg {
                    Some(Ok(Message::Text(t))) => t,
                    Some(Ok(Message::Binary(_))) => {
                        let r = reply(&J::Null, Err(CommandError::bad("binary messages are not part of the protocol")));
                        if tx.send(Message::Text(r)).await.is_err() { break; }
                        continue;
                    }
                    Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                    Some(Ok(_)) => continue,
                };
                let out = match parse(text.as_str()) {
                    Err(r) => r,
                    Ok((v, id)) if is_hello(&v) => {
                        reply(&id, Err(CommandError::bad("hello was already sent; reconnect to start over")))
                    }
                    Ok((v, id)) => reply(&id, commands::handle(&server, &caller, v).await),
                };
                // Events published by the command go out before its reply.
                match catch_up(&server, &mut tx, cursor, &caller.name).await {
                    Ok(c) => cursor = c,
                    Err(_) => break,
                }
                if tx.send(Message::Text(out)).await.is_err() { break; }
            }
            changed = wake.changed() => {
                if changed.is_err() { break; }
                match catch_up(&server, &mut tx, cursor, &caller.name).await {
                    Ok(c) => cursor = c,
                    Err(_) => break,
                }
            }
        }
    }
}
