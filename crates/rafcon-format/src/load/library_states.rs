//! Library states while loading (spec 1.5, 2.9, 2.10): each library loaded once per [`Loader`] and attached
//! to the states that use it, their runtime values repaired against the library's ports, and the ports a
//! missing library must have for its parent's data flows.

use super::{LibraryLoad, Loader, Node};
use rafcon_model::{
    DataPort, DataPortId, DataType, LibraryState, PortKind, Severity, State, StateId, StateKind, Value,
    value::convert_default,
};
use rafcon_model::{Diagnostic, StatePath};
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// RAFCON compat (spec 1.5): the runtime values of library state `state_id` (`state_name`), which uses
/// library `reference` with `content`, made to fit the library's ports; what was repaired, as diagnostics
/// (severity, code, message).
fn repair_runtime_values(
    lib: &mut LibraryState,
    content: &State,
    state_id: &StateId,
    state_name: &str,
    reference: &str,
) -> Vec<(Severity, &'static str, String)> {
    let mut out = Vec::new();
    for (kind, ports, values, flags) in [
        (
            PortKind::Input,
            &content.input_data_ports,
            &mut lib.input_data_port_runtime_values,
            &mut lib.use_runtime_value_input_data_ports,
        ),
        (
            PortKind::Output,
            &content.output_data_ports,
            &mut lib.output_data_port_runtime_values,
            &mut lib.use_runtime_value_output_data_ports,
        ),
    ] {
        // RAFCON compat (spec 1.5): missing entries are created, unconvertible strings reset, entries of
        // ports the library no longer has dropped.
        for p in ports.values() {
            match values.get(&p.id) {
                None => {
                    values.insert(p.id, p.default_value.clone());
                    flags.insert(p.id, true);
                }
                Some(Value::Str(s)) => {
                    let converted = convert_default(s, &p.data_type);
                    match converted {
                        Ok(v) => {
                            values.insert(p.id, v);
                        }
                        Err(e) => {
                            out.push((
                                rafcon_model::Severity::Warning,
                                "runtime-value-invalid",
                                format!("runtime value of {} {:?} of library state {state_id} ({state_name:?}): {e}; the library default is used", kind.label(), p.name),
                            ));
                            values.insert(p.id, p.default_value.clone());
                            flags.insert(p.id, true);
                        }
                    }
                }
                Some(_) => {}
            }
            flags.entry(p.id).or_insert(true);
        }
        // RAFCON compat (spec 1.5): a use flag of a port the library does not have is deleted with its
        // runtime value, which fails when there is none.
        for id in flags.keys().filter(|id| !ports.contains_key(id) && !values.contains_key(id)) {
            out.push((
                rafcon_model::Severity::Error,
                "runtime-value-invalid",
                format!(
                    "library state {state_id} ({state_name:?}) has a use flag for {} {id}, which library {reference} does not have, and no runtime value for it (RAFCON fails with a KeyError)",
                    kind.label()
                ),
            ));
        }
        let gone: Vec<DataPortId> = values
            .keys()
            .chain(flags.keys())
            .filter(|id| !ports.contains_key(id))
            .copied()
            .collect::<HashSet<_>>()
            .into_iter()
            .collect();
        let mut gone = gone;
        gone.sort();
        for id in gone {
            values.remove(&id);
            flags.remove(&id);
            out.push((
                rafcon_model::Severity::Warning,
                "library-port-removed",
                format!(
                    "library state {state_id} ({state_name:?}) has a runtime value for {} {id}, which library {reference} no longer has; it is dropped",
                    kind.label()
                ),
            ));
        }
    }
    out
}

impl Loader {
    /// The library at `folder` (`canon`), loaded once per loader: its diagnostics go into `node`, renamed
    /// to the library state at `path` that uses it as `reference`.
    fn library_load(
        &self,
        folder: &Path,
        canon: &Path,
        library_chain: &[PathBuf],
        path: &StatePath,
        reference: &str,
        node: &mut Node,
    ) -> LibraryLoad {
        if let Some(l) = self.cache.lock().ok().and_then(|c| c.get(canon).cloned()) {
            return l;
        }
        let mut chain = library_chain.to_vec();
        chain.push(canon.to_path_buf());
        let loaded = self.load_machine(folder, &chain);
        let errors = loaded.diagnostics.iter().filter(|d| d.is_error()).count();
        // Diagnostics from inside the library name the state under the library state.
        let under = |p: &StatePath| {
            let mut ids = path.ids().to_vec();
            ids.extend_from_slice(p.ids());
            StatePath(ids)
        };
        for mut d in loaded.diagnostics {
            d.message = format!("in library {reference}: {}", d.message);
            d.state_path = Some(d.state_path.as_ref().map_or_else(|| path.clone(), under));
            d.state_names = None;
            node.diags.push(d);
        }
        let folders = Arc::new(loaded.folders.into_iter().collect::<Vec<_>>());
        let l = match loaded.machine {
            Some(sm) => {
                LibraryLoad { content: Some(sm.root.clone()), version: sm.version.clone(), folders, error: None }
            }
            None => LibraryLoad {
                content: None,
                version: None,
                folders,
                error: Some(format!("library {reference} could not be loaded ({errors} errors)")),
            },
        };
        if let Ok(mut c) = self.cache.lock() {
            c.insert(canon.to_path_buf(), l.clone());
        }
        l
    }

