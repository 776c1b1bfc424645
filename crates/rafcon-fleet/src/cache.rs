//! The robot's bounded cache of events: every event's message text by sequence number, the oldest dropped
//! once the cache holds more than its byte budget. Stations fetch what they missed from it.

use std::collections::VecDeque;
use std::sync::Arc;

/// Default budget: 256 MiB of event text, about 800,000 events of 300 bytes (docs/fleet.md: over ten
/// minutes of a busy run).
pub const DEFAULT_BYTES: usize = 256 * 1024 * 1024;

/// One event: its `seq`, the machine it concerns, the message text `{"type":"event","seq":N,"event":…}`.
#[derive(Clone, Debug)]
pub struct Cached {
    pub seq: u64,
    pub machine: Option<Arc<str>>,
    pub text: Arc<str>,
}

#[derive(Debug)]
pub struct EventCache {
    events: VecDeque<Cached>,
    bytes: usize,
    budget: usize,
}

/// Events after a sequence number.
#[derive(Debug, PartialEq)]
pub struct Page {
    /// The oldest sequence number the cache still holds (newest + 1 if it is empty).
    pub oldest: u64,
    /// The newest sequence number the cache holds (0: none yet).
    pub newest: u64,
    pub texts: Vec<Arc<str>>,
}

impl EventCache {
    pub fn new(budget: usize) -> EventCache {
        EventCache { events: VecDeque::new(), bytes: 0, budget: budget.max(1) }
    }

    pub fn push(&mut self, event: Cached) {
        self.bytes += event.text.len();
        self.events.push_back(event);
        while self.bytes > self.budget && self.events.len() > 1 {
            if let Some(old) = self.events.pop_front() {
                self.bytes -= old.text.len();
            }
        }
    }

    pub fn newest(&self) -> u64 {
        self.events.back().map_or(0, |e| e.seq)
    }

    pub fn oldest(&self) -> u64 {
        self.events.front().map_or(self.newest() + 1, |e| e.seq)
    }

    pub fn len(&self) -> usize {
        self.events.len()
    }

    pub fn is_empty(&self) -> bool {
        self.events.is_empty()
    }

    /// The events with `seq > after`, oldest first, at most `max_bytes` of them (at least one).
    pub fn after(&self, after: u64, max_bytes: usize) -> Page {
        let (oldest, newest) = (self.oldest(), self.newest());
        let skip = after.saturating_add(1).saturating_sub(oldest) as usize;
        let mut texts = Vec::new();
        let mut bytes = 0;
        for e in self.events.iter().skip(skip) {
            if !texts.is_empty() && bytes + e.text.len() > max_bytes {
                break;
            }
            bytes += e.text.len();
            texts.push(e.text.clone());
        }
        Page { oldest, newest, texts }
    }

    /// The events with `seq > after` (the publisher's next batch).
    pub fn entries_after(&self, after: u64) -> Vec<Cached> {
        let skip = after.saturating_add(1).saturating_sub(self.oldest()) as usize;
        self.events.iter().skip(skip).cloned().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(seq: u64) -> Cached {
        Cached { seq, machine: None, text: Arc::from(format!("{{\"seq\":{seq:04}}}").as_str()) }
    }

    #[test]
    fn events_after_a_sequence_number_come_oldest_first() {
        let mut c = EventCache::new(1 << 20);
        for s in 1..=5 {
            c.push(ev(s));
        }
        let p = c.after(2, usize::MAX);
        assert_eq!((p.oldest, p.newest), (1, 5));
        assert_eq!(
            p.texts.iter().map(|t| t.to_string()).collect::<Vec<_>>(),
            vec!["{\"seq\":0003}", "{\"seq\":0004}", "{\"seq\":0005}"]
        );
        assert!(c.after(5, usize::MAX).texts.is_empty());
        assert_eq!(c.entries_after(4).len(), 1);
    }

    #[test]
    fn the_oldest_events_go_when_the_budget_is_spent() {
        let len = ev(1).text.len();
        let mut c = EventCache::new(len * 3);
        for s in 1..=10 {
            c.push(ev(s));
        }
        assert_eq!((c.oldest(), c.newest(), c.len()), (8, 10, 3));
        let p = c.after(0, usize::MAX);
        assert_eq!(p.oldest, 8, "a station asking for older events is told where the cache starts");
        assert_eq!(p.texts.len(), 3);
    }

    #[test]
    fn a_page_holds_at_most_its_bytes_but_always_one_event() {
        let len = ev(1).text.len();
        let mut c = EventCache::new(1 << 20);
        for s in 1..=10 {
            c.push(ev(s));
        }
        assert_eq!(c.after(0, len * 4).texts.len(), 4);
        assert_eq!(c.after(0, 1).texts.len(), 1);
    }
}
