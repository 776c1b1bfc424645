//! Load: 50 clients subscribed while a machine runs a chain of 10,000 states — every client receives
//! every event in order. How much the clients slow the run is printed, not asserted: speed is measured in
//! benchmarks (docs/benchmarks.md), and a timed assertion fails on a loaded machine.

#![allow(clippy::unwrap_used)]

#[path = "common/chain.rs"]
mod chain;
mod common;

use common::*;
use futures_util::{SinkExt, StreamExt};
use serde_json::json;
use std::sync::Arc;
use std::time::Duration;
use tokio_tungstenite::tungstenite::Message;

/// The `exec_s` of the next run, read from the `run_finished` event.
async fn timed_run(c: &mut Client) -> f64 {
    let r = c.request(json!({"cmd": "start", "machine_id": "m1"})).await;
    assert_eq!(r["ok"], true, "{r}");
    // Generous: the machine is shared, and this client parses every one of the 30,000 events.
    c.wait_for_within(Duration::from_secs(180), |c| c.events.last().is_some_and(|e| e["kind"] == "run_finished")).await;
    let fin = c.events.last().unwrap().clone();
    assert_eq!(fin["outputs"]["y"], 10_000);
    c.wait_for(|c| c.events.last().is_some_and(|e| e["kind"] == "execution_mode" && e["mode"] == "FINISHED")).await;
    fin["exec_s"].as_f64().unwrap()
}

/// A light listener: counts events and checks their order without parsing them.
async fn listen(
    addr: std::net::SocketAddr,
    until_seq: Arc<std::sync::atomic::AtomicU64>,
    ready: Arc<std::sync::atomic::AtomicUsize>,
) -> (u64, u64, usize) {
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws?token={EDITOR}")).await.unwrap();
    ws.send(Message::Text(r#"{"id":1,"cmd":"hello","protocol":1,"last_seq":null}"#.into())).await.unwrap();
    let (mut first, mut last, mut count) = (0u64, 0u64, 0usize);
    while let Some(Ok(Message::Text(t))) = ws.next().await {
        let t = t.as_str();
        if let Some(rest) = t.strip_prefix("{\"type\":\"event\",\"seq\":") {
            let seq: u64 = rest[..rest.find(',').unwrap()].parse().unwrap();
            assert!(last == 0 || seq == last + 1, "event {seq} after {last}: in order, no gaps");
            if first == 0 {
                first = seq;
            }
            last = seq;
            count += 1;
            let target = until_seq.load(std::sync::atomic::Ordering::Acquire);
            if target != 0 && seq >= target {
                break;
            }
        } else if t.contains("\"type\":\"snapshot\"") {
            let v: serde_json::Value = serde_json::from_str(t).unwrap();
            last = v["seq"].as_u64().unwrap();
            ready.fetch_add(1, std::sync::atomic::Ordering::AcqRel);
        }
    }
    (first, last, count)
}

#[test]
fn fifty_clients_see_every_event_of_a_10000_state_run_in_order() {
    let execution = chain::execution(Duration::ZERO);
    // The server and the clients run at the server's lower priority, like `rafcon serve`'s runtime.
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .on_thread_start(rafcon_server::priority::lower_this_thread)
        .build()
        .unwrap();
    rt.block_on(fifty_clients(execution));
}

async fn fifty_clients(execution: rafcon_server::engine_exec::EngineExecution) {
    let dir = tempfile::tempdir().unwrap();
    let s = chain::serve_chain(dir.path(), 10_000, EDITOR, execution).await;
    let mut driver = Client::hello(s.addr, EDITOR, None).await;
    // Without listeners (the driver only), twice: the faster counts.
    let t0 = std::time::Instant::now();
    let alone = timed_run(&mut driver).await.min(timed_run(&mut driver).await);
    eprintln!("alone {alone:.3} s (phase {:?})", t0.elapsed());
    let until = Arc::new(std::sync::atomic::AtomicU64::new(0));
    let ready = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let mut listeners = Vec::new();
    for _ in 0..50 {
        listeners.push(tokio::spawn(listen(s.addr, until.clone(), ready.clone())));
    }
    // Every listener has its snapshot before the run starts (on a loaded machine connecting 50 takes a while).
    let waiting = std::time::Instant::now();
    while ready.load(std::sync::atomic::Ordering::Acquire) < 50 {
        // Only a guard against a hang: on a loaded machine parsing 50 snapshots of 10,000 states takes long.
        assert!(waiting.elapsed() < Duration::from_secs(600), "50 listeners did not connect within 10 minutes");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let from = s.server.hub.seq();
    let t1 = std::time::Instant::now();
    let with = timed_run(&mut driver).await;
    let to = s.server.hub.seq();
    eprintln!("with {with:.3} s (phase {:?}), {} events", t1.elapsed(), to - from);
    until.store(to, std::sync::atomic::Ordering::Release);
    // Wake listeners that already saw `to` by a last event.
    s.server.hub.publish(log_event("end of test"), |_| {});
    let t2 = std::time::Instant::now();
    for l in listeners {
        let (first, last, count) = tokio::time::timeout(Duration::from_secs(600), l).await.unwrap().unwrap();
        assert!(first <= from + 1 && last >= to, "listener saw {first}..{last}, the run was {from}..{to}");
        assert!(count as u64 >= to - from, "every event of the run arrived ({count} of {})", to - from);
    }
    eprintln!(
        "listeners done after {:?}; the run took {with:.3} s with 50 clients, {alone:.3} s without",
        t2.elapsed()
    );
    s.shutdown().await;
}
