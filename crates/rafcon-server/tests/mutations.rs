//! Fuzzing for a bounded time: the files of real machines mutated (bytes, JSON values of the wrong type,
//! deep nesting, NUL characters, missing and extra files, links in and out) and loaded by the loader and
//! through the server; valid protocol commands mutated into hostile ones (wrong types, huge and deeply
//! nested values, paths with `..`, NUL, absolute paths and links) sent by many clients at once, one of
//! which never reads. Nothing may panic, every command is answered, no file outside is touched.
//!
//! `RAFCON_FUZZ_SECONDS` (default 4) bounds each half; CI runs
//! `RAFCON_FUZZ_SECONDS=20 cargo test -p rafcon-server --test mutations` (about 60 s on two busy cores). A failure prints its
//! seed; `RAFCON_FUZZ_SEED=N` repeats it.

#![allow(clippy::unwrap_used)]

mod common;

use common::*;
use serde_json::{Value as J, json};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

static PANICS: AtomicUsize = AtomicUsize::new(0);

/// Counts panics anywhere in the process (a panic in a server task would otherwise only drop a reply),
/// except a failed assertion of a test's own thread, so that one failing test does not fail the other.
fn count_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let name = std::thread::current().name().unwrap_or_default().to_string();
            if !name.contains("mutated_machines") && !name.contains("hostile_commands") {
                PANICS.fetch_add(1, Ordering::SeqCst);
            }
            default(info);
        }));
    });
}

fn budget() -> Duration {
    let secs = std::env::var("RAFCON_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(4.0);
    Duration::from_secs_f64(secs)
}

fn seed() -> u64 {
    std::env::var("RAFCON_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or_else(|| fastrand::u64(..))
}

fn corpus() -> Vec<PathBuf> {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut out = Vec::new();
    for dir in ["testdata/rafcon_saved", "examples"] {
        for e in std::fs::read_dir(repo.join(dir)).unwrap().flatten() {
            if e.path().join("statemachine.json").is_file() {
                out.push(e.path());
            }
        }
    }
    out.sort();
    out
}

fn files_below(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let Ok(ft) = e.file_type() else { continue };
        if ft.is_dir() {
            files_below(&e.path(), out);
        } else if ft.is_file() {
            out.push(e.path());
        }
    }
}

fn dirs_below(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        if e.file_type().is_ok_and(|t| t.is_dir()) {
            out.push(e.path());
            dirs_below(&e.path(), out);
        }
    }
}

/// A hostile JSON value.
fn nasty(rng: &mut fastrand::Rng) -> J {
    match rng.u32(0..14) {
        0 => J::Null,
        1 => json!(rng.bool()),
        2 => json!(i64::MAX - rng.i64(0..3)),
        3 => json!(-1e308 * rng.f64()),
        4 => json!("\u{0}nul\u{0}"),
        5 => json!("x".repeat(rng.usize(0..200_000))),
        6 => {
            let mut v = json!(1);
            // Below 100 levels: the test client reads messages with serde_json's limit of 128 levels.
            for _ in 0..rng.usize(1..100) {
                v = json!([v]);
            }
            v
        }
        7 => json!({"__jsonqualname__": "__builtin__.tuple", "items": [nasty(rng)]}),
        8 => json!({"__type__": "os.system"}),
        9 => json!("../../../../etc/passwd"),
        10 => json!("/proc/self/environ"),
        11 => json!([1, "a", null, {"k": []}]),
        12 => json!({"": {"": {"": rng.u8(..)}}}),
        _ => json!(rng.i64(-3..5)),
    }
}

/// Replaces a random node of `v` by a hostile value (or removes or adds a key).
fn mutate_json(v: &mut J, rng: &mut fastrand::Rng) {
    let descend = rng.u32(0..4) != 0;
    match v {
        J::Object(m) if descend && !m.is_empty() => {
            let k = m.keys().nth(rng.usize(..m.len())).unwrap().clone();
            return mutate_json(m.get_mut(&k).unwrap(), rng);
        }
        J::Array(a) if descend && !a.is_empty() => {
            let i = rng.usize(..a.len());
            return mutate_json(&mut a[i], rng);
        }
        _ => {}
    }
    match (rng.u32(0..3), &mut *v) {
        (0, J::Object(m)) if !m.is_empty() => {
            let k = m.keys().nth(rng.usize(..m.len())).unwrap().clone();
            m.remove(&k);
        }
        (1, J::Object(m)) => {
            m.insert(
                ["state_id", "name", "outcomes", "data_type", "from_state", "x"][rng.usize(..6)].into(),
                nasty(rng),
            );
        }
        _ => *v = nasty(rng),
    }
}

