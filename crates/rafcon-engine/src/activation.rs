//! One activation of a state: its preempt / pause flags with the condition variable that scripts wait on,
//! its running children (preemption is recursive), its status, and how to interrupt its script.

use crate::bus::lock;
use crate::ports::PortValues;
use crate::status::StateStatus;
use rafcon_model::{State, StatePath};
use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, OnceLock, PoisonError};
use std::time::{Duration, Instant};

/// How the script host interrupts a script that ignores preemption (an asynchronous exception).
pub type Interrupt = Arc<dyn Fn() + Send + Sync>;

#[derive(Default)]
struct Flags {
    paused: bool,
    started: bool,
    /// Bumped by [`Activation::wake`]: a container waiting for a transition re-checks the model.
    wakes: u64,
}

/// How a child joins a running parent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Join {
    /// Refused if the parent is preempted (the hierarchy's preemption check, done atomically with
    /// registering, so a stop between check and start cannot be lost).
    Normal,
    /// A preemption handler (reached through a `-2` transition): starts un-preempted even though its
    /// parent is preempted.
    Handler,
    /// A concurrency branch: inherits the parent's preemption.
    Inherit,
}

pub(crate) struct Activation {
    /// RAFCON's run id: numbers activations within a run (a library state and its content share it).
    pub id: u64,
    pub path: Arc<StatePath>,
    pub state: Arc<State>,
    preempted: AtomicBool,
    /// A preemption handler started while its parent was preempted: that preemption is what it handles.
    handles_preemption: AtomicBool,
    flags: Mutex<Flags>,
    cond: Condvar,
    children: Mutex<Vec<Arc<Activation>>>,
    status: AtomicU8,
    in_script: AtomicBool,
    /// Waits without a time limit (a script in `preemptive_wait()`, a container for a transition): at rest
    /// until something else happens.
    resting: AtomicBool,
    /// A concurrency state that goes on (it is not waiting for a branch that has not finished).
    busy: AtomicBool,
    /// A concurrency branch that has handed its result to its concurrency state.
    reported: AtomicBool,
    preempted_at: Mutex<Option<Instant>>,
    interrupt: Mutex<Option<Interrupt>>,
    /// For hosts that interrupt through [`crate::ScriptHost::interrupt`]: the script's thread (+1; 0 = none)
    /// and whether it runs (1) or was interrupted (2).
    script_thread: AtomicU64,
    script_state: AtomicU8,
    pub escalations: AtomicU32,
    /// What a container or library activation was given and what it produced, for scripts that look at
    /// other states (`self.parent.input_data`, the previously executed container's `output_data`).
    inputs: OnceLock<Arc<PortValues>>,
    outputs: OnceLock<Arc<PortValues>>,
}

impl Activation {
    pub fn new(id: u64, path: Arc<StatePath>, state: Arc<State>) -> Arc<Activation> {
        Arc::new(Activation {
            id,
            path,
            state,
            preempted: AtomicBool::new(false),
            handles_preemption: AtomicBool::new(false),
            flags: Mutex::new(Flags::default()),
            cond: Condvar::new(),
            children: Mutex::new(Vec::new()),
            status: AtomicU8::new(StateStatus::Inactive.number()),
            in_script: AtomicBool::new(false),
            resting: AtomicBool::new(false),
            busy: AtomicBool::new(false),
            reported: AtomicBool::new(false),
            preempted_at: Mutex::new(None),
            interrupt: Mutex::new(None),
            script_thread: AtomicU64::new(0),
            script_state: AtomicU8::new(0),
            escalations: AtomicU32::new(0),
            inputs: OnceLock::new(),
            outputs: OnceLock::new(),
        })
    }

    pub fn preempted(&self) -> bool {
        self.preempted.load(Ordering::SeqCst)
    }

    /// Preempts several activations (a preemptive concurrency state's losing branches): first every flag
    /// (recursively), then the wake-ups, so that the threads woken first do not hold up the flagging of the
    /// others. A branch preempted already (by a stop) keeps the preemption handlers it started since: they
    /// handle that preemption, and this one is the same (RAFCON preempts the branches before a handler
    /// starts, and a handler's start clears its flag).
    pub fn preempt_all(acts: &[Arc<Activation>]) {
        let mut woken = Vec::with_capacity(acts.len());
        for a in acts {
            a.flag_preempted(&mut woken);
        }
        for a in woken {
            a.cond.notify_all();
        }
    }

