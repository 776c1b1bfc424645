//! Helpers of the fleet's tests: a patrolling machine, stations and robots as `rafcon` processes, a small
//! HTTP client for the station's API, waiting for a condition.
#![allow(clippy::unwrap_used, dead_code)]

pub mod proxy;

use rafcon_model::builder::Builder;
use rafcon_model::{StateType, Value};
use serde_json::Value as J;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// An editor token the stations and the robots share.
pub const TOKEN: &str = "fleet-test-editor-token-0001";

/// The machine `patrol`: `Tick` sleeps `period` seconds, logs and counts, `ticks` times, then the run ends.
pub fn patrol(dir: &Path, ticks: i64, period: f64) -> PathBuf {
    let mut b = Builder::new(StateType::Hierarchy, "patrol");
    let root = b.root();
    let n = b.scoped_variable(&root, "n", "int", Value::Int(0)).unwrap();
    let count = b.output(&root, "count", "int", Value::Int(0)).unwrap();
    let t = b.state(&root, StateType::Execution, "Tick").unwrap();
    let t_in = b.input(&t, "n", "int", Value::Int(0)).unwrap();
    let t_out = b.output(&t, "n", "int", Value::Int(0)).unwrap();
    b.rename_outcome(&t, "success", "done").unwrap();
    b.outcome(&t, "again").unwrap();
    b.script(
        &t,
        &format!(
            "import time\n\ndef execute(self, inputs, outputs, gvm):\n    time.sleep({period})\n    \
             n = inputs['n'] + 1\n    self.logger.info('tick %d' % n)\n    outputs['n'] = n\n    \
             return 'done' if n >= {ticks} else 'again'\n"
        ),
    )
    .unwrap();
    b.start(&root, &t).unwrap();
    b.transition(&t, "again", &t).unwrap();
    b.exit(&t, "done", "success").unwrap();
    b.data_flow(&root, n, &t, t_in).unwrap();
    b.data_flow(&t, t_out, &root, n).unwrap();
    b.data_flow(&t, t_out, &root, count).unwrap();
    let path = dir.join(format!("patrol_{ticks}"));
    rafcon_format::save(&b.finish(), &path).unwrap();
    path
}

/// A free TCP port on loopback (free when asked).
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// A `rafcon` process, killed when dropped; its stderr goes to a file.
pub struct Proc {
    pub child: Child,
    /// The HTTP address it printed.
    pub http: SocketAddr,
    pub stderr: PathBuf,
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Proc {
    pub fn log(&self) -> String {
        std::fs::read_to_string(&self.stderr).unwrap_or_default()
    }
}

fn spawn(mut cmd: Command, prefix: &str, stderr: PathBuf) -> Proc {
    let err = std::fs::File::create(&stderr).unwrap();
    cmd.stdout(Stdio::piped()).stderr(err).stdin(Stdio::null());
    let mut child = cmd.spawn().unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
    let url = first
        .trim()
        .strip_prefix(prefix)
        .unwrap_or_else(|| panic!("{first:?}; stderr: {}", std::fs::read_to_string(&stderr).unwrap_or_default()));
    let host = url.strip_prefix("http://").unwrap().split('/').next().unwrap();
    Proc { child, http: host.parse().unwrap(), stderr }
}

fn rafcon() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rafcon"));
    c.env("TMPDIR", env!("CARGO_TARGET_TMPDIR"));
    c.env("HOME", std::env::temp_dir().join("rafcon-fleet-test-home"));
    c
}

/// `rafcon station` listening for Zenoh on `zenoh_port`, with more arguments.
pub fn station(tmp: &Path, name: &str, zenoh_port: u16, extra: &[&str]) -> Proc {
    let mut c = rafcon();
    c.args(["station", "--bind", "127.0.0.1:0", "--token", TOKEN]);
    c.args(["--fleet-listen", &format!("tcp/127.0.0.1:{zenoh_port}")]);
    c.args(extra);
    spawn(c, "rafcon station: listening on ", tmp.join(format!("{name}.stderr")))
}

