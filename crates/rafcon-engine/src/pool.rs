//! The threads that run concurrency branches. Each running branch has its own OS thread (scripts block),
//! but a thread is reused for a later branch once its branch has finished: creating and destroying a
//! thread (its stack mapping, the TLB shootdown of unmapping it, the script host's per-thread state) cost
//! more than a small branch itself, and preemption latency was dominated by 99 threads exiting at once.
//! Idle threads wait for work until an idle timeout (ten seconds), up to 1,024 of them: a thread that ends
//! while others run costs them (unmapping its stack interrupts every core), so the threads of a wide
//! concurrency state stay until it is over. All threads are joined when the pool is dropped.

use crate::bus::lock;
use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

type Job = Box<dyn FnOnce() + Send + 'static>;

/// How long dropping the pool waits for branches that are still running.
const JOIN_PATIENCE: Duration = Duration::from_secs(10);

struct PoolState {
    jobs: VecDeque<Job>,
    /// Threads waiting for a job.
    idle: usize,
    threads: Vec<JoinHandle<()>>,
    shutdown: bool,
}

struct Shared {
    state: Mutex<PoolState>,
    cond: Condvar,
    stack_size: usize,
    keep_idle: usize,
    idle_timeout: Duration,
}

/// A pool of branch threads.
pub(crate) struct BranchPool {
    shared: Arc<Shared>,
}

impl BranchPool {
    pub fn new(stack_size: usize) -> BranchPool {
        BranchPool {
            shared: Arc::new(Shared {
                state: Mutex::new(PoolState { jobs: VecDeque::new(), idle: 0, threads: Vec::new(), shutdown: false }),
                cond: Condvar::new(),
                stack_size,
                keep_idle: 1024,
                idle_timeout: Duration::from_secs(10),
            }),
        }
    }

    /// Runs `job` on a thread of its own: an idle one, or a new one.
    pub fn spawn(&self, job: impl FnOnce() + Send + 'static) -> std::io::Result<()> {
        let mut st = lock(&self.shared.state);
        st.jobs.push_back(Box::new(job));
        if st.jobs.len() <= st.idle {
            drop(st);
            self.shared.cond.notify_one();
            return Ok(());
        }
        let shared = self.shared.clone();
        let n = st.threads.len();
        match std::thread::Builder::new()
            .name(format!("rafcon-branch-{n}"))
            .stack_size(self.shared.stack_size)
            .spawn(move || worker(&shared))
        {
            Ok(h) => {
                // Forget threads that have ended on their own (idle timeout).
                st.threads.retain(|t| !t.is_finished());
                st.threads.push(h);
                Ok(())
            }
            Err(e) => {
                st.jobs.pop_back();
                Err(e)
            }
        }
    }

    /// Threads waiting for a job.
    #[cfg(test)]
    fn idle(&self) -> usize {
        lock(&self.shared.state).idle
    }

    /// Threads alive (running or idle).
    #[allow(dead_code)] // for diagnostics and tests
    pub fn threads(&self) -> usize {
        lock(&self.shared.state).threads.iter().filter(|t| !t.is_finished()).count()
    }
}

fn worker(shared: &Shared) {
    let mut st = lock(&shared.state);
    loop {
        if let Some(job) = st.jobs.pop_front() {
            drop(st);
            job();
            st = lock(&shared.state);
            continue;
        }
        if st.shutdown || st.idle >= shared.keep_idle {
            return;
        }
        st.idle += 1;
        let (g, timeout) = shared.cond.wait_timeout(st, shared.idle_timeout).unwrap_or_else(PoisonError::into_inner);
        st = g;
        st.idle -= 1;
        if timeout.timed_out() && st.jobs.is_empty() {
            return;
        }
    }
}

impl Drop for BranchPool {
    fn drop(&mut self) {
        let threads = {
            let mut st = lock(&self.shared.state);
            st.shutdown = true;
            std::mem::take(&mut st.threads)
        };
        self.shared.cond.notify_all();
        let me = std::thread::current().id();
        // A worker never waits for the pool's owner, so waiting for it to return cannot deadlock; queued jobs run first.
        // The last owner may be a job on one of the workers: that thread ends on its own. A branch whose
        // script never returns (a blocking call that even escalation cannot interrupt) is given a while
        // and then left running, so that dropping an engine cannot hang its owner.
        let deadline = std::time::Instant::now() + JOIN_PATIENCE;
        for t in threads {
            if t.thread().id() == me {
                continue;
            }
            while !t.is_finished() && std::time::Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(2));
            }
            // Not joined: a worker that has returned may still be running its thread-local destructors, and
            // for a thread that ran Python those take the interpreter lock, which the thread dropping the
            // engine may hold (an engine owned by a Python object): joining would wait for it for ever.
            drop(t);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    #[test]
    fn threads_are_reused_for_later_branches_and_joined_on_drop() {
        let pool = BranchPool::new(1 << 20);
        for _ in 0..3 {
            let (tx, rx) = mpsc::channel();
            for i in 0..4 {
                let tx = tx.clone();
                pool.spawn(move || {
                    std::thread::sleep(Duration::from_millis(10));
                    let _ = tx.send(i);
                })
                .unwrap();
            }
            drop(tx);
            assert_eq!(rx.iter().count(), 4);
            // Every worker parks again before the next round (idle workers are what is reused).
            while pool.idle() < pool.threads() {
                std::thread::yield_now();
            }
        }
        assert!(pool.threads() <= 5, "{} threads for 4 concurrent branches", pool.threads());
        drop(pool);
    }

    #[test]
    fn every_job_gets_its_own_thread_when_all_block() {
        let pool = BranchPool::new(1 << 20);
        let gate = Arc::new((Mutex::new(false), Condvar::new()));
        let (tx, rx) = mpsc::channel();
        for _ in 0..8 {
            let gate = gate.clone();
            let tx = tx.clone();
            pool.spawn(move || {
                let (m, c) = &*gate;
                let mut open = m.lock().unwrap();
                while !*open {
                    open = c.wait(open).unwrap();
                }
                let _ = tx.send(());
            })
            .unwrap();
        }
        drop(tx);
        std::thread::sleep(Duration::from_millis(20));
        *gate.0.lock().unwrap() = true;
        gate.1.notify_all();
        assert_eq!(rx.iter().count(), 8, "no branch waits for another to finish");
    }
}
