//! The global variable manager of spec 4.5: a process-wide, thread-safe key/value store shared by every
//! script and every engine of the process, with per-variable locks and change notifications.
//!
//! Values are stored as they are given. Deep copies of Python objects are the script host's business
//! (it copies on `set` and `get` unless per reference), because only the host knows how to copy them.

use crate::bus::{Bus, Sequenced, lock};
use rafcon_model::{DataType, Value};
use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

/// Why a global variable operation was refused (RAFCON raises the Python exception named in the variant).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum GvmError {
    /// `TypeError`.
    #[error("the value for global variable {key:?} is of type {value_type}, not of the variable's type {data_type}")]
    WrongType { key: String, value_type: String, data_type: String },
    /// `RuntimeError`: the variable is locked with another access key.
    #[error("wrong access key for locked global variable {0:?}")]
    WrongAccessKey(String),
    /// `RuntimeError`: a variable that is not referenceable was asked for per reference.
    #[error("global variable {0:?} is not referenceable")]
    NotReferenceable(String),
    /// `RuntimeError`: a locked variable cannot be deleted.
    #[error("global variable {0:?} is locked")]
    Locked(String),
    /// `AttributeError`.
    #[error("global variable {0:?} does not exist")]
    Missing(String),
    /// RAFCON: only an error log and `False`.
    #[error("global variable {0:?} is not locked, thus cannot unlock it")]
    NotLocked(String),
    /// `KeyError`: unlocking a key that was never set.
    #[error("{0:?}")]
    NeverSet(String),
}

#[derive(Clone, Debug)]
struct Var {
    value: Value,
    data_type: Option<DataType>,
    per_reference: bool,
    /// The key of the lock a holder has now.
    access_key: Option<String>,
    /// RAFCON compat (spec 4.5): the key of the variable's last lock, which `unlock_variable` compares
    /// before anything else. `None` after an access without a held lock (RAFCON locks the variable
    /// internally for it, with a key nobody knows).
    last_key: Option<String>,
    /// Insertion order (`get_all_keys` lists keys as a Python dict does).
    order: u64,
}

/// Options of [`GlobalVariableManager::set_variable`].
#[derive(Clone, Debug, Default)]
pub struct SetOptions {
    /// Store the object itself (the variable becomes referenceable).
    pub per_reference: bool,
    pub access_key: Option<String>,
    pub data_type: Option<DataType>,
    /// The caller already checked the type against [`GlobalVariableManager::effective_type`] (a script
    /// host does that for objects only it can judge).
    pub type_checked: bool,
}

/// What changed, for observers (the server broadcasts these).
#[derive(Clone, Debug, PartialEq)]
pub enum GvmChangeKind {
    Set(Value),
    Deleted,
    Locked,
    Unlocked,
    /// All variables were removed.
    Cleared,
}

#[derive(Clone, Debug)]
pub struct GvmChange {
    pub seq: u64,
    pub key: String,
    pub kind: GvmChangeKind,
}

impl Sequenced for GvmChange {
    fn seq(&self) -> u64 {
        self.seq
    }
}

/// The global variable manager.
pub struct GlobalVariableManager {
    vars: Mutex<HashMap<String, Var>>,
    next_order: AtomicU64,
    /// Keys of deleted variables: RAFCON keeps their access key, so unlocking them is a wrong-key error.
    deleted: Mutex<HashSet<String>>,
    unlocked: Condvar,
    changes: Arc<Bus<GvmChange>>,
}

impl Default for GlobalVariableManager {
    fn default() -> Self {
        GlobalVariableManager::new()
    }
}

/// Ten random letters `A–Z`, RAFCON's access key format.
fn new_access_key() -> String {
    (0..10).map(|_| fastrand::char('A'..='Z')).collect()
}

/// RAFCON compat (spec 4.5): the check passes if the value is `None`, the effective type is `NoneType`,
/// or the effective type is the value's type or a single-inheritance descendant of it. `None` when the
/// value's type is one only the script host can judge.
pub fn gvm_type_accepts(effective: &DataType, value: &Value) -> Option<bool> {
    if value.is_none() || effective.name() == "NoneType" {
        return Some(true);
    }
    let own = value.python_type_name();
    if effective.name() == own {
        return Some(true);
    }
    // bool is the only builtin descendant of another builtin the model knows (bool → int).
    if effective.name() == "bool" && own == "int" {
        return Some(true);
    }
    if matches!(value, Value::Opaque(_)) && !DataType::new(&own).is_builtin() {
        return None;
    }
    Some(false)
}

