//! A bounded broadcast buffer with sequence numbers: publishing never blocks and never waits for readers;
//! a reader that falls behind learns it lagged and from which sequence number it may resume. Lossless
//! readers (the history writer) get an unbounded channel instead; a *paced* lossless reader (the terminal's log
//! printer, the server) also tells how far it has read, so that producers who may wait (a script's output)
//! can wait for it ([`Bus::backlog`]). A paced reader may pick what it gets (the CLI's log printer: only log
//! lines): the items it does not pick are skipped under the bus's lock and wake no thread.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

/// Locks a mutex, taking over its content if another thread panicked while holding it: the engine's data
/// stays usable, and no panic spreads through a poisoned lock.
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Something published on a [`Bus`], with its sequence number.
pub trait Sequenced {
    fn seq(&self) -> u64;
}

struct Ring<T> {
    /// Sequence number of the next item published (the first is 1).
    next_seq: u64,
    /// Stored by value: publishing allocates nothing; a reader gets its own copy.
    items: VecDeque<T>,
    capacity: usize,
    waiting: usize,
    lossless: Vec<mpsc::Sender<Arc<T>>>,
    paced: Vec<Paced<T>>,
}

/// A paced reader as the bus holds it: what it picks, where its items go, how far it is.
struct Paced<T> {
    /// Called with every published item under the bus's lock; `true` hands the item to the reader.
    pick: Box<dyn FnMut(&T) -> bool + Send>,
    tx: mpsc::Sender<Arc<T>>,
    /// Shared with the [`PacedReceiver`]: the bus counts what it sent, the reader what it received.
    pace: Arc<Pace>,
}

#[derive(Default)]
struct Pace {
    sent: AtomicU64,
    received: AtomicU64,
}

/// The broadcast buffer. `T` carries its own sequence number, assigned by [`Bus::publish_with`].
pub struct Bus<T> {
    ring: Mutex<Ring<T>>,
    cond: Condvar,
}

/// A reader fell behind: items before `resume_from` are gone. Read on from there (after resynchronising
/// from a snapshot).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("subscriber lagged: events up to {} were dropped; resume from {resume_from}", resume_from - 1)]
pub struct Lagged {
    pub resume_from: u64,
}

impl<T: Sequenced + Clone + Send + Sync + 'static> Bus<T> {
    pub fn new(capacity: usize) -> Bus<T> {
        Bus {
            ring: Mutex::new(Ring {
                next_seq: 1,
                items: VecDeque::with_capacity(capacity.min(4096)),
                capacity: capacity.max(1),
                waiting: 0,
                lossless: Vec::new(),
                paced: Vec::new(),
            }),
            cond: Condvar::new(),
        }
    }

    /// Builds the item from its sequence number and publishes it. Never blocks on readers.
    pub fn publish_with(&self, make: impl FnOnce(u64) -> T) -> u64 {
        let mut r = lock(&self.ring);
        let seq = r.next_seq;
        r.next_seq += 1;
        let item = make(seq);
        let evicted = if r.items.len() >= r.capacity { r.items.pop_front() } else { None };
        if !r.lossless.is_empty() || !r.paced.is_empty() {
            // A closed receiver is dropped; sending on an unbounded channel never blocks. The shared copy is
            // made only for a reader that takes it.
            let mut shared: Option<Arc<T>> = None;
            let mut copy = || shared.get_or_insert_with(|| Arc::new(item.clone())).clone();
            r.lossless.retain(|tx| tx.send(copy()).is_ok());
            r.paced.retain_mut(|p| {
                if !(p.pick)(&item) {
                    return true;
                }
                p.pace.sent.fetch_add(1, Ordering::Relaxed);
                p.tx.send(copy()).is_ok()
            });
        }
        r.items.push_back(item);
        let wake = r.waiting > 0;
        drop(r);
        // Released outside the lock: dropping an item may free a script's objects.
        drop(evicted);
        if wake {
            self.cond.notify_all();
        }
        seq
    }

    /// The sequence number the next item will get.
    pub fn next_seq(&self) -> u64 {
        lock(&self.ring).next_seq
    }

    /// A reader starting at `from_seq` (0 or 1: everything still buffered; use [`Bus::next_seq`] for "only
    /// new items").
    pub fn subscribe(self: &Arc<Self>, from_seq: u64) -> Subscription<T> {
        Subscription { bus: self.clone(), next: from_seq.max(1) }
    }

    /// A reader that gets every item published from now on, however far behind it is.
    pub fn subscribe_lossless(&self) -> mpsc::Receiver<Arc<T>> {
        let (tx, rx) = mpsc::channel();
        lock(&self.ring).lossless.push(tx);
        rx
    }

    /// A lossless reader of every item from now on whose progress counts in [`Bus::backlog`].
    pub fn subscribe_paced(&self) -> PacedReceiver<T> {
        self.subscribe_picked(|_| true)
    }

    /// A paced reader of the items `pick` returns `true` for, from now on. `pick` sees every published item,
    /// in publishing order, on the publishing thread under the bus's lock: it must only look at the item
    /// (or count it), never publish or read this bus. Items it skips cost no wake-up of any thread.
    pub fn subscribe_picked(&self, pick: impl FnMut(&T) -> bool + Send + 'static) -> PacedReceiver<T> {
        let (tx, rx) = mpsc::channel();
        let pace = Arc::new(Pace::default());
        lock(&self.ring).paced.push(Paced { pick: Box::new(pick), tx, pace: pace.clone() });
        PacedReceiver { rx, pace }
    }

    /// Ends the paced reader `reader` identifies ([`PacedReceiver::id`]): it receives what was sent to it
    /// before, then learns that nothing more comes.
    pub fn unsubscribe_paced(&self, reader: PacedId) {
        lock(&self.ring).paced.retain(|p| Arc::as_ptr(&p.pace) as usize != reader.0);
    }

    /// How many items sent to the slowest paced reader it has not received yet (0 without paced readers).
    /// Publishing never waits for it; a producer that may wait uses this to slow down.
    pub fn backlog(&self) -> u64 {
        let mut r = lock(&self.ring);
        r.paced.retain(|p| Arc::strong_count(&p.pace) > 1);
        r.paced
            .iter()
            .map(|p| p.pace.sent.load(Ordering::Relaxed).saturating_sub(p.pace.received.load(Ordering::Acquire)))
            .max()
            .unwrap_or(0)
    }

    /// Wakes every waiting reader (e.g. to let them notice a shutdown).
    pub fn wake_all(&self) {
        self.cond.notify_all();
    }
}