/// One mutation of the machine folder `m`; `outside` is a folder links may lead to.
fn mutate_machine(m: &Path, outside: &Path, rng: &mut fastrand::Rng) {
    let mut files = Vec::new();
    files_below(m, &mut files);
    let mut dirs = vec![m.to_path_buf()];
    dirs_below(m, &mut dirs);
    let file = files.get(rng.usize(..files.len().max(1))).cloned();
    let dir = dirs[rng.usize(..dirs.len())].clone();
    match rng.u32(0..10) {
        0..=2 => {
            if let Some(f) = file
                && let Ok(text) = std::fs::read_to_string(&f)
                && let Ok(mut v) = serde_json::from_str::<J>(&text)
            {
                mutate_json(&mut v, rng);
                std::fs::write(&f, v.to_string()).unwrap();
            }
        }
        3 => {
            if let Some(f) = file {
                let mut bytes = std::fs::read(&f).unwrap_or_default();
                for _ in 0..rng.usize(1..8) {
                    match rng.u32(0..3) {
                        0 if !bytes.is_empty() => {
                            let i = rng.usize(..bytes.len());
                            bytes[i] = rng.u8(..);
                        }
                        1 => {
                            let n = rng.usize(..=bytes.len());
                            bytes.truncate(n);
                        }
                        _ => {
                            let i = rng.usize(..=bytes.len());
                            bytes.insert(i, [b'{', b'"', 0, b'\\', 0xff][rng.usize(..5)]);
                        }
                    }
                }
                std::fs::write(&f, bytes).unwrap();
            }
        }
        4 => {
            if let Some(f) = file {
                let _ = std::fs::remove_file(f);
            }
        }
        5 => {
            // A link out, in place of a file or as a new state folder.
            let target = outside.join(["secret", "dir"][rng.usize(..2)]);
            let name = ["script.py", "core_data.json", "X_LINKED", "meta_data.json"][rng.usize(..4)];
            let _ = std::fs::remove_file(dir.join(name));
            let _ = std::os::unix::fs::symlink(target, dir.join(name));
        }
        6 => {
            // A link inside: to the machine's own root (a cycle) or to a sibling.
            let _ = std::os::unix::fs::symlink(m, dir.join("LOOP_LOOPED"));
        }
        7 => {
            let mut d = dir.join("deep_DEEP00");
            for i in 0..rng.usize(1..60) {
                d = d.join(format!("d_{i:06}"));
            }
            let _ = std::fs::create_dir_all(&d);
            let _ = std::fs::write(d.join("core_data.json"), "{}");
        }
        8 => {
            if let Some(f) = file {
                let _ = std::fs::remove_file(&f);
                let _ = std::fs::create_dir(&f);
            }
        }
        _ => {
            // Removed first: a link placed by an earlier mutation must not lead this write outside.
            let _ = std::fs::remove_file(dir.join("script.py"));
            let _ = std::fs::write(dir.join("script.py"), "def execute(self, inputs, outputs, gvm):\n    return 0\n");
        }
    }
}

