//! The fleet over Zenoh with real processes on loopback (docs/fleet.md): `rafcon station`s and robots
//! (`rafcon serve --robot … --fleet-connect …`) each running a machine with Python scripts; links through
//! a fault-injecting proxy of our own ([`fleet_support::proxy`]).

#![allow(clippy::unwrap_used)]

mod fleet_support;

use fleet_support::*;
use serde_json::json;
use std::time::Duration;

const LONG: Duration = Duration::from_secs(120);

fn start(station: &Proc, robot: &str) -> serde_json::Value {
    let (status, reply) = command(station, robot, Some(TOKEN), json!({"id": 1, "cmd": "start", "machine_id": "m1"}));
    assert_eq!(status, 200, "{reply}");
    reply
}

/// Whether the station holds the robot's `run_finished` (false while it does not know the robot).
fn finished(station: &Proc, robot: &str) -> bool {
    robot_info(station, robot).is_some() && kinds(&events(station, robot, 0)).contains(&"run_finished")
}

#[test]
fn three_robots_are_listed_live_and_commands_reach_the_right_robot_only_with_a_valid_token() {
    let tmp = tempfile::tempdir().unwrap();
    // A viewer token both know, and an editor token only the station knows.
    let tokens = tmp.path().join("station-tokens");
    std::fs::write(&tokens, "viewer fleet-test-viewer-token-01\neditor only-the-station-knows-01\n").unwrap();
    let robot_tokens = tmp.path().join("robot-tokens");
    std::fs::write(&robot_tokens, "viewer fleet-test-viewer-token-01\n").unwrap();
    let port = free_port();
    let st = station(tmp.path(), "station", port, &["--token-file", tokens.to_str().unwrap()]);
    let link: std::net::SocketAddr = format!("127.0.0.1:{port}").parse().unwrap();
    let machine = patrol(tmp.path(), 20, 0.01);
    let extra = ["--token-file", robot_tokens.to_str().unwrap()];
    let robots: Vec<Proc> = ["r1", "r2", "r3"].iter().map(|r| robot(tmp.path(), r, &machine, link, &extra)).collect();

    wait_until("three robots online with their machine", LONG, || {
        let f = fleet(&st);
        let robots = f["robots"].as_array().unwrap();
        robots.len() == 3
            && robots.iter().all(|r| r["online"] == true && r["machines"][0]["name"] == "patrol")
            && robots.iter().all(|r| r["machines"][0]["mode"] == "STOPPED")
    });

    let (status, _) = command(&st, "r1", None, json!({"cmd": "start", "machine_id": "m1"}));
    assert_eq!(status, 401, "no token: the station refuses");
    let (_, reply) = command(&st, "r1", Some("only-the-station-knows-01"), json!({"cmd": "start", "machine_id": "m1"}));
    assert_eq!(reply["ok"], false, "{reply}");
    assert_eq!(reply["error"]["code"], "forbidden", "a token the robot does not know: {reply}");
    let (_, reply) =
        command(&st, "r3", Some("fleet-test-viewer-token-01"), json!({"cmd": "start", "machine_id": "m1"}));
    assert_eq!(reply["error"]["code"], "forbidden", "a viewer may not start: {reply}");
    assert!(reply["error"]["message"].as_str().unwrap().contains("operator"), "{reply}");

    let reply = start(&st, "r2");
    assert_eq!(reply["ok"], true, "{reply}");
    assert_eq!(reply["result"]["run_id"], "r1", "{reply}");
    wait_until("r2's run finished, seen by the station", LONG, || finished(&st, "r2"));
    let (_, ping) = command(&st, "r1", Some("fleet-test-viewer-token-01"), json!({"id": "p", "cmd": "ping"}));
    assert_eq!(ping["ok"], true, "a viewer may ping: {ping}");

    let r2 = events(&st, "r2", 0);
    let run_finished = r2.iter().find(|e| e["event"]["kind"] == "run_finished").unwrap();
    assert_eq!(run_finished["event"]["outputs"]["count"], 20, "{run_finished}");
    wait_until("the station holds all of r2's events", LONG, || {
        robot_info(&st, "r2").unwrap()["last_seq"].as_u64() == Some(robot_seq(&robots[1]))
    });
    assert_complete(&events(&st, "r2", 0), robot_seq(&robots[1]), "r2 at the station");
    for (i, r) in ["r1", "r3"].iter().enumerate() {
        let ev = events(&st, r, 0);
        assert!(!kinds(&ev).contains(&"run_started"), "{r} was never started: {:?}", kinds(&ev));
        assert_complete(&ev, robot_seq(&robots[i * 2]), r);
    }
    assert!(robots[0].log().contains("no valid token"), "the robot logs a refused command: {}", robots[0].log());
    let info = robot_info(&st, "r2").unwrap();
    assert_eq!(info["machines"][0]["mode"], "FINISHED", "{info}");

    // A robot that goes away is listed offline.
    drop(robots);
    wait_until("the robots offline", LONG, || {
        fleet(&st)["robots"].as_array().unwrap().iter().all(|r| r["online"] == false)
    });
}