    fn flag_preempted(self: &Arc<Self>, woken: &mut Vec<Arc<Activation>>) {
        let children = {
            let ch = lock(&self.children);
            let was_preempted = self.preempted.swap(true, Ordering::SeqCst);
            let mut children = ch.clone();
            if was_preempted {
                // RAFCON compat (spec 5.6): see `preempt_all`.
                children.retain(|c| !c.handles_preemption.load(Ordering::SeqCst));
            }
            children
        };
        lock(&self.preempted_at).get_or_insert_with(Instant::now);
        {
            let mut f = lock(&self.flags);
            f.paused = false;
            f.started = false;
            self.resting.store(false, Ordering::SeqCst);
        }
        woken.push(self.clone());
        for c in children {
            c.flag_preempted(woken);
        }
    }

    /// Preempts this activation and, recursively, every running descendant; wakes everything waiting.
    pub fn preempt(&self) {
        let children = {
            let ch = lock(&self.children);
            self.preempted.store(true, Ordering::SeqCst);
            ch.clone()
        };
        lock(&self.preempted_at).get_or_insert_with(Instant::now);
        {
            let mut f = lock(&self.flags);
            f.paused = false;
            f.started = false;
            self.resting.store(false, Ordering::SeqCst);
        }
        self.cond.notify_all();
        for c in children {
            c.preempt();
        }
    }

    /// Registers a running child. `false`: refused, because the parent is preempted ([`Join::Normal`]).
    pub fn join_child(&self, child: &Arc<Activation>, how: Join) -> bool {
        let mut ch = lock(&self.children);
        if self.preempted() {
            match how {
                Join::Normal => return false,
                Join::Handler => child.handles_preemption.store(true, Ordering::SeqCst),
                Join::Inherit => {
                    child.preempted.store(true, Ordering::SeqCst);
                    lock(&child.preempted_at).get_or_insert_with(Instant::now);
                }
            }
        }
        ch.push(child.clone());
        true
    }

    pub fn leave_child(&self, child: &Arc<Activation>) {
        let mut ch = lock(&self.children);
        if let Some(i) = ch.iter().position(|c| Arc::ptr_eq(c, child)) {
            ch.swap_remove(i);
        }
    }

    pub fn children(&self) -> Vec<Arc<Activation>> {
        lock(&self.children).clone()
    }

    pub fn status(&self) -> StateStatus {
        StateStatus::from_number(self.status.load(Ordering::Relaxed))
    }

    pub fn set_status(&self, s: StateStatus) {
        self.status.store(s.number(), Ordering::Relaxed);
    }

    /// Waits until preempted (`true`) or `timeout` passed (`false`); `None` waits forever.
    pub fn preemptive_wait(&self, timeout: Option<Duration>) -> bool {
        self.wait_until(timeout, |_| false)
    }

    /// Waits until paused or preempted.
    pub fn wait_for_interruption(&self, timeout: Option<Duration>) -> bool {
        self.wait_until(timeout, |f| f.paused)
    }

    /// Waits until resumed (started flag) or preempted.
    pub fn wait_for_unpause(&self, timeout: Option<Duration>) -> bool {
        self.wait_until(timeout, |f| f.started)
    }

    fn wait_until(&self, timeout: Option<Duration>, done: impl Fn(&Flags) -> bool) -> bool {
        let deadline = timeout.map(|t| Instant::now().checked_add(t).unwrap_or_else(far_future));
        let _resting = Resting(self);
        let mut f = lock(&self.flags);
        loop {
            if self.preempted() || done(&f) {
                return true;
            }
            match deadline {
                None => {
                    self.resting.store(true, Ordering::SeqCst);
                    f = self.cond.wait(f).unwrap_or_else(PoisonError::into_inner);
                }
                Some(d) => {
                    let now = Instant::now();
                    if now >= d {
                        return false;
                    }
                    f = self.cond.wait_timeout(f, d - now).unwrap_or_else(PoisonError::into_inner).0;
                }
            }
        }
    }