    /// Attaches a library's content to a library state and repairs its runtime values (spec 1.5, 2.9).
    pub(super) fn resolve_library(
        &self,
        state: &mut State,
        path: &StatePath,
        core: &Path,
        library_chain: &[PathBuf],
        node: &mut Node,
    ) {
        let Some(lib) = state.library() else { return };
        let reference = lib.reference();
        let diag = |severity: rafcon_model::Severity, code: &str, msg: String| {
            Diagnostic::new(severity, code, msg).at(path).in_file(core)
        };
        let folder = match self.libraries.resolve(&lib.library_path, &lib.library_name) {
            Ok(f) => f,
            Err(why) => {
                node.diags.push(diag(
                    rafcon_model::Severity::Error,
                    "library-missing",
                    format!(
                        "library state {} ({:?}) uses library {reference}, which cannot be found: {why}",
                        state.id, state.name
                    ),
                ));
                return;
            }
        };
        let canon = std::fs::canonicalize(&folder).unwrap_or(folder.clone());
        if library_chain.contains(&canon) {
            let mut chain: Vec<String> = library_chain.iter().map(|p| p.display().to_string()).collect();
            chain.push(canon.display().to_string());
            node.diags.push(diag(
                rafcon_model::Severity::Error,
                "library-cycle",
                format!(
                    "library {reference} used by {} ({:?}) includes itself: {}",
                    state.id,
                    state.name,
                    chain.join(" -> ")
                ),
            ));
            return;
        }
        let load = self.library_load(&folder, &canon, library_chain, path, &reference, node);
        node.folders.extend(load.folders.iter().map(|(p, f)| {
            // Library contents appear under the library state's path.
            let mut ids = path.ids().to_vec();
            ids.extend_from_slice(p.ids());
            (StatePath(ids), f.clone())
        }));
        let Some(content) = load.content else {
            if let Some(e) = load.error {
                node.diags.push(diag(rafcon_model::Severity::Error, "library-missing", e));
            }
            return;
        };
        let lib_version = load.version.filter(|v| v != "None");
        let state_version = state.library().and_then(|l| l.version.clone());
        if let Some(v) = &lib_version
            && state_version.as_deref() != Some(v.as_str())
        {
            node.diags.push(diag(
                rafcon_model::Severity::Error,
                "library-version-mismatch",
                format!(
                    "library state {} ({:?}) expects version {:?} of library {reference}, which has version {v:?}",
                    state.id,
                    state.name,
                    state_version.unwrap_or_default()
                ),
            ));
        }
        state.outcomes = content.outcomes.clone();
        state.input_data_ports = content.input_data_ports.clone();
        state.output_data_ports = content.output_data_ports.clone();
        let (state_id, state_name) = (state.id.clone(), state.name.clone());
        let Some(lib) = state.library_mut() else { return };
        for (severity, code, message) in repair_runtime_values(lib, &content, &state_id, &state_name, &reference) {
            node.diags.push(diag(severity, code, message));
        }
        lib.content = Some(content);
    }

    /// RAFCON compat (spec 2.10 step 4): a library state whose library is missing gets the ports its parent's
    /// data flows use, so that the rest of the machine stays consistent.
    pub(super) fn fabricate_missing_library_ports(container: &mut State) {
        let own = container.id.clone();
        let Some(c) = container.container_mut() else { return };
        let flows: Vec<_> = c.data_flows.values().cloned().collect();
        let lookup = |c: &rafcon_model::Container, s: &StateId, k: DataPortId| -> Option<DataPort> {
            if *s == own {
                return None;
            }
            c.states.get(s).and_then(|st| st.port(k)).map(|(_, p)| p.clone())
        };
        let mut additions: Vec<(StateId, PortKind, DataPort)> = Vec::new();
        for f in &flows {
            for (lib_side, key, other, other_key, kind) in [
                (&f.to_state, f.to_key, &f.from_state, f.from_key, PortKind::Input),
                (&f.from_state, f.from_key, &f.to_state, f.to_key, PortKind::Output),
            ] {
                let Some(st) = c.states.get(lib_side) else { continue };
                let missing = matches!(&st.kind, StateKind::Library(l) if l.content.is_none());
                if !missing || st.ports(kind).is_some_and(|m| m.contains_key(&key)) {
                    continue;
                }
                let proto = lookup(c, other, other_key);
                let (data_type, default_value) =
                    proto.map(|p| (p.data_type, p.default_value)).unwrap_or((DataType::new("int"), Value::None));
                let prefix = if kind == PortKind::Input { "input" } else { "output" };
                additions.push((
                    lib_side.clone(),
                    kind,
                    DataPort { id: key, name: format!("{prefix}_{}", key.0), data_type, default_value },
                ));
            }
        }
        for (id, kind, port) in additions {
            if let Some(st) = c.states.get_mut(&id) {
                let st = Arc::make_mut(st);
                if let Some(m) = st.ports_mut(kind) {
                    m.entry(port.id).or_insert(port);
                }
            }
        }
    }
}