#[test]
fn through_delay_and_blackout_the_station_ends_with_every_event_once_in_order_and_the_run_goes_on() {
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let st = station(tmp.path(), "station", port, &[]);
    let proxy = proxy::Proxy::start(format!("127.0.0.1:{port}").parse().unwrap());
    proxy.set_delay(Duration::from_secs(2));
    // About 30 s of run: 600 ticks of 50 ms.
    let machine = patrol(tmp.path(), 600, 0.05);
    let rover = robot(tmp.path(), "rover", &machine, proxy.addr, &[]);
    wait_until("the rover online", LONG, || robot_info(&st, "rover").is_some_and(|r| r["online"] == true));
    let reply = start(&st, "rover");
    assert_eq!(reply["ok"], true, "a command through a 2 s delay: {reply}");
    wait_until("the run's first events through the delay", LONG, || {
        kinds(&events(&st, "rover", 0)).contains(&"run_started")
    });
    assert!(!finished(&st, "rover"), "the blackout begins while the robot runs");

    let blackout_start = now_s();
    proxy.start_blackout();
    std::thread::sleep(Duration::from_secs(20));
    let blackout_end = now_s();
    proxy.end_blackout();

    wait_until("the station caught up after the blackout", LONG, || {
        finished(&st, "rover") && robot_info(&st, "rover").unwrap()["last_seq"].as_u64() == Some(robot_seq(&rover))
    });
    let ev = events(&st, "rover", 0);
    assert_complete(&ev, robot_seq(&rover), "the station after the blackout");
    let run_finished = ev.iter().find(|e| e["event"]["kind"] == "run_finished").unwrap();
    assert_eq!(run_finished["event"]["outputs"]["count"], 600, "{run_finished}");
    // The run went on through the blackout: every second of it has ticks.
    let ticks: Vec<f64> = ev
        .iter()
        .filter(|e| e["event"]["kind"] == "state_entered")
        .filter_map(|e| e["event"]["time"].as_f64())
        .collect();
    for second in (blackout_start as u64 + 1)..(blackout_end as u64 - 1) {
        let n = ticks.iter().filter(|t| **t as u64 == second).count();
        assert!(n > 0, "no state ran in second {second} of the blackout");
    }
}

#[test]
fn a_restarted_station_catches_up_and_two_stations_see_the_same_events() {
    let tmp = tempfile::tempdir().unwrap();
    let (port_a, port_b) = (free_port(), free_port());
    let a = station(tmp.path(), "a", port_a, &[]);
    let b = station(tmp.path(), "b", port_b, &["--fleet-connect", &format!("tcp/127.0.0.1:{port_a}")]);
    let machine = patrol(tmp.path(), 300, 0.05);
    let link = format!("127.0.0.1:{port_a}").parse().unwrap();
    let rover = robot(tmp.path(), "rover", &machine, link, &[]);
    wait_until("the rover online at both stations", LONG, || {
        [&a, &b].iter().all(|s| robot_info(s, "rover").is_some_and(|r| r["online"] == true))
    });
    assert_eq!(start(&b, "rover")["ok"], true, "a command through the other station");
    std::thread::sleep(Duration::from_secs(4));
    drop(a);
    std::thread::sleep(Duration::from_secs(3));
    let a = station(tmp.path(), "a2", port_a, &[]);
    wait_until("both stations caught up", LONG, || {
        let last = robot_seq(&rover);
        finished(&a, "rover")
            && [&a, &b].iter().all(|s| robot_info(s, "rover").unwrap()["last_seq"].as_u64() == Some(last))
    });
    let last = robot_seq(&rover);
    let (ev_a, ev_b) = (events(&a, "rover", 0), events(&b, "rover", 0));
    assert_complete(&ev_a, last, "the restarted station");
    assert_complete(&ev_b, last, "the other station");
    assert_eq!(ev_a, ev_b, "two stations hold the same events");
}

fn now_s() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_secs_f64()
}

/// examples/clients/fleet_monitor.py (the `eclipse-zenoh` package) with `$RAFCON_TEST_PYTHON` (scripts/test.sh
/// installs it into its virtual environment), else `python3`.
#[test]
fn the_python_fleet_monitor_prints_a_robots_run_over_zenoh() {
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let st = station(tmp.path(), "station", port, &[]);
    let machine = patrol(tmp.path(), 5, 0.01);
    let link = format!("127.0.0.1:{port}").parse().unwrap();
    let _rover = robot(tmp.path(), "rover", &machine, link, &[]);
    wait_until("the rover online", LONG, || robot_info(&st, "rover").is_some_and(|r| r["online"] == true));
    let python = std::env::var_os("RAFCON_TEST_PYTHON").unwrap_or_else(|| "python3".into());
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/clients/fleet_monitor.py");
    let monitor = std::process::Command::new(python)
        .arg(script)
        .args([&format!("tcp/127.0.0.1:{port}"), "--robot", "rover", "--runs", "1"])
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Whether the monitor is up before the run or not, it prints every event: what it missed it fetches.
    assert_eq!(start(&st, "rover")["ok"], true);
    let out = monitor.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("[rover] online"), "{text}");
    assert!(text.contains("→ Tick"), "{text}");
    assert!(text.contains("run finished: success outputs={\"count\": 5}"), "{text}");
    let seqs: Vec<u64> = text.lines().filter_map(|l| l.split(" #").nth(1)?.split(' ').next()?.parse().ok()).collect();
    assert!(seqs.windows(2).all(|w| w[0] < w[1]), "once each, in order: {seqs:?}");
}
