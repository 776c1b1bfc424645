//! The escalation watchdog of a run: it interrupts scripts that keep running after their preemption.

use super::RunShared;
use crate::bus::lock;
use crate::context::ScriptContext;
use crate::events::EventKind;
use crate::status::LogLevel;
use std::sync::atomic::Ordering;
use std::sync::{Arc, PoisonError};
use std::time::Duration;

impl RunShared {
    /// Starts the escalation watchdog of this run (once): it interrupts scripts that keep running longer
    /// than the grace period after their preemption.
    pub fn ensure_watchdog(self: &Arc<Self>) {
        if self.watchdog_started.swap(true, Ordering::SeqCst) {
            return;
        }
        let me = self.clone();
        let spawned = std::thread::Builder::new().name("rafcon-escalation".into()).spawn(move || me.watch());
        match spawned {
            Ok(h) => *lock(&self.watchdog) = Some(h),
            Err(e) => self.log(None, LogLevel::ERROR, format!("cannot start the escalation watchdog: {e}")),
        }
    }

    pub(super) fn watch(self: &Arc<Self>) {
        let grace = self.config.escalation_grace;
        let tick = (grace / 4).clamp(Duration::from_millis(5), Duration::from_millis(100));
        let mut done = lock(&self.done);
        loop {
            if *done {
                return;
            }
            done = self.done_cond.wait_timeout(done, tick).unwrap_or_else(PoisonError::into_inner).0;
            if *done {
                return;
            }
            let root = lock(&self.root).clone();
            let Some(root) = root else { continue };
            let mut all = Vec::new();
            root.walk(&mut all);
            for a in all {
                if !a.in_script() {
                    continue;
                }
                let Some(since) = a.preempted_for() else { continue };
                let attempts = a.escalations.load(Ordering::Relaxed);
                if since < grace * (attempts + 1) {
                    continue;
                }
                a.escalations.fetch_add(1, Ordering::Relaxed);
                let offered = a.interrupt() || {
                    let ctx = ScriptContext {
                        act: a.clone(),
                        shared: self.scope.clone(),
                        decider: None,
                        parent: None,
                        previous: None,
                    };
                    self.host.interrupt(&ctx)
                };
                let attempt = attempts + 1;
                self.emit(EventKind::Escalated { path: a.path.clone(), after_s: since.as_secs_f64(), attempt });
                // Said once, and again at attempts 2, 4, 8, …: what is known, not what was hoped for.
                if !attempt.is_power_of_two() {
                    continue;
                }
                let what = match (offered, attempt) {
                    (false, _) => "its script host cannot interrupt it".to_string(),
                    (true, 1) => "its script is being interrupted (PreemptedError)".to_string(),
                    (true, n) => format!(
                        "its script still runs after {} interrupt(s): it is blocked in a call that cannot be \
                         interrupted (or catches PreemptedError); interrupting again",
                        n - 1
                    ),
                };
                self.log(
                    Some(&a.path),
                    LogLevel::WARNING,
                    format!(
                        "state {:?} ({}) ignores preemption since {:.1} s; {what}",
                        a.state.name,
                        a.path,
                        since.as_secs_f64(),
                    ),
                );
            }
        }
    }

    /// Ends the watchdog; called once the root has finished.
    pub fn finish(&self) {
        *lock(&self.done) = true;
        self.done_cond.notify_all();
        let h = lock(&self.watchdog).take();
        if let Some(h) = h {
            let _ = h.join();
        }
    }
}
