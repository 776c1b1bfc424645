//! Benchmark (not a test): event throughput and end-to-end latency, engine event → client, with 1, 10 and
//! 50 WebSocket clients on loopback: a 10,000-state chain as fast as it runs (a burst: throughput), and a
//! 200-state chain whose states take 5 ms each (a steady stream: latency).
//!
//!     cargo run --release -p rafcon-server --example events_bench

#[path = "../tests/common/chain.rs"]
mod chain;

use futures_util::{SinkExt, StreamExt};
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use tokio_tungstenite::tungstenite::Message;

const TOKEN: &str = "bench-token-0123456789";

fn now() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
}

/// Receives events until `run_finished`; returns (events, latencies in µs, first and last arrival).
async fn client(addr: std::net::SocketAddr) -> (usize, Vec<f64>, f64, f64) {
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws?token={TOKEN}")).await.expect("connect");
    ws.send(Message::Text(r#"{"id":1,"cmd":"hello","protocol":1,"last_seq":null}"#.into())).await.expect("hello");
    let (mut n, mut lat, mut first, mut last) = (0, Vec::new(), 0.0, 0.0);
    while let Some(Ok(Message::Text(t))) = ws.next().await {
        let arrived = now();
        if !t.as_str().starts_with("{\"type\":\"event\"") {
            continue;
        }
        let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap_or_default();
        let ev = &v["event"];
        if ev["kind"] == "run_started" {
            first = arrived;
        }
        if first == 0.0 {
            continue;
        }
        n += 1;
        last = arrived;
        if let Some(t) = ev["time"].as_f64() {
            lat.push((arrived - t) * 1e6);
        }
        if ev["kind"] == "run_finished" {
            break;
        }
    }
    (n, lat, first, last)
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v.get(((v.len() as f64 - 1.0) * p) as usize).copied().unwrap_or(0.0)
}

fn main() {
    println!("Burst: chain of 10,000 states without delay\n");
    scenario(10_000, Duration::ZERO);
    println!("\nSteady: chain of 200 states taking 5 ms each\n");
    scenario(200, Duration::from_millis(5));
}

fn scenario(states: usize, delay: Duration) {
    let dir = std::env::temp_dir().join(format!("rafcon-events-bench-{}-{states}", std::process::id()));
    let execution = chain::execution(delay);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .on_thread_start(rafcon_server::priority::lower_this_thread)
        .build()
        .expect("runtime");
    let dir2 = dir.clone();
    rt.block_on(async move {
        let running = chain::serve_chain(&dir2, states, TOKEN, execution).await;
        let addr = running.addr;
        println!("| clients | events per client | run exec_s | delivery s (first → last event, slowest client) | events/s delivered (all clients) | latency p50 µs | p99 µs | max µs |");
        println!("|---|---|---|---|---|---|---|---|");
        for n in [0usize, 1, 10, 50] {
            let clients: Vec<_> = (0..n).map(|_| tokio::spawn(client(addr))).collect();
            tokio::time::sleep(Duration::from_millis(300)).await;
            let exec_s = run_once(addr).await;
            let mut all = Vec::new();
            let (mut events, mut span) = (0usize, 0.0f64);
            for c in clients {
                let (e, lat, first, last) = c.await.expect("client");
                events = events.max(e);
                span = span.max(last - first);
                all.extend(lat);
            }
            if n == 0 {
                println!("| 0 | – | {exec_s:.3} | – | – | – | – | – |");
                continue;
            }
            let delivered = (events * n) as f64 / span.max(1e-9);
            let (p50, p99, max) = (pct(&mut all, 0.5), pct(&mut all, 0.99), pct(&mut all, 1.0));
            println!("| {n} | {events} | {exec_s:.3} | {span:.3} | {delivered:.0} | {p50:.0} | {p99:.0} | {max:.0} |");
        }
        running.shutdown().await;
    });
    let _ = std::fs::remove_dir_all(
        std::env::temp_dir().join(format!("rafcon-events-bench-{}-{states}", std::process::id())),
    );
}

/// Starts the chain over HTTP and waits for it to finish; its exec_s.
async fn run_once(addr: std::net::SocketAddr) -> f64 {
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws?token={TOKEN}")).await.expect("connect");
    ws.send(Message::Text(r#"{"id":1,"cmd":"hello","protocol":1,"last_seq":null}"#.into())).await.expect("hello");
    ws.send(Message::Text(r#"{"id":2,"cmd":"start","machine_id":"m1"}"#.into())).await.expect("start");
    while let Some(Ok(Message::Text(t))) = ws.next().await {
        if t.as_str().contains("\"kind\":\"run_finished\"") {
            let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap_or_default();
            return v["event"]["exec_s"].as_f64().unwrap_or(0.0);
        }
    }
    0.0
}
