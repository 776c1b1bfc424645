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
    for n in names {
        host = host.register(n, add_one);
    }
    let config =
        EngineConfig { in_memory_history: std::env::var_os("NO_HISTORY").is_none(), ..EngineConfig::default() };
    let engine = Engine::new(sm, Arc::new(host), Arc::new(GlobalVariableManager::new()), config);
    let runs: usize = std::env::var("RUNS").ok().and_then(|r| r.parse().ok()).unwrap_or(3);
    for _ in 0..runs {
        if let Err(e) = engine.start(StartOptions::default()) {
            eprintln!("{e}");
            std::process::exit(1);
        }
        let Some(r) = engine.join(None) else { std::process::exit(1) };
        let us = r.exec_time.as_secs_f64() * 1e6 / r.states_executed as f64;
        println!("{} {} states, {:.2} µs per state, outputs {:?}", r.outcome.name, r.states_executed, us, r.outputs);
    }
}
