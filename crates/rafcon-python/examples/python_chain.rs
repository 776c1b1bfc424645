//! Runs a bench workload folder several times in one process with the Python host and prints µs per
//! state (the first run includes compiling the scripts): for profiling the script host.
//!
//! `RUNS=20 cargo run --release -p rafcon-python --example python_chain -- /tmp/wl/chain-10000`

use rafcon_engine::{Engine, EngineConfig, StartOptions};
use rafcon_python::{PythonHost, shared_gvm};

// The `rafcon` binary allocates with mimalloc; measure the same way.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

unsafe extern "C" {
    fn mi_collect(force: bool);
}

fn rss() -> String {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmRSS")).map(String::from))
        .unwrap_or_default()
}

fn main() {
    let Some(dir) = std::env::args().nth(1) else {
        eprintln!("usage: python_chain WORKLOAD_DIR");
        std::process::exit(2);
    };
    let loaded = rafcon_format::load(std::path::Path::new(&dir));
    let Some(sm) = loaded.machine else {
        eprintln!("cannot load {dir}");
        std::process::exit(3);
    };
    // SAFETY: mimalloc's collect has no preconditions.
    unsafe { mi_collect(true) };
    println!("after load: {}", rss());
    let host = match PythonHost::shared() {
        Ok(h) => h,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(3);
        }
    };
    let config =
        EngineConfig { in_memory_history: std::env::var_os("NO_HISTORY").is_none(), ..EngineConfig::default() };
    let engine = Engine::new(sm, host, shared_gvm(), config);
    engine.set_state_folders(loaded.folders);
    engine.prepare_scripts();
    let runs: usize = std::env::var("RUNS").ok().and_then(|r| r.parse().ok()).unwrap_or(3);
    for _ in 0..runs {
        if let Err(e) = engine.start(StartOptions::default()) {
            eprintln!("{e}");
            std::process::exit(1);
        }
        let mut sub = engine.subscribe(engine.events().next_seq());
        let Some(r) = engine.join(None) else { std::process::exit(1) };
        if std::env::var_os("TIMELINE").is_some() {
            // When each state left, relative to the first state that left.
            let evs = sub.drain().unwrap_or_default();
            let mut t0 = None;
            for ev in &evs {
                if let rafcon_engine::EventKind::StateLeft { state, .. }
                | rafcon_engine::EventKind::StateEntered { state, .. } = &ev.kind
                {
                    let t = *t0.get_or_insert(ev.time);
                    let what =
                        if matches!(ev.kind, rafcon_engine::EventKind::StateLeft { .. }) { "left" } else { "entered" };
                    println!("{:>9.1} µs {what} {}", (ev.time - t) * 1e6, state.name);
                }
            }
        }
        let us = r.exec_time.as_secs_f64() * 1e6 / r.states_executed as f64;
        let rss = std::fs::read_to_string("/proc/self/status")
            .ok()
            .and_then(|s| s.lines().find(|l| l.starts_with("VmRSS")).map(String::from))
            .unwrap_or_default();
        println!("{} {} states, {:.2} µs per state, {rss}", r.outcome.name, r.states_executed, us);
    }
}
