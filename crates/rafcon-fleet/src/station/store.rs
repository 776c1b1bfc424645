//! What a station keeps of one robot: its events in order and without gaps (bounded), the events that
//! came early (after a gap, until it is filled), and a view of its machines (name, mode, active states)
//! made from its snapshot and the events after it.

use crate::wire::EventMessage;
use rafcon_server::protocol::Event;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::sync::Arc;

/// Default bound of the events a station keeps per robot.
pub const DEFAULT_EVENTS: usize = 1_000_000;
/// At most this many events that came after a gap are held while it is filled.
const EARLY_MAX: usize = 200_000;

/// One machine as the fleet page shows it.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MachineInfo {
    pub machine_id: String,
    pub name: String,
    pub mode: String,
    pub active_states: BTreeSet<String>,
}

/// Where an offered event went.
#[derive(Debug, PartialEq, Eq)]
pub enum Offer {
    /// Appended, with as many early events that now followed it.
    Appended(usize),
    /// Had it already.
    Duplicate,
    /// After a gap: held until the events before it are fetched.
    Early,
}

#[derive(Debug)]
pub struct RobotStore {
    pub online: bool,
    /// When `online` last changed (Unix seconds).
    pub since: f64,
    /// The robot's server run the events belong to.
    pub instance: Option<String>,
    /// The events held, every one after `base`, contiguous up to `last_seq`.
    events: VecDeque<(u64, Arc<str>)>,
    capacity: usize,
    /// The newest sequence number held with every event before it (from `base` on).
    pub last_seq: u64,
    /// Events before and at `base` were gone from the robot's cache when the station first asked.
    pub base: u64,
    early: BTreeMap<u64, Arc<str>>,
    /// The newest sequence number the robot is known to have (its ping, its live events).
    pub robot_seq: u64,
    pub machines: BTreeMap<String, MachineInfo>,
    /// The sequence number the view of the machines is at (events at or before it are in it).
    view_seq: u64,
    /// The robot's time of the newest event that carried one (Unix seconds).
    pub last_event_time: Option<f64>,
}

impl RobotStore {
    pub fn new(capacity: usize) -> RobotStore {
        RobotStore {
            online: false,
            since: crate::now_s(),
            instance: None,
            events: VecDeque::new(),
            capacity: capacity.max(1),
            last_seq: 0,
            base: 0,
            early: BTreeMap::new(),
            robot_seq: 0,
            machines: BTreeMap::new(),
            view_seq: 0,
            last_event_time: None,
        }
    }

    /// Forgets everything of an earlier run of the robot's server.
    pub fn reset(&mut self, instance: &str) {
        let (online, since, capacity) = (self.online, self.since, self.capacity);
        *self = RobotStore::new(capacity);
        self.online = online;
        self.since = since;
        self.instance = Some(instance.to_string());
    }

    pub fn set_online(&mut self, online: bool) {
        if self.online != online {
            self.online = online;
            self.since = crate::now_s();
        }
    }

    /// Whether events are missing (the robot has newer ones, or early ones wait).
    pub fn behind(&self) -> bool {
        self.robot_seq > self.last_seq || !self.early.is_empty()
    }

    /// Events at or before `seq` are gone at the robot: the held events go on from there.
    pub fn skip_to(&mut self, seq: u64) {
        if seq > self.last_seq {
            self.base = seq;
            self.last_seq = seq;
            self.early.retain(|s, _| *s > seq);
            self.drain_early();
        }
    }

    /// Offers one event message text (live or fetched).
    pub fn offer(&mut self, text: Arc<str>) -> Offer {
        let Some(seq) = seq_of(&text) else { return Offer::Duplicate };
        self.robot_seq = self.robot_seq.max(seq);
        if seq <= self.last_seq {
            return Offer::Duplicate;
        }
        if seq > self.last_seq + 1 {
            if self.early.len() < EARLY_MAX {
                self.early.insert(seq, text);
            }
            return Offer::Early;
        }
        self.append(seq, text);
        Offer::Appended(1 + self.drain_early())
    }

    fn drain_early(&mut self) -> usize {
        let mut n = 0;
        while let Some(text) = self.early.remove(&(self.last_seq + 1)) {
            self.append(self.last_seq + 1, text);
            n += 1;
        }
        self.early.retain(|s, _| *s > self.last_seq);
        n
    }

    fn append(&mut self, seq: u64, text: Arc<str>) {
        self.last_seq = seq;
        if seq > self.view_seq
            && let Ok(m) = serde_json::from_str::<EventMessage>(&text)
        {
            self.apply(&m.event);
            self.view_seq = seq;
        }
        self.events.push_back((seq, text));
        if self.events.len() > self.capacity {
            self.events.pop_front();
        }
    }

    /// The robot's snapshot (`{"type":"snapshot","seq":…,"machines":[…]}`) replaces the view.
    pub fn set_snapshot(&mut self, snapshot: &serde_json::Value) {
        let Some(seq) = snapshot.get("seq").and_then(serde_json::Value::as_u64) else { return };
        if seq < self.view_seq {
            return;
        }
        self.machines.clear();
        for m in snapshot.get("machines").and_then(|m| m.as_array()).into_iter().flatten() {
            let info = machine_info(m);
            self.machines.insert(info.machine_id.clone(), info);
        }
        self.view_seq = seq;
    }