/// `rafcon serve MACHINE --robot NAME --fleet-connect tcp/127.0.0.1:PORT` with more arguments.
pub fn robot(tmp: &Path, name: &str, machine: &Path, connect: SocketAddr, extra: &[&str]) -> Proc {
    let mut c = rafcon();
    c.arg("serve").arg(machine);
    c.args(["--bind", "127.0.0.1:0", "--token", TOKEN, "--robot", name]);
    c.args(["--fleet-connect", &format!("tcp/{connect}")]);
    c.args(extra);
    spawn(c, "rafcon serve: listening on ", tmp.join(format!("{name}.stderr")))
}

/// One HTTP/1.1 request; the status and the body.
pub fn http(addr: SocketAddr, method: &str, path: &str, token: Option<&str>, body: &str) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
    let auth = token.map(|t| format!("Authorization: Bearer {t}\r\n")).unwrap_or_default();
    let req = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\n{auth}Content-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    s.write_all(req.as_bytes()).unwrap();
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).unwrap();
    let text = String::from_utf8_lossy(&raw).to_string();
    let (head, rest) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
    let status = head.split(' ').nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    let body =
        if head.to_ascii_lowercase().contains("transfer-encoding: chunked") { dechunk(rest) } else { rest.to_string() };
    (status, body)
}

fn dechunk(mut s: &str) -> String {
    let mut out = String::new();
    while let Some((size, rest)) = s.split_once("\r\n") {
        let n = usize::from_str_radix(size.trim(), 16).unwrap_or(0);
        if n == 0 || rest.len() < n {
            break;
        }
        out.push_str(&rest[..n]);
        s = rest[n..].trim_start_matches("\r\n");
    }
    out
}

/// `GET /api/fleet`.
pub fn fleet(station: &Proc) -> J {
    let (status, body) = http(station.http, "GET", "/api/fleet", Some(TOKEN), "");
    assert_eq!(status, 200, "{body}");
    serde_json::from_str(&body).unwrap()
}

pub fn robot_info(station: &Proc, name: &str) -> Option<J> {
    fleet(station)["robots"].as_array().unwrap().iter().find(|r| r["name"] == name).cloned()
}

/// The events a station holds for a robot, as parsed messages.
pub fn events(station: &Proc, robot: &str, after: u64) -> Vec<J> {
    let (status, body) =
        http(station.http, "GET", &format!("/api/fleet/{robot}/events?after={after}"), Some(TOKEN), "");
    assert_eq!(status, 200, "{body}");
    body.lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

/// A command through the station; the robot's reply.
pub fn command(station: &Proc, robot: &str, token: Option<&str>, cmd: J) -> (u16, J) {
    let (status, body) = http(station.http, "POST", &format!("/api/fleet/{robot}/command"), token, &cmd.to_string());
    (status, serde_json::from_str(&body).unwrap_or(J::String(body)))
}

/// The newest sequence number of a robot's own server (its `ping`, over its own HTTP).
pub fn robot_seq(robot: &Proc) -> u64 {
    let (_, body) = http(robot.http, "POST", "/api/command", Some(TOKEN), r#"{"cmd": "ping"}"#);
    let v: J = serde_json::from_str(&body).unwrap();
    v["result"]["seq"].as_u64().unwrap()
}

/// Waits until `f` holds (panics after `limit`, with `what`).
pub fn wait_until(what: &str, limit: Duration, mut f: impl FnMut() -> bool) {
    let start = Instant::now();
    while !f() {
        assert!(start.elapsed() < limit, "gave up waiting: {what}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// The kinds of a list of event messages.
pub fn kinds(events: &[J]) -> Vec<&str> {
    events.iter().map(|e| e["event"]["kind"].as_str().unwrap_or("?")).collect()
}

/// Checks that the events are exactly those numbered 1..=last, once each and in order.
pub fn assert_complete(events: &[J], last: u64, who: &str) {
    let seqs: Vec<u64> = events.iter().map(|e| e["seq"].as_u64().unwrap()).collect();
    let expected: Vec<u64> = (1..=last).collect();
    if seqs != expected {
        let missing: Vec<u64> = expected.iter().filter(|s| !seqs.contains(s)).copied().take(20).collect();
        panic!("{who}: {} events, expected 1..={last}; first missing {missing:?}", seqs.len());
    }
}
