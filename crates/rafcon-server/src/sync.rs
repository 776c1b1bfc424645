//! Locking shared data the same way everywhere in the server.

/// Locks a mutex; a panic elsewhere while it was held leaves data the server can still use.
pub(crate) fn lock<T>(m: &std::sync::Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}