    fn apply(&mut self, event: &Event) {
        let time = match event {
            Event::StateEntered { time, .. } | Event::StateLeft { time, .. } => Some(*time),
            Event::Log { time, .. } => *time,
            _ => None,
        };
        if time.is_some() {
            self.last_event_time = time;
        }
        match event {
            Event::MachineOpened { machine, .. } => {
                let info = serde_json::to_value(machine).map(|m| machine_info(&m)).unwrap_or_default();
                self.machines.insert(info.machine_id.clone(), info);
            }
            Event::MachineClosed { machine_id } => {
                self.machines.remove(machine_id);
            }
            Event::ExecutionMode { machine_id, mode, .. } => {
                if let Some(m) = self.machines.get_mut(machine_id) {
                    m.mode = mode.clone();
                }
            }
            Event::StateEntered { machine_id, path, .. } => {
                if let Some(m) = self.machines.get_mut(machine_id) {
                    m.active_states.insert(path.to_string());
                }
            }
            Event::StateLeft { machine_id, path, .. } => {
                if let Some(m) = self.machines.get_mut(machine_id) {
                    m.active_states.remove(&path.to_string());
                }
            }
            Event::RunFinished { machine_id, .. } => {
                if let Some(m) = self.machines.get_mut(machine_id) {
                    m.active_states.clear();
                }
            }
            _ => {}
        }
    }

    /// The held event texts after `after`, oldest first.
    pub fn events_after(&self, after: u64) -> Vec<Arc<str>> {
        let oldest = self.events.front().map_or(self.last_seq + 1, |(s, _)| *s);
        let skip = after.saturating_add(1).saturating_sub(oldest) as usize;
        self.events.iter().skip(skip).map(|(_, t)| t.clone()).collect()
    }

    pub fn held(&self) -> usize {
        self.events.len()
    }
}

/// The `seq` of an event message text.
pub fn seq_of(text: &str) -> Option<u64> {
    #[derive(serde::Deserialize)]
    struct Seq {
        seq: u64,
    }
    serde_json::from_str::<Seq>(text).ok().map(|s| s.seq)
}

fn machine_info(m: &serde_json::Value) -> MachineInfo {
    let s = |v: Option<&serde_json::Value>| v.and_then(serde_json::Value::as_str).unwrap_or_default().to_string();
    let execution = m.get("execution");
    MachineInfo {
        machine_id: s(m.get("machine_id")),
        name: s(m.pointer("/model/root/name")),
        mode: s(execution.and_then(|e| e.get("mode"))),
        active_states: execution
            .and_then(|e| e.get("active_states"))
            .and_then(|a| a.as_array())
            .into_iter()
            .flatten()
            .filter_map(|p| p.as_str().map(String::from))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mode(seq: u64, mode: &str) -> Arc<str> {
        let e = format!(
            r#"{{"type":"event","seq":{seq},"event":{{"kind":"execution_mode","machine_id":"m1","mode":"{mode}","mode_number":1}}}}"#
        );
        Arc::from(e.as_str())
    }

    fn snapshot(seq: u64) -> serde_json::Value {
        serde_json::json!({"type": "snapshot", "seq": seq, "machines": [{"machine_id": "m1",
            "model": {"root": {"name": "counter"}}, "execution": {"mode": "STOPPED", "active_states": []}}]})
    }

    #[test]
    fn events_after_a_gap_wait_until_the_gap_is_filled() {
        let mut s = RobotStore::new(100);
        assert_eq!(s.offer(mode(1, "STARTED")), Offer::Appended(1));
        assert_eq!(s.offer(mode(3, "PAUSED")), Offer::Early);
        assert_eq!(s.offer(mode(4, "STARTED")), Offer::Early);
        assert!(s.behind());
        assert_eq!(s.last_seq, 1);
        assert_eq!(s.offer(mode(2, "STOPPED")), Offer::Appended(3));
        assert_eq!(s.last_seq, 4);
        assert!(!s.behind());
        assert_eq!(s.offer(mode(3, "PAUSED")), Offer::Duplicate);
        let seqs: Vec<u64> = s.events_after(0).iter().filter_map(|t| seq_of(t)).collect();
        assert_eq!(seqs, vec![1, 2, 3, 4], "every event once, in order");
        assert_eq!(s.events_after(2).len(), 2);
    }

    #[test]
    fn the_view_is_the_snapshot_and_the_events_after_it() {
        let mut s = RobotStore::new(100);
        s.offer(mode(1, "STARTED"));
        s.set_snapshot(&snapshot(2));
        assert_eq!(s.machines["m1"].mode, "STOPPED");
        assert_eq!(s.machines["m1"].name, "counter");
        s.offer(mode(2, "PAUSED"));
        assert_eq!(s.machines["m1"].mode, "STOPPED", "event 2 is in the snapshot already");
        s.offer(mode(3, "FINISHED"));
        assert_eq!(s.machines["m1"].mode, "FINISHED");
    }

    #[test]
    fn events_gone_at_the_robot_are_skipped_once() {
        let mut s = RobotStore::new(100);
        s.offer(mode(7, "STARTED"));
        s.skip_to(6);
        assert_eq!((s.base, s.last_seq), (6, 7));
        s.skip_to(3);
        assert_eq!(s.last_seq, 7);
    }

    #[test]
    fn the_station_keeps_at_most_its_capacity() {
        let mut s = RobotStore::new(3);
        for i in 1..=10 {
            s.offer(mode(i, "STARTED"));
        }
        assert_eq!(s.held(), 3);
        assert_eq!(s.events_after(0).iter().filter_map(|t| seq_of(t)).collect::<Vec<_>>(), vec![8, 9, 10]);
    }
}