/// A lossless reader that tells the bus how far it has read ([`Bus::subscribe_paced`]).
pub struct PacedReceiver<T> {
    rx: mpsc::Receiver<Arc<T>>,
    pace: Arc<Pace>,
}

/// Which paced reader to end ([`Bus::unsubscribe_paced`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PacedId(usize);

impl<T: Sequenced> PacedReceiver<T> {
    fn mark(&self, item: Arc<T>) -> Arc<T> {
        self.pace.received.fetch_add(1, Ordering::Release);
        item
    }

    /// What identifies this reader to [`Bus::unsubscribe_paced`].
    pub fn id(&self) -> PacedId {
        PacedId(Arc::as_ptr(&self.pace) as usize)
    }

    /// The next item, waiting for it; `Err` once the bus is gone.
    pub fn recv(&self) -> Result<Arc<T>, mpsc::RecvError> {
        self.rx.recv().map(|i| self.mark(i))
    }

    /// The next item, waiting up to `timeout`.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Arc<T>, mpsc::RecvTimeoutError> {
        self.rx.recv_timeout(timeout).map(|i| self.mark(i))
    }

    /// The next item if there is one.
    pub fn try_recv(&self) -> Result<Arc<T>, mpsc::TryRecvError> {
        self.rx.try_recv().map(|i| self.mark(i))
    }
}

/// One reader of a [`Bus`].
pub struct Subscription<T> {
    bus: Arc<Bus<T>>,
    next: u64,
}