    /// Waits until `done` (checked again at every [`Activation::wake`]) or preemption. `true` either way.
    pub fn wait_for(&self, done: impl Fn() -> bool) -> bool {
        self.wait_until(None, |_| done())
    }

    /// Waits for a [`Activation::wake`] or preemption, at most `timeout`. `true` if preempted.
    pub fn wait_for_change(&self, timeout: Duration) -> bool {
        let _resting = Resting(self);
        let deadline = Instant::now() + timeout;
        let mut f = lock(&self.flags);
        let seen = f.wakes;
        loop {
            if self.preempted() {
                return true;
            }
            let now = Instant::now();
            if f.wakes != seen || now >= deadline {
                return false;
            }
            self.resting.store(true, Ordering::SeqCst);
            f = self.cond.wait_timeout(f, deadline - now).unwrap_or_else(PoisonError::into_inner).0;
        }
    }

    /// Wakes waiters of this activation and its descendants (the model changed).
    pub fn wake(&self) {
        {
            let mut f = lock(&self.flags);
            f.wakes += 1;
            self.resting.store(false, Ordering::SeqCst);
        }
        self.cond.notify_all();
        for c in self.children() {
            c.wake();
        }
    }

    pub fn paused(&self) -> bool {
        lock(&self.flags).paused
    }

    pub fn started(&self) -> bool {
        lock(&self.flags).started
    }

    /// Sets the pause flag (clears started) on this activation and its descendants (the controller's pause).
    pub fn set_paused(&self, paused: bool) {
        {
            let mut f = lock(&self.flags);
            f.paused = paused;
            f.started = !paused;
            self.resting.store(false, Ordering::SeqCst);
        }
        self.cond.notify_all();
        for c in self.children() {
            c.set_paused(paused);
        }
    }

    pub fn set_in_script(&self, on: bool) {
        self.in_script.store(on, Ordering::SeqCst);
    }

    pub fn in_script(&self) -> bool {
        self.in_script.load(Ordering::SeqCst)
    }

    /// Whether it waits without a time limit.
    pub fn resting(&self) -> bool {
        self.resting.load(Ordering::SeqCst)
    }

    pub fn set_busy(&self, on: bool) {
        self.busy.store(on, Ordering::SeqCst);
    }

    pub fn set_reported(&self) {
        self.reported.store(true, Ordering::SeqCst);
    }

    /// Whether it is a concurrency branch that has handed its result to its concurrency state.
    pub fn reported(&self) -> bool {
        self.reported.load(Ordering::SeqCst)
    }

    /// Whether it is a concurrency state that goes on (it does not wait for a branch).
    pub fn busy(&self) -> bool {
        self.busy.load(Ordering::SeqCst)
    }

    pub fn preempted_for(&self) -> Option<Duration> {
        lock(&self.preempted_at).map(|t| t.elapsed())
    }

    pub fn set_interrupt(&self, i: Option<Interrupt>) {
        let old = std::mem::replace(&mut *lock(&self.interrupt), i);
        drop(old);
    }

    /// Asks the script host to interrupt the running script; `false` if the host offered no way. The
    /// host's function is called without holding the activation's lock (it may wait for an interpreter
    /// lock that the script's thread holds while it clears the interrupt).
    pub fn interrupt(&self) -> bool {
        let f = lock(&self.interrupt).clone();
        match f {
            Some(f) => {
                f();
                true
            }
            None => false,
        }
    }

    pub fn script_started(&self, thread: u64) {
        self.script_thread.store(thread.wrapping_add(1), Ordering::SeqCst);
        self.script_state.store(1, Ordering::SeqCst);
    }

    /// `true` if the script was interrupted while it ran.
    pub fn script_finished(&self) -> bool {
        self.script_state.swap(0, Ordering::SeqCst) == 2
    }

    /// The running script's thread, marking it interrupted; `None` if no script runs.
    pub fn claim_interrupt(&self) -> Option<u64> {
        match self.script_state.compare_exchange(1, 2, Ordering::SeqCst, Ordering::SeqCst) {
            Ok(_) | Err(2) => Some(self.script_thread.load(Ordering::SeqCst).wrapping_sub(1)),
            Err(_) => None,
        }
    }

