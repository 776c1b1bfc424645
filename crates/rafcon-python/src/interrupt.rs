//! Interrupting a script that ignores its preemption, as far as CPython allows it on a thread that is not
//! the interpreter's main thread.
//!
//! What CPython 3.11 does there (measured, see docs/compatibility.md): an asynchronous exception
//! (`PyThreadState_SetAsyncExc`) is raised only when the thread runs bytecode again. A signal sent to the
//! thread (`pthread_kill`) makes a blocking system call return `EINTR`, but CPython's own calls —
//! `time.sleep`, `select`, socket and file reads, lock and `Event` waits, `subprocess` waits — then call
//! `PyErr_CheckSignals`, which runs signal handlers only on the main thread, and go back to blocking
//! (PEP 475). Only a C call that returns on `EINTR` (`ctypes` calling `sleep`, many C libraries) gives the
//! thread back to Python, where the exception is raised.
//!
//! So an interrupt here (1) sets the asynchronous `PreemptedError`, (2) wakes the script if it waits in
//! `time.sleep` — which is this module's interruptible [`sleep`] in the embedded interpreter — or for room for
//! its output, and (3) sends `SIGURG` to the thread (a no-op handler installed without `SA_RESTART`, only if
//! nobody else handles that signal) so that a C call blocked in a system call returns. What still blocks is
//! reported by the engine as "still blocked in a call that cannot be interrupted".

use crate::errors::PreemptedError;
use pyo3::ffi;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyFloat, PyInt};
use rafcon_engine::{OUTPUT_BACKLOG, ScriptContext};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, OnceLock, PoisonError};
use std::time::{Duration, Instant};

/// One script thread's interrupt flag; the script's waits wake when it is set.
#[derive(Default)]
struct Flag {
    interrupted: Mutex<bool>,
    cond: Condvar,
}

impl Flag {
    /// Waits until `deadline` or the interrupt: `true` if interrupted.
    fn wait_until(&self, deadline: Instant) -> bool {
        let mut set = self.interrupted.lock().unwrap_or_else(PoisonError::into_inner);
        loop {
            if *set {
                return true;
            }
            let now = Instant::now();
            if now >= deadline {
                return false;
            }
            set = self.cond.wait_timeout(set, deadline - now).unwrap_or_else(PoisonError::into_inner).0;
        }
    }
}

/// The flags of the threads that run a script now, by Python thread id (`pthread_self` on Unix).
fn running() -> &'static Mutex<HashMap<u64, Arc<Flag>>> {
    static RUNNING: OnceLock<Mutex<HashMap<u64, Arc<Flag>>>> = OnceLock::new();
    RUNNING.get_or_init(Default::default)
}

fn flag_of(tid: u64) -> Option<Arc<Flag>> {
    running().lock().unwrap_or_else(PoisonError::into_inner).get(&tid).cloned()
}

/// The calling thread's Python thread id.
pub(crate) fn current_thread() -> u64 {
    // SAFETY: reads the current thread's identifier; no preconditions.
    unsafe { ffi::PyThread_get_thread_ident() as u64 }
}

/// A script starts on thread `tid`: it has not been interrupted yet.
pub(crate) fn script_started(tid: u64) {
    running().lock().unwrap_or_else(PoisonError::into_inner).insert(tid, Arc::new(Flag::default()));
}

/// The script of thread `tid` returned.
pub(crate) fn script_finished(tid: u64) {
    running().lock().unwrap_or_else(PoisonError::into_inner).remove(&tid);
}

/// Whether `SIGURG` reaches script threads through our no-op handler.
static SIGNAL_READY: AtomicBool = AtomicBool::new(false);

extern "C" fn on_sigurg(_: libc::c_int) {}

/// Installs the no-op `SIGURG` handler, without `SA_RESTART` so that system calls return `EINTR` — unless
/// the process already handles the signal.
pub(crate) fn install_signal() {
    #[cfg(unix)]
    // SAFETY: sigaction with a zeroed struct, an empty mask and a handler that does nothing (async-signal
    // safe); the old disposition is read first and a handler of somebody else is never replaced.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        if libc::sigaction(libc::SIGURG, std::ptr::null(), &mut old) != 0 || old.sa_sigaction != libc::SIG_DFL {
            return;
        }
        let mut new: libc::sigaction = std::mem::zeroed();
        new.sa_sigaction = on_sigurg as *const () as libc::sighandler_t;
        libc::sigemptyset(&mut new.sa_mask);
        new.sa_flags = 0;
        if libc::sigaction(libc::SIGURG, &new, std::ptr::null_mut()) == 0 {
            SIGNAL_READY.store(true, Ordering::SeqCst);
        }
    }
}

