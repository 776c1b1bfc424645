//! CPU priority: the server's threads (sessions, event forwarding) run at a lower priority than the engine
//! threads that execute machines, so that on a busy machine observers wait for the CPU, not the robot.

/// How much lower than normal (Unix nice value).
pub const OBSERVER_NICENESS: i32 = 5;

/// Lowers the calling thread's CPU priority (Linux: nice values are per thread). Raising it again needs
/// privileges, so threads that must stay at normal priority are not created from lowered ones.
pub fn lower_this_thread() {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: plain syscalls on the calling thread; failure only leaves the priority as it was.
        unsafe {
            let tid = libc::gettid();
            let current = libc::getpriority(libc::PRIO_PROCESS, tid as libc::id_t);
            libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, (current + OBSERVER_NICENESS).min(19));
        }
    }
}