impl<T: Sequenced + Clone + Send + Sync + 'static> Subscription<T> {
    /// The sequence number this reader will read next.
    pub fn position(&self) -> u64 {
        self.next
    }

    fn take(next: &mut u64, r: &Ring<T>) -> Result<Option<Arc<T>>, Lagged> {
        let first = r.items.front().map_or(r.next_seq, |i| i.seq());
        if *next < first {
            *next = first;
            return Err(Lagged { resume_from: first });
        }
        if *next >= r.next_seq {
            return Ok(None);
        }
        let item = Arc::new(r.items[(*next - first) as usize].clone());
        *next += 1;
        Ok(Some(item))
    }

    /// The next item if there is one, without waiting.
    pub fn try_next(&mut self) -> Result<Option<Arc<T>>, Lagged> {
        let r = lock(&self.bus.ring);
        Self::take(&mut self.next, &r)
    }

    /// Waits up to `timeout` for the next item.
    pub fn next_timeout(&mut self, timeout: Duration) -> Result<Option<Arc<T>>, Lagged> {
        let deadline = Instant::now() + timeout;
        let mut r = lock(&self.bus.ring);
        loop {
            if let Some(item) = Self::take(&mut self.next, &r)? {
                return Ok(Some(item));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            r.waiting += 1;
            let (g, _) = self.bus.cond.wait_timeout(r, deadline - now).unwrap_or_else(PoisonError::into_inner);
            r = g;
            r.waiting -= 1;
        }
    }

    /// Everything buffered from the current position on, without waiting.
    pub fn drain(&mut self) -> Result<Vec<Arc<T>>, Lagged> {
        let r = lock(&self.bus.ring);
        let mut out = Vec::new();
        while let Some(item) = Self::take(&mut self.next, &r)? {
            out.push(item);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone)]
    struct Item(u64);
    impl Sequenced for Item {
        fn seq(&self) -> u64 {
            self.0
        }
    }

    #[test]
    fn sequence_numbers_increase_and_readers_see_everything_in_order() {
        let bus = Arc::new(Bus::new(8));
        let mut sub = bus.subscribe(0);
        for _ in 0..5 {
            bus.publish_with(Item);
        }
        let seqs: Vec<u64> = sub.drain().unwrap().iter().map(|i| i.0).collect();
        assert_eq!(seqs, [1, 2, 3, 4, 5]);
        assert!(sub.try_next().unwrap().is_none());
    }

    #[test]
    fn a_reader_that_falls_behind_learns_where_to_resume() {
        let bus = Arc::new(Bus::new(4));
        let mut sub = bus.subscribe(1);
        for _ in 0..10 {
            bus.publish_with(Item);
        }
        assert_eq!(sub.try_next().unwrap_err(), Lagged { resume_from: 7 });
        assert_eq!(sub.try_next().unwrap().unwrap().0, 7);
    }

    #[test]
    fn publishing_with_a_lossless_reader_keeps_everything_for_it() {
        let bus = Arc::new(Bus::new(2));
        let rx = bus.subscribe_lossless();
        for _ in 0..100 {
            bus.publish_with(Item);
        }
        assert_eq!(rx.try_iter().count(), 100);
    }

    #[test]
    fn the_backlog_is_what_the_slowest_paced_reader_has_not_received() {
        let bus = Arc::new(Bus::new(2));
        bus.publish_with(Item);
        assert_eq!(bus.backlog(), 0, "no paced reader");
        let rx = bus.subscribe_paced();
        for _ in 0..10 {
            bus.publish_with(Item);
        }
        assert_eq!(bus.backlog(), 10);
        assert_eq!(rx.recv().unwrap().0, 2, "lossless: from the first item after subscribing");
        for _ in 0..6 {
            rx.try_recv().unwrap();
        }
        assert_eq!(bus.backlog(), 3);
        drop(rx);
        assert_eq!(bus.backlog(), 0, "a reader that is gone paces nobody");
    }

    #[test]
    fn a_picking_reader_gets_and_counts_only_what_it_picks_until_unsubscribed() {
        let bus = Arc::new(Bus::new(2));
        let rx = bus.subscribe_picked(|i: &Item| i.0.is_multiple_of(2));
        for _ in 0..10 {
            bus.publish_with(Item);
        }
        assert_eq!(bus.backlog(), 5, "the odd items were never its to read");
        assert_eq!(rx.recv().unwrap().0, 2);
        assert_eq!(bus.backlog(), 4);
        bus.unsubscribe_paced(rx.id());
        bus.publish_with(Item);
        let rest: Vec<u64> = std::iter::from_fn(|| rx.recv().ok()).map(|i| i.0).collect();
        assert_eq!(rest, [4, 6, 8, 10], "what was sent before comes, then the end");
        assert_eq!(bus.backlog(), 0);
    }

    #[test]
    fn a_waiting_reader_is_woken_by_a_publish() {
        let bus = Arc::new(Bus::new(4));
        let mut sub = bus.subscribe(bus.next_seq());
        let b = bus.clone();
        let t = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            b.publish_with(Item);
        });
        let got = sub.next_timeout(Duration::from_secs(5)).unwrap();
        assert_eq!(got.map(|i| i.0), Some(1));
        t.join().unwrap();
    }
}
