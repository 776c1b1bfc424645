//! Engine overhead without Python: runs a bench workload folder (`chain`, `tree`) with a native behaviour
//! in place of every script (`outputs["y"] = inputs["x"] + 1`) and prints µs per state.
//!
//! `cargo run --release -p rafcon-engine --example native_chain -- /tmp/wl/chain-10000`

use rafcon_engine::{Engine, EngineConfig, GlobalVariableManager, NativeHost, ScriptOutcome, StartOptions};
use rafcon_model::Value;
use std::sync::Arc;

// The `rafcon` binary allocates with mimalloc; measure the same way.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let Some(dir) = std::env::args().nth(1) else {
        eprintln!("usage: native_chain WORKLOAD_DIR");
        std::process::exit(2);
    };
    let loaded = rafcon_format::load(std::path::Path::new(&dir));
    let Some(sm) = loaded.machine else {
        eprintln!("cannot load {dir}");
        std::process::exit(3);
    };
    let mut host = NativeHost::new();
    let add_one = |c: &mut rafcon_engine::ScriptCall<'_>| {
        let x = c.input("x").and_then(Value::as_i64).unwrap_or(0);
        c.set_output("y", Value::Int(x + 1));
        ScriptOutcome::Returned(Value::Int(0))
    };
    let mut names = Vec::new();
    sm.walk(false, &mut |_, s| {
        if s.script().is_some() {
            names.push(s.name.clone());
        }
    });
    let t_done = Arc::new(std::sync::Mutex::new(None::<std::time::Instant>));
    for n in names {
        host = match n.as_str() {
            // The `preempt` workload: one fast child, waiters, and a state measuring the latency.
            "fast" => {
                let t = t_done.clone();
                host.register(n, move |c: &mut rafcon_engine::ScriptCall<'_>| {
                    c.context.preemptive_wait(Some(std::time::Duration::from_millis(200)));
                    *t.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some(std::time::Instant::now());
                    ScriptOutcome::Returned(Value::Int(0))
                })
            }
            "measure" => {
                let t = t_done.clone();
                host.register(n, move |c: &mut rafcon_engine::ScriptCall<'_>| {
                    let done = t.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take();
                    let us = done.map_or(0.0, |d| d.elapsed().as_secs_f64() * 1e6);
                    c.set_output("latency_us", Value::Float(us));
                    ScriptOutcome::Returned(Value::Int(0))
                })
            }
            w if w.starts_with("waiter_") => host.register(n, |c: &mut rafcon_engine::ScriptCall<'_>| {
                c.context.preemptive_wait(None);
                ScriptOutcome::Returned(Value::Int(0))
            }),
            _ => host.register(n, add_one),
        };
    }
    let config =
        EngineConfig { in_memory_history: std::env::var_os("NO_HISTORY").is_none(), ..EngineConfig::default() };
    let rss = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmRSS")).map(String::from))
        .unwrap_or_default();
    println!("after load: {rss}");
    let engine = Engine::new(sm, Arc::new(host), Arc::new(GlobalVariableManager::new()), config);
    let runs: usize = std::env::var("RUNS").ok().and_then(|r| r.parse().ok()).unwrap_or(3);
    for _ in 0..runs {
        if let Err(e) = engine.start(StartOptions::default()) {
            eprintln!("{e}");
            std::process::exit(1);
        }
        let mut sub = engine.subscribe(engine.events().next_seq());
        let Some(r) = engine.join(None) else { std::process::exit(1) };
        if std::env::var_os("TIMELINE").is_some() {
            let mut t0 = None;
            for ev in sub.drain().unwrap_or_default() {
                let (what, name) = match &ev.kind {
                    rafcon_engine::EventKind::StateLeft { state, .. } => ("left", state.name.clone()),
                    rafcon_engine::EventKind::StateEntered { state, .. } => ("entered", state.name.clone()),
                    rafcon_engine::EventKind::StatusChanged { path, .. } => ("inactive", path.to_string()),
                    _ => continue,
                };
                let t = *t0.get_or_insert(ev.time);
                println!("{:>9.1} µs {what} {name}", (ev.time - t) * 1e6);
            }
        }
        let us = r.exec_time.as_secs_f64() * 1e6 / r.states_executed as f64;
        let rss = std::fs::read_to_string("/proc/self/status")
            .ok()
            .and_then(|s| s.lines().find(|l| l.starts_with("VmRSS")).map(String::from))
            .unwrap_or_default();
        println!(
            "{} {} states, {:.2} µs per state, outputs {:?}, {rss}",
            r.outcome.name, r.states_executed, us, r.outputs
        );
    }
}
