//! The example ground-station client (examples/clients/monitor.py) against a real `rafcon serve`: it
//! connects, starts the machine and prints the live state changes to the end of the run. The client runs
//! with `$RAFCON_TEST_PYTHON` (scripts/test.sh: its virtual environment with `websockets`), else `python3`.

#![allow(clippy::unwrap_used)]

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Kills the server when the test ends, however it ends.
struct Server(std::process::Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn the_example_client_starts_a_machine_and_prints_its_states_live() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rafcon"))
        .args(["serve", "--bind", "127.0.0.1:0"])
        .arg(root().join("examples/bottles"))
        .env("HOME", std::env::temp_dir().join("rafcon-client-test-home"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
    let _server = Server(child);
    let url = first.trim().strip_prefix("rafcon serve: listening on ").expect(&first).to_string();
    let python = std::env::var_os("RAFCON_TEST_PYTHON").unwrap_or_else(|| "python3".into());
    let out = Command::new(python)
        .arg(root().join("examples/clients/monitor.py"))
        .args([url.as_str(), "--start", "--exit-when-finished"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("== m1: bottles of lemonade"), "{text}");
    assert!(text.contains("→ BOTTLE/"), "{text}");
    assert!(text.contains("Sing a verse"), "{text}");
    assert!(text.contains("== run finished: success  outputs={\"verses\": 5}"), "{text}");
}
