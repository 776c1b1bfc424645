//! The hub: every event the server emits gets the next sequence number, is serialised once and kept in a
//! bounded ring for replay; the same lock keeps the *view* a snapshot is made from, so that a snapshot and
//! the events after its sequence number fit together exactly. Publishing never waits for a client.

use crate::protocol::{
    BreakpointView, Dialog, Event, ExecutionView, LibraryRef, Machine, ModelText, Modification, ServerMessage,
    Snapshot, Values,
};
use axum::extract::ws::Utf8Bytes;
use rafcon_model::StateMachine;
use serde::Serialize;
use serde_json::value::RawValue;
use std::collections::{BTreeMap, VecDeque};
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};
use tokio::sync::watch;

/// How many events are kept for clients that reconnect.
pub const RING_CAPACITY: usize = 65_536;

/// What clients know of one open machine.
#[derive(Clone, Debug)]
pub struct MachineView {
    pub machine_id: String,
    pub path: Option<PathBuf>,
    pub dirty: bool,
    pub model: StateMachine,
    /// The model serialised, made once per model version and shared by all snapshots.
    pub model_json: Arc<OnceLock<Arc<Box<RawValue>>>>,
    pub execution: ExecutionView,
    pub breakpoints: Vec<BreakpointView>,
    /// Each user's undo and redo lists (a snapshot carries its receiver's).
    pub lists: BTreeMap<String, (Vec<String>, Vec<String>)>,
    /// Every edit in effect, of every user.
    pub modifications: Vec<Modification>,
    pub problems: crate::problems::Problems,
}

impl MachineView {
    pub fn new(machine_id: &str, path: Option<PathBuf>, model: StateMachine) -> MachineView {
        MachineView {
            machine_id: machine_id.to_string(),
            path,
            dirty: false,
            model,
            model_json: Arc::new(OnceLock::new()),
            execution: ExecutionView::default(),
            breakpoints: Vec::new(),
            lists: BTreeMap::new(),
            modifications: Vec::new(),
            problems: Default::default(),
        }
    }

    pub fn set_model(&mut self, model: StateMachine) {
        self.model = model;
        self.model_json = Arc::new(OnceLock::new());
    }

    fn model_json(&self) -> Arc<Box<RawValue>> {
        self.model_json
            .get_or_init(|| {
                let text = serde_json::to_string(&self.model).unwrap_or_else(|_| "null".into());
                Arc::new(RawValue::from_string(text).unwrap_or_else(|_| RawValue::NULL.to_owned()))
            })
            .clone()
    }

    /// The machine as the snapshot for `user` (and, with `None`, `machine_opened`) carries it.
    pub fn to_protocol(&self, user: Option<&str>) -> Machine {
        let (undo, redo) = user.and_then(|u| self.lists.get(u)).cloned().unwrap_or_default();
        Machine {
            machine_id: self.machine_id.clone(),
            path: self.path.clone(),
            dirty: self.dirty,
            model: ModelText(self.model_json()),
            execution: self.execution.clone(),
            breakpoints: self.breakpoints.clone(),
            undo,
            redo,
            modifications: self.modifications.clone(),
            problems: self.problems.now.clone(),
        }
    }
}

/// Everything a snapshot holds.
#[derive(Clone, Debug, Default)]
pub struct World {
    pub machines: BTreeMap<String, MachineView>,
    pub global_variables: Values,
    pub libraries: Vec<LibraryRef>,
    /// The dialogs waiting for an answer, by id (`dialog` events).
    pub dialogs: BTreeMap<u64, Dialog>,
}

struct Inner {
    seq: u64,
    ring: VecDeque<(u64, Utf8Bytes)>,
    world: World,
}

/// Sees every event as it is published, in order, under the hub's lock (the fleet link's cache,
/// crates/rafcon-fleet): it must only queue.
pub type Tap = Box<dyn Fn(u64, &Event, &Utf8Bytes) + Send + Sync>;

pub struct Hub {
    inner: Mutex<Inner>,
    wake: watch::Sender<u64>,
    /// Names this run of the server: sequence numbers of another run mean nothing here.
    instance: String,
    tap: OnceLock<Tap>,
}

/// Events after a sequence number, or the news that they are gone.
pub enum Since {
    Events(Vec<Utf8Bytes>),
    Lagged,
    /// The number is newer than any event of this server: the client knew an earlier run of the server.
    Ahead,
}

impl Default for Hub {
    fn default() -> Self {
        Hub::new()
    }
}

impl Hub {
    pub fn new() -> Hub {
        let (wake, _) = watch::channel(0);
        Hub {
            inner: Mutex::new(Inner { seq: 0, ring: VecDeque::new(), world: World::default() }),
            wake,
            instance: format!("{:016x}", fastrand::u64(..)),
            tap: OnceLock::new(),
        }
    }

