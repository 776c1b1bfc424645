//! Bad links: a client that stops reading never slows the server and resynchronises when it reads again;
//! a client behind a slow link (2 s each way) that drops and reconnects resumes without a gap.

#![allow(clippy::unwrap_used)]

#[path = "common/chain.rs"]
mod chain;
mod common;

use common::*;
use serde_json::json;
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};

#[tokio::test]
async fn a_stalled_client_does_not_slow_publishing_and_resynchronises() {
    let s = server(vec![testdata("rafcon_saved/counting_loop")], vec![]).await;
    let mut stalled = Client::hello(s.addr, VIEWER, None).await;
    let mut lively = Client::hello(s.addr, VIEWER, None).await;
    // Far more than the ring holds, with payloads that fill the socket buffers.
    let payload = "x".repeat(400);
    let n = rafcon_server::hub::RING_CAPACITY + 20_000;
    // Publishing never waits for clients: the loop ends although the stalled client reads nothing.
    for i in 0..n {
        s.server.hub.publish(log_event(&format!("{i} {payload}")), |_| {});
    }
    // The lively client keeps up (or, at worst, resynchronises too); the stalled one resumes now.
    let seq = s.server.hub.seq();
    lively.wait_for(|c| c.last_seq >= seq).await;
    stalled.wait_for(|c| c.last_seq >= seq).await;
    assert!(stalled.other.iter().any(|m| m["type"] == "lagged"), "it was told it lagged");
    assert_eq!(stalled.snapshots.last().unwrap()["resync"], true);
    s.shutdown().await;
}

/// A TCP proxy that delays every chunk by `delay` in both directions; dropping the returned sender cuts
/// all connections.
async fn delay_proxy(
    target: std::net::SocketAddr,
    delay: Duration,
) -> (std::net::SocketAddr, tokio::sync::watch::Sender<bool>) {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (cut, cut_rx) = tokio::sync::watch::channel(false);
    tokio::spawn(async move {
        loop {
            let Ok((inbound, _)) = listener.accept().await else { return };
            let Ok(outbound) = tokio::net::TcpStream::connect(target).await else { return };
            let (ri, wi) = inbound.into_split();
            let (ro, wo) = outbound.into_split();
            for (mut r, mut w) in [
                (
                    Box::new(ri) as Box<dyn tokio::io::AsyncRead + Unpin + Send>,
                    Box::new(wo) as Box<dyn tokio::io::AsyncWrite + Unpin + Send>,
                ),
                (Box::new(ro), Box::new(wi)),
            ] {
                let mut cut_rx = cut_rx.clone();
                tokio::spawn(async move {
                    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<(Instant, Vec<u8>)>();
                    let writer = tokio::spawn(async move {
                        while let Some((at, chunk)) = rx.recv().await {
                            tokio::time::sleep_until((at + delay).into()).await;
                            if w.write_all(&chunk).await.is_err() {
                                return;
                            }
                        }
                    });
                    let mut buf = vec![0u8; 65536];
                    loop {
                        tokio::select! {
                            n = r.read(&mut buf) => match n {
                                Ok(0) | Err(_) => break,
                                Ok(n) => { let _ = tx.send((Instant::now(), buf[..n].to_vec())); }
                            },
                            _ = cut_rx.changed() => { writer.abort(); return; }
                        }
                    }
                    drop(tx);
                    let _ = writer.await;
                });
            }
        }
    });
    (addr, cut)
}

#[tokio::test]
async fn a_client_behind_a_two_second_link_reconnects_without_a_gap() {
    let s = server(vec![testdata("rafcon_saved/counting_loop")], vec![]).await;
    let (proxy, cut) = delay_proxy(s.addr, Duration::from_secs(2)).await;
    let mut far = Client::hello(proxy, VIEWER, None).await;
    let mut editor = Client::hello(s.addr, EDITOR, None).await;
    for i in 0..5 {
        editor.request(json!({"cmd": "edit", "machine_id": "m1", "edit": {"op": "set_name", "path": "LOOPRT/INITST", "name": format!("n{i}")}})).await;
    }
    far.wait_for(|c| c.events.len() >= 2).await;
    let seen = far.last_seq;
    // The link breaks; edits go on meanwhile.
    cut.send(true).unwrap();
    drop(far);
    for i in 5..10 {
        editor.request(json!({"cmd": "edit", "machine_id": "m1", "edit": {"op": "set_name", "path": "LOOPRT/INITST", "name": format!("n{i}")}})).await;
    }
    let (proxy2, _keep) = delay_proxy(s.addr, Duration::from_secs(2)).await;
    let mut back = Client::hello(proxy2, VIEWER, Some(seen)).await;
    back.last_seq = seen;
    let last = s.server.hub.seq();
    back.wait_for(|c| c.last_seq >= last).await;
    let names: Vec<String> = back.events.iter().map(|e| e["state"]["name"].as_str().unwrap().to_string()).collect();
    // Event 1 announced the machine; edit n{i} is event i + 2.
    let expected: Vec<String> = (seen as usize - 1..10).map(|i| format!("n{i}")).collect();
    assert_eq!(names, expected, "exactly the missed events, in order");
    s.shutdown().await;
}

#[tokio::test]
async fn a_client_that_drops_mid_run_and_reconnects_over_a_slow_link_misses_no_event() {
    let dir = tempfile::tempdir().unwrap();
    let s = chain::serve_chain(dir.path(), 300, EDITOR, chain::execution(Duration::from_millis(5))).await;
    let (proxy, cut) = delay_proxy(s.addr, Duration::from_secs(2)).await;
    let mut far = Client::hello(proxy, EDITOR, None).await;
    let mut driver = Client::hello(s.addr, EDITOR, None).await;
    assert_eq!(driver.request(json!({"cmd": "start", "machine_id": "m1"})).await["ok"], true);
    far.wait_for(|c| c.events.iter().filter(|e| e["kind"] == "state_left").count() >= 20).await;
    let seen = far.last_seq;
    let got_before: Vec<serde_json::Value> = far.events.clone();
    cut.send(true).unwrap();
    drop(far);
    tokio::time::sleep(Duration::from_millis(300)).await;
    let (proxy2, _keep) = delay_proxy(s.addr, Duration::from_secs(2)).await;
    let mut back = Client::hello(proxy2, EDITOR, Some(seen)).await;
    back.last_seq = seen;
    back.wait_for(|c| c.events.last().is_some_and(|e| e["kind"] == "execution_mode" && e["mode"] == "FINISHED")).await;
    assert!(back.snapshots.is_empty(), "the missed events were replayed, no snapshot needed");
    // Before and after the break together: every state entered and left exactly once, in order.
    let all: Vec<&serde_json::Value> = got_before.iter().chain(back.events.iter()).collect();
    let left: Vec<&str> =
        all.iter().filter(|e| e["kind"] == "state_left").map(|e| e["path"].as_str().unwrap()).collect();
    assert_eq!(left.len(), 301, "300 states and the root");
    for (i, p) in left.iter().take(300).enumerate() {
        assert_eq!(*p, format!("CHAINR/S{i:05}"), "state {i}");
    }
    s.shutdown().await;
}
