//! A robot's commands over Zenoh, with a real server (editing only, no engine) and a real Zenoh session
//! standing in for a station: a token is required, each station's commands are applied once and in order.

#![allow(clippy::unwrap_used)]

use rafcon_fleet::wire::CommandRequest;
use rafcon_fleet::{LinkOptions, RobotOptions};
use rafcon_server::{Role, ServeOptions, Tokens};
use serde_json::{Value as J, json};
use std::time::Duration;

const EDITOR: &str = "fleet-commands-editor-token";
const VIEWER: &str = "fleet-commands-viewer-token";

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// The robot's answer to one command request (asked again until the link is up).
async fn send(session: &zenoh::Session, request: &CommandRequest) -> J {
    let payload = serde_json::to_vec(request).unwrap();
    for _ in 0..100 {
        let replies = session.get("rafcon/rover/_/command").payload(payload.clone()).await.unwrap();
        while let Ok(reply) = replies.recv_async().await {
            if let Ok(sample) = reply.result() {
                return serde_json::from_slice(&sample.payload().to_bytes()).unwrap();
            }
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("the robot never answered");
}

fn request(station: &str, id: u64, token: Option<&str>, command: J) -> CommandRequest {
    CommandRequest { station: station.into(), id, token: token.map(String::from), command }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_robot_applies_each_stations_commands_once_in_order_and_only_with_a_valid_token() {
    let mut tokens = Tokens::new();
    tokens.add(EDITOR, Role::Editor);
    tokens.add(VIEWER, Role::Viewer);
    let opts = ServeOptions {
        bind: "127.0.0.1:0".parse().unwrap(),
        tokens,
        machines: Vec::new(),
        workspaces: Vec::new(),
        loader: rafcon_format::Loader::default(),
        save_options: rafcon_format::SaveOptions { with_state_name: true, max_name_len: None },
        execution: Box::new(rafcon_server::NoExecution),
    };
    let port = free_port();
    let robot = RobotOptions {
        robot: "rover".into(),
        link: LinkOptions { connect: vec![format!("tcp/127.0.0.1:{port}")], ..Default::default() },
        cache_bytes: 1 << 20,
    };
    let feed = rafcon_fleet::robot::Feed::new(robot.cache_bytes);
    let (running, _) = rafcon_server::start_tapped(opts, Some(feed.tap())).await.unwrap();
    let link = rafcon_fleet::robot::start(running.server.clone(), feed, robot).await.unwrap();

    let mut config = zenoh::Config::default();
    config.insert_json5("mode", "\"peer\"").unwrap();
    config.insert_json5("listen/endpoints", &format!("[\"tcp/127.0.0.1:{port}\"]")).unwrap();
    config.insert_json5("scouting/multicast/enabled", "false").unwrap();
    let station = zenoh::open(config).await.unwrap();
    let new = |name: &str| json!({"cmd": "new_machine", "name": name});

    let r = send(&station, &request("s1", 1, None, new("a"))).await;
    assert_eq!(r["error"]["code"], "forbidden", "no token: {r}");
    let r = send(&station, &request("s1", 1, Some("not-a-token-of-this-robot"), new("a"))).await;
    assert_eq!(r["error"]["code"], "forbidden", "a wrong token: {r}");
    let r = send(&station, &request("s1", 1, Some(VIEWER), new("a"))).await;
    assert_eq!(r["error"]["code"], "forbidden", "a viewer may not edit: {r}");
    assert!(running.server.machines.ids().is_empty(), "nothing refused was applied");

    // A command refused for its role was answered (id 1); one without a valid token was not.
    let first = send(&station, &request("s1", 2, Some(EDITOR), new("a"))).await;
    assert_eq!(first["ok"], true, "{first}");
    let again = send(&station, &request("s1", 2, Some(EDITOR), new("a"))).await;
    assert_eq!(again, first, "a command sent again gets the first answer");
    assert_eq!(running.server.machines.ids().len(), 1, "and is not applied twice");

    let skipped = send(&station, &request("s1", 4, Some(EDITOR), new("c"))).await;
    assert_eq!(skipped["error"]["code"], "refused", "{skipped}");
    assert!(skipped["error"]["message"].as_str().unwrap().contains("out of order"), "{skipped}");
    let old = send(&station, &request("s1", 1, Some(EDITOR), new("z"))).await;
    assert_eq!(old["error"]["code"], "refused", "an older command is not applied late: {old}");
    let second = send(&station, &request("s1", 3, Some(EDITOR), new("b"))).await;
    assert_eq!(second["ok"], true, "{second}");
    // Another station counts on its own.
    let other = send(&station, &request("s2", 7, Some(EDITOR), new("d"))).await;
    assert_eq!(other["ok"], true, "{other}");
    assert_eq!(running.server.machines.ids().len(), 3);

    let _ = station.close().await;
    link.close().await;
    running.shutdown().await;
}