    /// This server run's name, sent in `hello`'s reply and every snapshot.
    pub fn instance(&self) -> &str {
        &self.instance
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic elsewhere while holding the lock leaves the data usable: the view is only read.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Emits an event and changes the view in one step. The event gets `seq`; its message is
    /// [`ServerMessage::Event`], written around the event's text made before the lock is taken.
    pub fn publish(&self, event: impl std::borrow::Borrow<Event>, update: impl FnOnce(&mut World)) -> u64 {
        let body = to_text(event.borrow());
        let seq = {
            let mut inner = self.lock();
            update(&mut inner.world);
            inner.seq += 1;
            let seq = inner.seq;
            let text = Utf8Bytes::from(format!("{{\"type\":\"event\",\"seq\":{seq},\"event\":{body}}}"));
            if let Some(tap) = self.tap.get() {
                tap(seq, event.borrow(), &text);
            }
            inner.ring.push_back((seq, text));
            if inner.ring.len() > RING_CAPACITY {
                inner.ring.pop_front();
            }
            seq
        };
        self.wake.send_replace(seq);
        seq
    }

    /// Sets the one [`Tap`] (false if one is set already).
    pub fn set_tap(&self, tap: Tap) -> bool {
        self.tap.set(tap).is_ok()
    }

    /// Changes the view without an event (state only the snapshot carries).
    pub fn update<R>(&self, f: impl FnOnce(&mut World) -> R) -> R {
        f(&mut self.lock().world)
    }

    pub fn seq(&self) -> u64 {
        self.lock().seq
    }

    /// Wakes when a new event is published.
    pub fn subscribe(&self) -> watch::Receiver<u64> {
        self.wake.subscribe()
    }

    /// The events with `seq > after`, if the ring still has all of them.
    pub fn since(&self, after: u64) -> Since {
        let inner = self.lock();
        if after > inner.seq {
            return Since::Ahead;
        }
        if after == inner.seq {
            return Since::Events(Vec::new());
        }
        let oldest = inner.ring.front().map_or(inner.seq + 1, |(s, _)| *s);
        if after + 1 < oldest {
            return Since::Lagged;
        }
        let skip = (after + 1 - oldest) as usize;
        Since::Events(inner.ring.iter().skip(skip).map(|(_, t)| t.clone()).collect())
    }

    /// The view and the sequence number of the last event it contains (cheap: models are shared).
    pub fn view(&self) -> (u64, World) {
        let inner = self.lock();
        (inner.seq, inner.world.clone())
    }

    /// A snapshot message for `user` (whose undo and redo lists it carries).
    pub fn snapshot(&self, resync: bool, user: &str) -> Utf8Bytes {
        self.snapshot_with_seq(resync, user).1
    }

    /// A snapshot message for `user` and the sequence number of the last event it contains.
    pub fn snapshot_with_seq(&self, resync: bool, user: &str) -> (u64, Utf8Bytes) {
        let (seq, world) = self.view();
        let snapshot = Snapshot {
            seq,
            resync,
            instance: self.instance.clone(),
            machines: world.machines.values().map(|m| m.to_protocol(Some(user))).collect(),
            global_variables: world.global_variables,
            libraries: world.libraries,
            dialogs: world.dialogs.into_values().collect(),
        };
        (seq, Utf8Bytes::from(to_text(&ServerMessage::Snapshot(snapshot))))
    }
}

/// JSON text of a value (`null` if it cannot be serialised).
pub fn to_text<T: Serialize + ?Sized>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "null".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rafcon_model::Value;

    fn log(message: &str) -> Event {
        Event::Log {
            machine_id: "m1".into(),
            path: None,
            level: "INFO".into(),
            logger: "test".into(),
            message: message.into(),
            time: Some(1.5),
            skipped: None,
        }
    }

    #[test]
    fn events_are_numbered_and_replayed_after_a_sequence_number() {
        let hub = Hub::new();
        for i in 0..5 {
            hub.publish(log(&i.to_string()), |_| {});
        }
        let Since::Events(ev) = hub.since(2) else { panic!("lagged") };
        assert_eq!(ev.len(), 3);
        assert!(ev[0].as_str().starts_with("{\"type\":\"event\",\"seq\":3,"), "{}", ev[0].as_str());
        let Since::Events(none) = hub.since(5) else { panic!() };
        assert!(none.is_empty());
        assert!(matches!(hub.since(6), Since::Ahead), "a number this server never gave out");
    }

    #[test]
    fn an_events_text_is_its_server_message() {
        let hub = Hub::new();
        hub.publish(log("hello"), |_| {});
        let Since::Events(ev) = hub.since(0) else { panic!("lagged") };
        let typed = ServerMessage::Event { seq: 1, event: log("hello") };
        assert_eq!(ev[0].as_str(), serde_json::to_string(&typed).unwrap());
    }

    #[test]
    fn a_client_too_far_behind_is_told_it_lagged() {
        let hub = Hub::new();
        for _ in 0..RING_CAPACITY + 10 {
            hub.publish(log(""), |_| {});
        }
        assert!(matches!(hub.since(3), Since::Lagged));
        assert!(matches!(hub.since(20), Since::Events(_)));
    }

    #[test]
    fn the_snapshot_carries_the_view_at_its_sequence_number() {
        let hub = Hub::new();
        let event = Event::GlobalVariable { name: "x".into(), value: Some(Value::Int(1)), deleted: false };
        hub.publish(event, |w| {
            w.global_variables.insert("x".into(), Value::Int(1));
        });
        let snap: serde_json::Value = serde_json::from_str(hub.snapshot(false, "ada").as_str()).unwrap();
        assert_eq!(snap["type"], "snapshot");
        assert_eq!(snap["seq"], 1);
        assert_eq!(snap["global_variables"]["x"], 1);
        assert_eq!(snap["resync"], false);
    }
}