impl GlobalVariableManager {
    pub fn new() -> GlobalVariableManager {
        GlobalVariableManager {
            vars: Mutex::new(HashMap::new()),
            next_order: AtomicU64::new(0),
            deleted: Mutex::new(HashSet::new()),
            unlocked: Condvar::new(),
            changes: Arc::new(Bus::new(4096)),
        }
    }

    fn vars(&self) -> MutexGuard<'_, HashMap<String, Var>> {
        lock(&self.vars)
    }

    fn changed(&self, key: &str, kind: GvmChangeKind) {
        self.changes.publish_with(|seq| GvmChange { seq, key: key.to_string(), kind });
    }

    /// Change notifications (a bounded stream; see [`Bus`]).
    pub fn changes(&self) -> &Arc<Bus<GvmChange>> {
        &self.changes
    }

    /// What a variable written again keeps: its lock, and its order. An access without the held lock
    /// forgets the last key (RAFCON locks internally for it).
    fn kept_of(&self, g: &HashMap<String, Var>, key: &str) -> (Option<String>, Option<String>, u64) {
        match g.get(key) {
            Some(v) if v.access_key.is_some() => (v.access_key.clone(), v.last_key.clone(), v.order),
            Some(v) => (None, None, v.order),
            None => (None, None, self.next_order.fetch_add(1, Ordering::Relaxed)),
        }
    }

    /// Waits while `key` is locked with a key other than `access_key`; errors for a wrong key.
    fn wait_accessible<'a>(
        &'a self,
        mut g: MutexGuard<'a, HashMap<String, Var>>,
        key: &str,
        access_key: Option<&str>,
    ) -> Result<MutexGuard<'a, HashMap<String, Var>>, GvmError> {
        loop {
            match g.get(key).and_then(|v| v.access_key.as_deref()) {
                None => return Ok(g),
                Some(k) => match access_key {
                    Some(given) if given == k => return Ok(g),
                    Some(_) => return Err(GvmError::WrongAccessKey(key.to_string())),
                    None => {
                        g = self.unlocked.wait(g).unwrap_or_else(PoisonError::into_inner);
                    }
                },
            }
        }
    }

    /// The type a value set now would be checked against: `data_type` if given, else the variable's type.
    pub fn effective_type(&self, key: &str, data_type: Option<&DataType>) -> DataType {
        if let Some(t) = data_type {
            return t.clone();
        }
        self.vars().get(key).and_then(|v| v.data_type.clone()).unwrap_or_else(DataType::none_type)
    }

    /// Creates or overwrites a variable (spec 4.5 `set_variable`). Blocks while another holder has it
    /// locked and no access key is given.
    pub fn set_variable(&self, key: &str, value: Value, opts: SetOptions) -> Result<(), GvmError> {
        let g = self.vars();
        let mut g = self.wait_accessible(g, key, opts.access_key.as_deref())?;
        let existing_type = g.get(key).and_then(|v| v.data_type.clone());
        let effective = opts.data_type.clone().or(existing_type).unwrap_or_else(DataType::none_type);
        if !opts.type_checked && gvm_type_accepts(&effective, &value) == Some(false) {
            return Err(GvmError::WrongType {
                key: key.to_string(),
                value_type: value.python_type_name(),
                data_type: effective.name().to_string(),
            });
        }
        let (access_key, last_key, order) = self.kept_of(&g, key);
        let var = Var {
            value: value.clone(),
            data_type: Some(effective),
            per_reference: opts.per_reference,
            access_key,
            last_key,
            order,
        };
        let old = g.insert(key.to_string(), var);
        drop(g);
        lock(&self.deleted).remove(key);
        // Dropped outside the lock: releasing a script object may run the script's code.
        drop(old);
        self.changed(key, GvmChangeKind::Set(value));
        Ok(())
    }

    /// Reads a variable (spec 4.5 `get_variable`): `Ok(None)` if it does not exist. `per_reference`:
    /// `Some(true)` requires a referenceable variable. The returned flag tells whether the value is the
    /// stored object itself (referenceable and not asked for a copy) or must be copied by the caller.
    pub fn get_variable(
        &self,
        key: &str,
        per_reference: Option<bool>,
        access_key: Option<&str>,
    ) -> Result<Option<(Value, bool)>, GvmError> {
        let g = self.vars();
        let mut g = self.wait_accessible(g, key, access_key)?;
        let Some(var) = g.get_mut(key) else { return Ok(None) };
        if var.access_key.is_none() {
            var.last_key = None;
        }
        if var.per_reference {
            Ok(Some((var.value.clone(), per_reference != Some(false))))
        } else if per_reference == Some(true) {
            Err(GvmError::NotReferenceable(key.to_string()))
        } else {
            Ok(Some((var.value.clone(), false)))
        }
    }

    /// A shortcut for Rust callers: the value, or `None` if missing.
    pub fn get(&self, key: &str) -> Option<Value> {
        self.vars().get(key).map(|v| v.value.clone())
    }

    /// A shortcut for Rust callers: sets an untyped variable by value, ignoring locks held by others.
    pub fn set(&self, key: &str, value: Value) {
        let old = {
            let mut g = self.vars();
            let data_type = g.get(key).and_then(|v| v.data_type.clone());
            let (access_key, last_key, order) = self.kept_of(&g, key);
            let var = Var { value: value.clone(), data_type, per_reference: false, access_key, last_key, order };
            g.insert(key.to_string(), var)
        };
        drop(old);
        lock(&self.deleted).remove(key);
        self.changed(key, GvmChangeKind::Set(value));
    }

    pub fn variable_exists(&self, key: &str) -> bool {
        self.vars().contains_key(key)
    }

    pub fn delete_variable(&self, key: &str) -> Result<(), GvmError> {
        let old = {
            let mut g = self.vars();
            match g.get(key) {
                None => return Err(GvmError::Missing(key.to_string())),
                Some(v) if v.access_key.is_some() => return Err(GvmError::Locked(key.to_string())),
                Some(_) => g.remove(key),
            }
        };
        drop(old);
        lock(&self.deleted).insert(key.to_string());
        self.changed(key, GvmChangeKind::Deleted);
        Ok(())
    }

    /// Locks a variable and returns the new access key. `Ok(None)`: missing, or already locked and not
    /// blocking (RAFCON logs and returns `False`). Blocking waits at most `timeout` (forever if `None`).
    pub fn lock_variable(&self, key: &str, block: bool, timeout: Option<Duration>) -> Option<String> {
        let deadline = timeout.map(|t| Instant::now() + t);
        let mut g = self.vars();
        loop {
            match g.get_mut(key) {
                None => return None,
                Some(v) if v.access_key.is_none() => {
                    let k = new_access_key();
                    v.access_key = Some(k.clone());
                    v.last_key = Some(k.clone());
                    drop(g);
                    self.changed(key, GvmChangeKind::Locked);
                    return Some(k);
                }
                Some(_) if !block => return None,
                Some(_) => match deadline {
                    None => g = self.unlocked.wait(g).unwrap_or_else(PoisonError::into_inner),
                    Some(d) => {
                        let now = Instant::now();
                        if now >= d {
                            return None;
                        }
                        g = self.unlocked.wait_timeout(g, d - now).unwrap_or_else(PoisonError::into_inner).0;
                    }
                },
            }
        }
    }

    /// Unlocks a variable; `force` unlocks whatever the key. RAFCON compat (spec 4.5): a key never set is
    /// [`GvmError::NeverSet`]; then the key is compared with the variable's last lock key (a deleted
    /// variable's is unknown) before it is checked whether the variable is locked at all.
    pub fn unlock_variable(&self, key: &str, access_key: &str, force: bool) -> Result<(), GvmError> {
        let mut g = self.vars();
        let Some(v) = g.get_mut(key) else {
            return Err(match (lock(&self.deleted).contains(key), force) {
                (false, _) => GvmError::NeverSet(key.to_string()),
                (true, false) => GvmError::WrongAccessKey(key.to_string()),
                (true, true) => GvmError::Missing(key.to_string()),
            });
        };
        if !force && v.last_key.as_deref() != Some(access_key) {
            return Err(GvmError::WrongAccessKey(key.to_string()));
        }
        if v.access_key.is_none() {
            return Err(GvmError::NotLocked(key.to_string()));
        }
        v.access_key = None;
        drop(g);
        self.unlocked.notify_all();
        self.changed(key, GvmChangeKind::Unlocked);
        Ok(())
    }

    pub fn is_locked(&self, key: &str) -> bool {
        self.vars().get(key).is_some_and(|v| v.access_key.is_some())
    }

    /// Every key, in the order the variables were created (a Python dict's order, as in RAFCON).
    pub fn get_all_keys(&self) -> Vec<String> {
        let g = self.vars();
        let mut keys: Vec<(u64, &String)> = g.iter().map(|(k, v)| (v.order, k)).collect();
        keys.sort_unstable();
        keys.into_iter().map(|(_, k)| k.clone()).collect()
    }

    /// RAFCON compat (spec 4.5, 8.20): despite the name, every key that *contains* `s`.
    pub fn get_all_keys_starting_with(&self, s: &str) -> Vec<String> {
        self.get_all_keys().into_iter().filter(|k| k.contains(s)).collect()
    }

    pub fn get_data_type(&self, key: &str) -> Option<DataType> {
        self.vars().get(key).and_then(|v| v.data_type.clone())
    }

    pub fn is_referenceable(&self, key: &str) -> bool {
        self.vars().get(key).is_some_and(|v| v.per_reference)
    }

    /// Every variable and its value, sorted by key.
    pub fn snapshot(&self) -> Vec<(String, Value)> {
        let mut all: Vec<(String, Value)> = self.vars().iter().map(|(k, v)| (k.clone(), v.value.clone())).collect();
        all.sort_by(|a, b| a.0.cmp(&b.0));
        all
    }

    /// Removes every variable (RAFCON's `reset` / `destroy_all_variables`), locked ones included.
    pub fn clear(&self) {
        let old = std::mem::take(&mut *self.vars());
        drop(old);
        lock(&self.deleted).clear();
        self.unlocked.notify_all();
        self.changed("", GvmChangeKind::Cleared);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_variable_created_with_a_type_rejects_other_types_later() {
        let gvm = GlobalVariableManager::new();
        let int = SetOptions { data_type: Some(DataType::new("int")), ..Default::default() };
        gvm.set_variable("n", Value::Int(1), int).unwrap();
        let err = gvm.set_variable("n", Value::str("x"), SetOptions::default()).unwrap_err();
        assert!(matches!(err, GvmError::WrongType { .. }));
        gvm.set_variable("n", Value::None, SetOptions::default()).unwrap();
        gvm.set_variable("free", Value::str("x"), SetOptions::default()).unwrap();
        gvm.set_variable("free", Value::Int(2), SetOptions::default()).unwrap();
        assert_eq!(gvm.get("free"), Some(Value::Int(2)));
    }

    #[test]
    fn locks_need_the_right_access_key() {
        let gvm = GlobalVariableManager::new();
        gvm.set("x", Value::Int(1));
        let key = gvm.lock_variable("x", false, None).unwrap();
        assert_eq!(key.len(), 10);
        assert!(gvm.lock_variable("x", false, None).is_none());
        let wrong = SetOptions { access_key: Some("WRONGWRONG".into()), ..Default::default() };
        assert_eq!(gvm.set_variable("x", Value::Int(2), wrong), Err(GvmError::WrongAccessKey("x".into())));
        let right = SetOptions { access_key: Some(key.clone()), ..Default::default() };
        gvm.set_variable("x", Value::Int(3), right).unwrap();
        assert!(gvm.is_locked("x"));
        assert_eq!(gvm.delete_variable("x"), Err(GvmError::Locked("x".into())));
        gvm.unlock_variable("x", &key, false).unwrap();
        assert_eq!(gvm.unlock_variable("x", &key, false), Err(GvmError::NotLocked("x".into())));
        gvm.delete_variable("x").unwrap();
        assert_eq!(gvm.delete_variable("x"), Err(GvmError::Missing("x".into())));
    }

    #[test]
    fn unlocking_checks_a_never_set_key_then_the_key_then_the_lock() {
        let gvm = GlobalVariableManager::new();
        assert_eq!(gvm.unlock_variable("never", "K", false), Err(GvmError::NeverSet("never".into())));
        gvm.set("x", Value::Int(1));
        // not locked, but the key is wrong: the key is checked first
        assert_eq!(gvm.unlock_variable("x", "WRONGWRONG", false), Err(GvmError::WrongAccessKey("x".into())));
        let key = gvm.lock_variable("x", false, None).unwrap();
        gvm.unlock_variable("x", &key, false).unwrap();
        assert_eq!(gvm.unlock_variable("x", &key, false), Err(GvmError::NotLocked("x".into())));
        // a read without the lock is an internal lock with a key nobody knows
        gvm.get_variable("x", None, None).unwrap();
        assert_eq!(gvm.unlock_variable("x", &key, false), Err(GvmError::WrongAccessKey("x".into())));
        assert_eq!(gvm.unlock_variable("x", "ANY", true), Err(GvmError::NotLocked("x".into())));
        gvm.delete_variable("x").unwrap();
        assert_eq!(gvm.unlock_variable("x", &key, false), Err(GvmError::WrongAccessKey("x".into())));
        assert_eq!(gvm.unlock_variable("x", &key, true), Err(GvmError::Missing("x".into())));
    }

    #[test]
    fn keys_are_listed_in_creation_order_and_overwriting_keeps_the_place() {
        let gvm = GlobalVariableManager::new();
        for k in ["zeta", "alpha", "mid"] {
            gvm.set(k, Value::Int(1));
        }
        gvm.set("zeta", Value::Int(2));
        gvm.set_variable("alpha", Value::Int(3), SetOptions::default()).unwrap();
        assert_eq!(gvm.get_all_keys(), ["zeta", "alpha", "mid"]);
        gvm.delete_variable("zeta").unwrap();
        gvm.set("zeta", Value::Int(4));
        assert_eq!(gvm.get_all_keys(), ["alpha", "mid", "zeta"]);
    }

    #[test]
    fn a_writer_without_key_waits_until_the_holder_unlocks() {
        let gvm = Arc::new(GlobalVariableManager::new());
        gvm.set("x", Value::Int(1));
        let key = gvm.lock_variable("x", false, None).unwrap();
        let g = gvm.clone();
        let writer = std::thread::spawn(move || g.set_variable("x", Value::Int(2), SetOptions::default()));
        std::thread::sleep(Duration::from_millis(30));
        assert_eq!(gvm.get("x"), Some(Value::Int(1)));
        gvm.unlock_variable("x", &key, false).unwrap();
        writer.join().unwrap().unwrap();
        assert_eq!(gvm.get("x"), Some(Value::Int(2)));
    }

    #[test]
    fn key_queries_match_substrings_and_report_references() {
        let gvm = GlobalVariableManager::new();
        gvm.set("robot_pose", Value::Int(1));
        gvm.set("pose_of_ball", Value::Int(2));
        gvm.set("other", Value::Int(3));
        assert_eq!(gvm.get_all_keys_starting_with("pose"), ["robot_pose", "pose_of_ball"]);
        let by_ref = SetOptions { per_reference: true, ..Default::default() };
        gvm.set_variable("obj", Value::Int(5), by_ref).unwrap();
        assert_eq!(gvm.get_variable("obj", None, None).unwrap(), Some((Value::Int(5), true)));
        assert_eq!(gvm.get_variable("obj", Some(false), None).unwrap(), Some((Value::Int(5), false)));
        assert_eq!(gvm.get_variable("other", Some(true), None), Err(GvmError::NotReferenceable("other".into())));
        assert_eq!(gvm.get_variable("nope", None, None), Ok(None));
    }

    #[test]
    fn changes_are_reported_in_order() {
        let gvm = GlobalVariableManager::new();
        let mut sub = gvm.changes().subscribe(0);
        gvm.set("a", Value::Int(1));
        gvm.delete_variable("a").unwrap();
        let kinds: Vec<GvmChangeKind> = sub.drain().unwrap().iter().map(|c| c.kind.clone()).collect();
        assert_eq!(kinds, [GvmChangeKind::Set(Value::Int(1)), GvmChangeKind::Deleted]);
    }
}
