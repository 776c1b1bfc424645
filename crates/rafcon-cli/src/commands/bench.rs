//! `rafcon bench SM_DIR`: the benchmark runner of `../shared/bench` (README section 5): loads (and saves,
//! and runs) one workload and prints one JSON line, so that runs compare side by side with RAFCON's.

use crate::execution::{python_engine, python_json};
use rafcon_engine::{EngineConfig, StartOptions};
use rafcon_format::Loader;
use rafcon_model::{StateMachine, StatePath};
use serde_json::{Value as J, json};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct Args {
    /// The workload folder (made by gen_workloads.py).
    pub dir: PathBuf,
    /// Only load (and save): do not execute.
    #[arg(long)]
    pub no_exec: bool,
    /// Also save to a fresh temporary folder and time it.
    #[arg(long)]
    pub save: bool,
    /// Give up after this many seconds (status "timeout").
    #[arg(long, default_value_t = 300.0)]
    pub timeout: f64,
    /// Give up when the resident memory exceeds this (status "memory_limit").
    #[arg(long, default_value_t = 8192)]
    pub max_rss_mib: u64,
}

/// A field of `/proc/self/status` in KiB (Linux).
pub fn proc_status_kib(field: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(field))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// User + system CPU seconds of the whole process (Linux).
pub fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else { return 0.0 };
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let Some(rest) = s.rsplit(')').next() else { return 0.0 };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn manifest(dir: &Path) -> J {
    std::fs::read_to_string(dir.join("bench_manifest.json"))
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok())
        .unwrap_or(J::Null)
}

/// The JSON line's fields that do not depend on what happened.
pub fn base_line(dir: &Path) -> serde_json::Map<String, J> {
    let m = manifest(dir);
    let name = m
        .get("name")
        .and_then(J::as_str)
        .map(String::from)
        .unwrap_or_else(|| dir.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default());
    let mut line = serde_json::Map::new();
    line.insert("engine".into(), json!("rafcon-rs"));
    line.insert("engine_version".into(), json!(env!("CARGO_PKG_VERSION")));
    line.insert("workload".into(), json!(name));
    // The manifest calls the workload kind `workload`.
    line.insert("kind".into(), m.get("workload").cloned().unwrap_or(J::Null));
    for k in ["params", "states_total", "states_expected_executed", "expected_output"] {
        line.insert(k.into(), m.get(k).cloned().unwrap_or(J::Null));
    }
    for k in
        ["states_executed", "save_s", "exec_s", "us_per_state", "outcome", "output", "correct", "error", "exec_cpu_s"]
    {
        line.insert(k.into(), J::Null);
    }
    line.insert("import_s".into(), json!(0.0));
    line.insert("log".into(), json!("default"));
    line
}

/// Ends the process with a status line if the run takes too long or grows too big.
pub fn watchdog(dir: &Path, timeout: f64, max_rss_mib: u64) {
    let dir = dir.to_path_buf();
    let started = Instant::now();
    std::thread::spawn(move || {
        loop {
            std::thread::sleep(Duration::from_millis(50));
            let status = if started.elapsed().as_secs_f64() > timeout {
                Some(("timeout", format!("gave up after {timeout} s")))
            } else if proc_status_kib("VmRSS:").unwrap_or(0) > max_rss_mib * 1024 {
                Some(("memory_limit", format!("resident memory above {max_rss_mib} MiB")))
            } else {
                None
            };
            if let Some((status, error)) = status {
                let mut line = base_line(&dir);
                line.insert("status".into(), json!(status));
                line.insert("error".into(), json!(error));
                line.insert("peak_rss_kib".into(), json!(proc_status_kib("VmHWM:")));
                crate::output::println(&format!("{}", J::Object(line)));
                std::process::exit(1);
            }
        }
    });
}

/// RAFCON's check of a run against the manifest (`run_rafcon.py`'s `check`).
fn check(manifest: &J, outcome: &str, output: &J, executed: u64) -> J {
    let Some(kind) = manifest.get("check").and_then(J::as_str) else { return J::Null };
    if outcome != manifest.get("expected_outcome").and_then(J::as_str).unwrap_or("success") {
        return json!(false);
    }
    if let Some(n) = manifest.get("states_expected_executed").and_then(J::as_u64)
        && n != executed
    {
        return json!(false);
    }
    json!(match kind {
        "equals" => manifest
            .get("expected_output")
            .is_some_and(|e| e == output || e.as_f64().is_some() && e.as_f64() == output.as_f64()),
        "positive" => output.as_f64().is_some_and(|v| v > 0.0),
        _ => true,
    })
}