fn snapshot_of(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files = Vec::new();
    files_below(dir, &mut files);
    files.sort();
    files.into_iter().map(|f| (f.clone(), std::fs::read(&f).unwrap())).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mutated_machines_load_or_are_refused_and_nothing_outside_is_touched() {
    count_panics();
    let seed = seed();
    eprintln!("mutated machines: seed {seed} (RAFCON_FUZZ_SEED={seed} repeats it)");
    let mut rng = fastrand::Rng::with_seed(seed);
    let tmp = tempfile::tempdir().unwrap();
    let base = std::fs::canonicalize(tmp.path()).unwrap();
    let ws = base.join("workspace");
    let outside = base.join("outside");
    std::fs::create_dir_all(&ws).unwrap();
    std::fs::create_dir_all(outside.join("dir")).unwrap();
    std::fs::write(outside.join("secret"), "SECRET").unwrap();
    std::fs::write(outside.join("dir/core_data.json"), "SECRET").unwrap();
    let untouched = snapshot_of(&outside);
    let corpus = corpus();
    let s = server(vec![], vec![ws.clone()]).await;
    let mut c = Client::hello(s.addr, EDITOR, None).await;
    let started = Instant::now();
    let mut machines = 0;
    let (mut opened, mut refused) = (0, 0);
    let mut last = Instant::now();
    while started.elapsed() < budget() {
        if last.elapsed() > Duration::from_secs(2) {
            eprintln!("mutated machines: machine {machines} took {:?}", last.elapsed());
        }
        last = Instant::now();
        machines += 1;
        let m = ws.join(format!("m{machines}"));
        copy_dir(&corpus[rng.usize(..corpus.len())], &m);
        for _ in 0..rng.usize(1..5) {
            mutate_machine(&m, &outside, &mut rng);
        }
        let loaded = tokio::task::spawn_blocking({
            let m = m.clone();
            move || rafcon_format::Loader::default().load(&m).diagnostics.len()
        })
        .await;
        assert!(loaded.is_ok(), "the loader never panics (seed {seed}, machine {})", m.display());
        let r = c.request(json!({"cmd": "open_machine", "path": m})).await;
        assert_eq!(r["type"], "reply", "seed {seed}");
        let _ = std::fs::remove_dir_all(&m);
        let Some(id) = r["result"]["machine_id"].as_str().map(String::from) else {
            refused += 1;
            assert!(!r.to_string().contains("SECRET"), "seed {seed}: {r}");
            continue;
        };
        opened += 1;
        let model = s.server.machines.get(&id).map(|e| e.lock().unwrap().snapshot());
        if let Some(sm) = model {
            let paths: Vec<String> = sm.root.children().map(|c| format!("{}/{}", sm.root.id, c.id)).collect();
            for p in paths.iter().take(3) {
                let r = c.request(json!({"cmd": "get_script", "machine_id": id, "path": p})).await;
                assert!(!r.to_string().contains("SECRET"), "seed {seed}: {r}");
            }
        }
        let target = ws.join(format!("saved{machines}"));
        let r = c.request(json!({"cmd": "save_machine_as", "machine_id": id, "path": target})).await;
        assert_eq!(r["type"], "reply", "seed {seed}");
        let r = c.request(json!({"cmd": "close_machine", "machine_id": id, "force": true})).await;
        assert_eq!(r["ok"], true, "seed {seed}: {r}");
        let _ = std::fs::remove_dir_all(&target);
    }
    eprintln!("mutated machines: {machines} ({opened} opened, {refused} refused)");
    let t = Instant::now();
    assert_eq!(snapshot_of(&outside), untouched, "nothing outside the allowed folders was written (seed {seed})");
    assert_eq!(PANICS.load(Ordering::SeqCst), 0, "no panic (seed {seed})");
    assert!(machines > 3);
    s.shutdown().await;
    drop(tmp);
    eprintln!("mutated machines: cleaned up in {:?}", t.elapsed());
}

/// A valid command of the protocol, then mutated: fields replaced by hostile values, removed or added.
fn hostile_command(rng: &mut fastrand::Rng, i: usize, link: &Path) -> String {
    let templates = [
        json!({"cmd": "ping"}),
        json!({"cmd": "get_script", "machine_id": "m1", "path": "LOOPRT/COUNTU"}),
        json!({"cmd": "edit", "machine_id": "m1", "edit": {"op": "set_name", "path": "LOOPRT/INITST", "name": "x"}}),
        json!({"cmd": "edit", "machine_id": "m1", "edit": {"op": "add_state", "parent": "LOOPRT", "state": {"id": "NEWSTA", "name": "n", "kind": {"type": "execution", "script": ""}}}}),
        json!({"cmd": "set_script", "machine_id": "m1", "path": "LOOPRT/COUNTU", "script": "def execute(s, i, o, g):\n    return 0\n"}),
        json!({"cmd": "open_machine", "path": "counting_loop"}),
        json!({"cmd": "save_machine_as", "machine_id": "m1", "path": "copy"}),
        json!({"cmd": "list_folder", "path": "."}),
        json!({"cmd": "get_library_content", "library_path": "x", "library_name": "y"}),
        json!({"cmd": "insert_library", "machine_id": "m1", "parent": "LOOPRT", "library_path": "a", "library_name": "b"}),
        json!({"cmd": "set_global_variable", "name": "g", "value": 1}),
        json!({"cmd": "get_history", "machine_id": "m1", "run_id": "r1"}),
        json!({"cmd": "new_machine", "name": "n", "state_type": "hierarchy"}),
        json!({"cmd": "undo", "machine_id": "m1"}),
        json!({"cmd": "hello", "protocol": 1}),
    ];
    let mut m = templates[rng.usize(..templates.len())].clone();
    let paths = [
        json!("../../../etc"),
        json!("/etc/passwd"),
        json!("/"),
        json!("counting_loop/../../.."),
        json!("a\u{0}b"),
        json!(link),
        json!(link.join("x")),
        json!("~root"),
        json!(""),
    ];
    for _ in 0..rng.usize(0..4) {
        let keys: Vec<String> = m.as_object().unwrap().keys().cloned().collect();
        if keys.is_empty() {
            break;
        }
        let k = keys[rng.usize(..keys.len())].clone();
        match rng.u32(0..5) {
            0 => {
                m.as_object_mut().unwrap().remove(&k);
            }
            1 => m[&k] = paths[rng.usize(..paths.len())].clone(),
            2 => {
                if let Some(e) = m.get_mut("edit") {
                    mutate_json(e, rng);
                }
            }
            _ => m[&k] = nasty(rng),
        }
    }
    m["id"] = if rng.u32(0..20) == 0 { nasty(rng) } else { json!(i) };
    let text = m.to_string();
    match rng.u32(0..30) {
        0 => String::from_utf8_lossy(&text.as_bytes()[..rng.usize(..text.len())]).into_owned(),
        1 => format!("[{text}]"),
        _ => text,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hostile_commands_from_many_clients_are_all_answered_and_the_server_stays_up() {
    count_panics();
    let seed = seed();
    eprintln!("hostile commands: seed {seed} (RAFCON_FUZZ_SEED={seed} repeats it)");
    let tmp = tempfile::tempdir().unwrap();
    let base = std::fs::canonicalize(tmp.path()).unwrap();
    let ws = base.join("workspace");
    let outside = base.join("outside");
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(outside.join("secret"), "SECRET").unwrap();
    let m = ws.join("counting_loop");
    copy_dir(&testdata("rafcon_saved/counting_loop"), &m);
    let link = ws.join("out");
    std::os::unix::fs::symlink(&outside, &link).unwrap();
    let untouched = snapshot_of(&outside);
    let s = server(vec![m], vec![ws.clone()]).await;
    // A client that says hello and then never reads while events pile up.
    let mut deaf = Client::connect(s.addr, VIEWER).await;
    deaf.send_text(&json!({"id": 0, "cmd": "hello", "protocol": 1}).to_string()).await;
    let mut tasks = Vec::new();
    for k in 0..12u64 {
        let (addr, link) = (s.addr, link.clone());
        tasks.push(tokio::spawn(async move {
            let mut rng = fastrand::Rng::with_seed(seed.wrapping_add(k));
            let token = [EDITOR, OPERATOR, VIEWER][k as usize % 3];
            let mut c = Client::hello(addr, token, None).await;
            let started = Instant::now();
            let mut sent = 0;
            while started.elapsed() < budget() {
                sent += 1;
                let text = hostile_command(&mut rng, sent, &link);
                c.send_text(&text).await;
                let reply = loop {
                    let v = c.recv().await.unwrap_or_else(|| panic!("seed {seed}: no answer to {text:.300}"));
                    if v["type"] == "reply" {
                        break v;
                    }
                };
                assert!(!reply.to_string().contains("SECRET"), "seed {seed}: {text:.300} → {reply}");
            }
            sent
        }));
    }
    let mut total = 0;
    for t in tasks {
        total += t.await.unwrap();
    }
    eprintln!("hostile commands: {total} answered");
    let mut fresh = Client::hello(s.addr, VIEWER, None).await;
    assert_eq!(fresh.request(json!({"cmd": "ping"})).await["ok"], true, "seed {seed}");
    assert_eq!(snapshot_of(&outside), untouched, "seed {seed}");
    assert_eq!(PANICS.load(Ordering::SeqCst), 0, "no panic (seed {seed})");
    drop(deaf);
    s.shutdown().await;
}