/// Interrupts the script running on `tid`: the asynchronous `PreemptedError`, its waits woken, a blocked
/// system call ended. Must be called with the GIL held while that script still runs (the host's claim), so
/// that the thread exists.
pub(crate) fn interrupt(py: Python<'_>, tid: u64) {
    // SAFETY: the GIL is held; the exception type is a live type object.
    unsafe { ffi::PyThreadState_SetAsyncExc(tid as std::os::raw::c_long, py.get_type::<PreemptedError>().as_ptr()) };
    if let Some(flag) = flag_of(tid) {
        *flag.interrupted.lock().unwrap_or_else(PoisonError::into_inner) = true;
        flag.cond.notify_all();
    }
    #[cfg(unix)]
    if SIGNAL_READY.load(Ordering::SeqCst) {
        // SAFETY: `tid` is the pthread_t of a live thread (its script runs and cannot finish while we hold
        // the GIL); the signal's handler does nothing.
        unsafe { libc::pthread_kill(tid as libc::pthread_t, libc::SIGURG) };
    }
}

/// Raises `PreemptedError` in the calling thread now, withdrawing the asynchronous one of the same interrupt.
fn preempted_now(tid: u64) -> PyErr {
    // SAFETY: the GIL is held; NULL clears a pending asynchronous exception of this thread.
    unsafe { ffi::PyThreadState_SetAsyncExc(tid as std::os::raw::c_long, std::ptr::null_mut()) };
    PreemptedError::new_err("the state was preempted and its script interrupted while it slept")
}

static ORIGINAL_SLEEP: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// The longest sleep handled here (longer ones are CPython's, which also reports an overflow).
const LONGEST_SLEEP: f64 = 1e9;

/// `time.sleep` of the embedded interpreter: CPython's, except that a script's sleep ends at its interrupt.
/// Arguments that are not a plain positive number of seconds (0, negative, NaN, huge, other types) go to
/// CPython's `sleep`, which handles or refuses them as always.
#[pyfunction]
pub fn sleep(py: Python<'_>, seconds: &Bound<'_, PyAny>) -> PyResult<()> {
    let plain = (seconds.is_instance_of::<PyFloat>() || seconds.is_instance_of::<PyInt>())
        .then(|| seconds.extract::<f64>().ok())
        .flatten()
        .filter(|s| *s > 0.0 && *s <= LONGEST_SLEEP);
    let tid = current_thread();
    let (Some(secs), Some(flag)) = (plain, flag_of(tid)) else {
        let original = ORIGINAL_SLEEP
            .get(py)
            .ok_or_else(|| pyo3::exceptions::PyRuntimeError::new_err("time.sleep is not set up in this interpreter"))?;
        return original.call1(py, (seconds,)).map(|_| ());
    };
    let deadline = Instant::now() + Duration::from_secs_f64(secs);
    if py.detach(|| flag.wait_until(deadline)) { Err(preempted_now(tid)) } else { Ok(()) }
}

/// Makes the script wait (without the GIL) while a paced reader of its engine's events is far behind: its
/// output is slowed down rather than lost. Once behind by more than [`OUTPUT_BACKLOG`], it waits until the
/// reader has caught up by half of that, so that it runs again for a while. Ends early at the interrupt.
pub(crate) fn pace_output(ctx: &ScriptContext) {
    if ctx.output_backlog() <= OUTPUT_BACKLOG {
        return;
    }
    let flag = flag_of(current_thread());
    let step = Duration::from_micros(200);
    Python::attach(|py| {
        py.detach(|| {
            while ctx.output_backlog() > OUTPUT_BACKLOG / 2 {
                match &flag {
                    Some(f) if f.wait_until(Instant::now() + step) => return,
                    Some(_) => {}
                    None => std::thread::sleep(step),
                }
            }
        })
    });
}

/// Replaces `time.sleep` with [`sleep`] (CPython's is kept for everything else) and installs the signal.
pub(crate) fn install(py: Python<'_>, module: &Bound<'_, PyModule>) -> PyResult<()> {
    let time = py.import("time")?;
    let original = time.getattr("sleep")?;
    ORIGINAL_SLEEP.get_or_init(py, || original.unbind());
    let ours = pyo3::wrap_pyfunction!(sleep, module)?;
    time.setattr("sleep", ours)?;
    install_signal();
    Ok(())
}