/// Runs the machine with the Python host, events and in-memory history on (RAFCON's defaults), and
/// fills in the execution fields of the line.
fn execute(
    sm: StateMachine,
    folders: HashMap<StatePath, PathBuf>,
    dir: &Path,
    line: &mut serde_json::Map<String, J>,
) -> Result<(), String> {
    let port = manifest(dir)
        .get("output_port")
        .and_then(J::as_str)
        .map(String::from)
        .or_else(|| sm.root.output_data_ports.values().next().map(|p| p.name.clone()));
    // Interpreter start-up is RAFCON's import time, not execution.
    crate::release_freed_memory();
    let t = Instant::now();
    let engine = python_engine(sm, folders, EngineConfig::default())?;
    line.insert("import_s".into(), json!(t.elapsed().as_secs_f64()));
    // Resident memory when the run starts (the machine loaded, Python started): what the run adds is
    // peak_rss_kib minus this.
    line.insert("rss_before_exec_kib".into(), json!(proc_status_kib("VmRSS:")));
    let cpu0 = cpu_seconds();
    engine.start(StartOptions::default()).map_err(|e| e.to_string())?;
    let result = engine.join(None).ok_or("the run ended without a result")?;
    line.insert("exec_cpu_s".into(), json!(cpu_seconds() - cpu0));
    let exec_s = result.exec_time.as_secs_f64();
    let n = result.states_executed;
    line.insert("exec_s".into(), json!(exec_s));
    line.insert("states_executed".into(), json!(n));
    line.insert("us_per_state".into(), if n > 0 { json!(exec_s / n as f64 * 1e6) } else { J::Null });
    line.insert("outcome".into(), json!(result.outcome.name));
    let output = port
        .and_then(|p| result.outputs.iter().find(|(n, _)| *n == p).map(|(_, v)| python_json(v)))
        .map(|v| match v {
            J::Array(_) | J::Object(_) => json!(v.to_string()),
            v => v,
        })
        .unwrap_or(J::Null);
    line.insert("correct".into(), check(&manifest(dir), &result.outcome.name, &output, n));
    line.insert("output".into(), output);
    // "After the run and engine shutdown": dropping the engine joins its idle branch threads.
    drop(engine);
    line.insert("threads_alive_after".into(), json!(proc_status_kib("Threads:")));
    Ok(())
}

pub fn run(args: Args) -> u8 {
    watchdog(&args.dir, args.timeout, args.max_rss_mib);
    let mut line = base_line(&args.dir);
    line.insert("base_rss_kib".into(), json!(proc_status_kib("VmHWM:")));
    let cpu0 = cpu_seconds();
    let t0 = Instant::now();
    let mut loaded = Loader::default().load(&args.dir);
    let mut folders = std::mem::take(&mut loaded.folders);
    let load_s = t0.elapsed().as_secs_f64();
    line.insert("load_s".into(), json!(load_s));
    line.insert("load_cpu_s".into(), json!(cpu_seconds() - cpu0));
    let mut status = "ok";
    let errors: Vec<String> =
        loaded.diagnostics.iter().filter(|d| d.is_error()).take(3).map(|d| d.message.clone()).collect();
    match &loaded.machine {
        Some(sm) if errors.is_empty() => {
            if args.save {
                let out = std::env::temp_dir().join(format!("rafcon-bench-save-{}", std::process::id()));
                let t = Instant::now();
                let r = rafcon_format::save(sm, &out);
                line.insert("save_s".into(), json!(t.elapsed().as_secs_f64()));
                let _ = std::fs::remove_dir_all(&out);
                if let Err(e) = r {
                    status = "error";
                    line.insert("error".into(), json!(e.to_string()));
                }
            }
            if !args.no_exec
                && let Err(e) = execute(sm.clone(), std::mem::take(&mut folders), &args.dir, &mut line)
            {
                status = "error";
                line.insert("error".into(), json!(e));
            }
        }
        _ => {
            status = "error";
            line.insert("error".into(), json!(format!("load failed: {}", errors.join("; "))));
        }
    }
    line.insert("status".into(), json!(status));
    line.insert("peak_rss_kib".into(), json!(proc_status_kib("VmHWM:")));
    crate::output::println(&format!("{}", J::Object(line)));
    if status == "ok" { 0 } else { 1 }
}