    pub fn set_inputs(&self, inputs: &Arc<PortValues>) {
        let _ = self.inputs.set(inputs.clone());
    }

    pub fn set_outputs(&self, outputs: &Arc<PortValues>) {
        let _ = self.outputs.set(outputs.clone());
    }

    /// The inputs the activation started with (`None` before it started).
    pub fn inputs(&self) -> Option<&Arc<PortValues>> {
        self.inputs.get()
    }

    /// The outputs it finished with (`None` while it runs).
    pub fn outputs(&self) -> Option<&Arc<PortValues>> {
        self.outputs.get()
    }

    /// The running descendant at `path` (this activation if `path` is its own), if any.
    pub fn find(self: &Arc<Self>, path: &StatePath) -> Option<Arc<Activation>> {
        let mut cur = self.clone();
        if !path.ids().starts_with(cur.path.ids()) {
            return None;
        }
        while cur.path.len() < path.len() {
            let next = cur.children().into_iter().find(|c| path.ids().starts_with(c.path.ids()))?;
            cur = next;
        }
        (cur.path.ids() == path.ids()).then_some(cur)
    }

    /// Every activation in this subtree (depth first).
    pub fn walk(self: &Arc<Self>, out: &mut Vec<Arc<Activation>>) {
        out.push(self.clone());
        for c in self.children() {
            c.walk(out);
        }
    }
}

/// Ends an activation's rest when its wait ends. (The wait marks it resting each time it goes to sleep,
/// under the lock of its flags; whoever wakes it clears the mark under the same lock, so a woken waiter is
/// never seen resting.)
struct Resting<'a>(&'a Activation);

impl Drop for Resting<'_> {
    fn drop(&mut self) {
        self.0.resting.store(false, Ordering::SeqCst);
    }
}

fn far_future() -> Instant {
    Instant::now() + Duration::from_secs(60 * 60 * 24 * 365 * 30)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rafcon_model::StateType;

    fn act(id: u64) -> Arc<Activation> {
        let s = Arc::new(State::new(StateType::Execution, "s"));
        Activation::new(id, Arc::new(StatePath::root(s.id.clone())), s)
    }

    #[test]
    fn preemption_reaches_running_descendants_and_wakes_waiters() {
        let parent = act(1);
        let child = act(2);
        assert!(parent.join_child(&child, Join::Normal));
        let c = child.clone();
        let waiter = std::thread::spawn(move || c.preemptive_wait(None));
        std::thread::sleep(Duration::from_millis(20));
        parent.preempt();
        let preempted = waiter.join().unwrap();
        assert!(preempted);
        assert!(child.preempted());
    }

    #[test]
    fn a_preempted_parent_refuses_ordinary_children_but_takes_handlers_unpreempted() {
        let parent = act(1);
        parent.preempt();
        assert!(!parent.join_child(&act(2), Join::Normal));
        let handler = act(3);
        assert!(parent.join_child(&handler, Join::Handler));
        assert!(!handler.preempted());
        let branch = act(4);
        assert!(parent.join_child(&branch, Join::Inherit));
        assert!(branch.preempted());
    }

    #[test]
    fn a_losing_branch_preempted_by_a_stop_keeps_its_preemption_handler_running() {
        let branch = act(1);
        branch.preempt();
        let handler = act(2);
        assert!(branch.join_child(&handler, Join::Handler));
        Activation::preempt_all(std::slice::from_ref(&branch));
        assert!(!handler.preempted(), "the handler handles the stop; the race's preemption is the same one");
        branch.preempt();
        assert!(handler.preempted(), "a second stop reaches the handler");
    }

    #[test]
    fn a_losing_branch_not_preempted_before_preempts_all_it_runs() {
        let branch = act(1);
        let child = act(2);
        assert!(branch.join_child(&child, Join::Handler));
        Activation::preempt_all(std::slice::from_ref(&branch));
        assert!(child.preempted());
    }

    #[test]
    fn preemptive_wait_times_out_without_preemption() {
        let a = act(1);
        assert!(!a.preemptive_wait(Some(Duration::from_millis(5))));
        assert!(!a.wait_for_change(Duration::from_millis(5)));
    }
}
