//! The floor under preemption latency on this machine, without the engine: K threads sleep in a condition
//! variable (as concurrency branches sleep in `preemptive_wait`), all are woken at once, and the time until
//! the last has run is printed, once for plain Rust threads and once for threads that must then return
//! into a Python function (take the GIL, as every preempted script does). Every thread keeps a Python
//! thread state for its life, as the engine's threads do.
//!
//! `cargo run --release -p rafcon-python --example wake_floor -- 99`

use pyo3::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// A flag to sleep on.
#[derive(Default)]
struct Flag {
    set: Mutex<bool>,
    cond: Condvar,
}

impl Flag {
    fn raise(&self) {
        *self.set.lock().unwrap_or_else(PoisonError::into_inner) = true;
        self.cond.notify_all();
    }

    fn wait(&self) {
        let mut set = self.set.lock().unwrap_or_else(PoisonError::into_inner);
        while !*set {
            set = self.cond.wait(set).unwrap_or_else(PoisonError::into_inner);
        }
    }
}

/// `self` of the Python function: sleeps on its flag with the GIL released.
#[pyclass]
struct Sleeper(Arc<Flag>);

#[pymethods]
impl Sleeper {
    fn sleep(&self, py: Python<'_>) {
        let flag = self.0.clone();
        py.detach(move || flag.wait());
    }
}

/// A Python thread state for the current thread, from creation until drop.
struct KeptThreadState(Option<(pyo3::ffi::PyGILState_STATE, *mut pyo3::ffi::PyThreadState)>);

impl KeptThreadState {
    fn new() -> KeptThreadState {
        // SAFETY: checks first that the interpreter runs; this thread does not hold the GIL, Ensure takes it
        // (making the state) and SaveThread releases it, keeping the state.
        unsafe {
            if pyo3::ffi::Py_IsInitialized() == 0 {
                return KeptThreadState(None);
            }
            let g = pyo3::ffi::PyGILState_Ensure();
            KeptThreadState(Some((g, pyo3::ffi::PyEval_SaveThread())))
        }
    }
}

impl Drop for KeptThreadState {
    fn drop(&mut self) {
        if let Some((g, t)) = self.0.take() {
            // SAFETY: undoes `new` on the same thread, in reverse order.
            unsafe {
                pyo3::ffi::PyEval_RestoreThread(t);
                pyo3::ffi::PyGILState_Release(g);
            }
        }
    }
}

/// Starts `k` threads that each run `body` with their own flag, waits until they sleep, raises every flag
/// and returns the time until all bodies have returned.
fn wake_all(k: usize, body: impl Fn(Arc<Flag>) + Send + Sync + Clone + 'static) -> Duration {
    let flags: Vec<Arc<Flag>> = (0..k).map(|_| Arc::new(Flag::default())).collect();
    let done = Arc::new((AtomicUsize::new(0), Flag::default()));
    let end = Arc::new(Flag::default());
    let threads: Vec<_> = flags
        .iter()
        .map(|f| {
            let (f, done, body, end) = (f.clone(), done.clone(), body.clone(), end.clone());
            std::thread::spawn(move || {
                // As the engine's threads do: a Python thread state kept for the thread's life (if Python is
                // running), so that returning from a script does not destroy one under the GIL.
                let kept = KeptThreadState::new();
                body(f);
                if done.0.fetch_add(1, Ordering::SeqCst) + 1 == k {
                    done.1.raise();
                }
                end.wait();
                drop(kept);
            })
        })
        .collect();
    std::thread::sleep(Duration::from_millis(200));
    let t0 = Instant::now();
    for f in &flags {
        f.raise();
    }
    done.1.wait();
    let took = t0.elapsed();
    end.raise();
    for t in threads {
        let _ = t.join();
    }
    took
}

fn main() -> PyResult<()> {
    let k: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(99);
    Python::initialize();
    let script = c"def execute(me):\n    me.sleep()\n    return 0\n";
    let execute: Py<PyAny> = Python::attach(|py| {
        PyModule::from_code(py, script, c"floor.py", c"floor")?.getattr("execute").map(Bound::unbind)
    })?;
    let execute = Arc::new(execute);
    for _ in 0..5 {
        let rust = wake_all(k, |f| f.wait());
        let exec = execute.clone();
        let python = wake_all(k, move |f| {
            Python::attach(|py| {
                if let Err(e) = Py::new(py, Sleeper(f)).and_then(|me| exec.call1(py, (me,))) {
                    eprintln!("{e}");
                }
            });
        });
        println!(
            "{k} threads woken: plain Rust {:.2} ms, returning into Python {:.2} ms",
            rust.as_secs_f64() * 1e3,
            python.as_secs_f64() * 1e3
        );
    }
    Ok(())
}
