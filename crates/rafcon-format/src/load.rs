//! Loading a state machine folder (spec 2.10): the flat layout and the older nested ones, libraries
//! resolved and cached, every problem reported as a diagnostic naming file and state path — never a panic.

use crate::classes::is_pep440_version;
use crate::core_data::{Reader, decode_state, state_id_of};
use crate::library::{LibraryLookupError, LibraryPaths};

mod files;
mod library_states;

use files::{Listing, header_string, not_a_file, read_json, read_optional_json, read_text};
use rafcon_model::{Diagnostic, Json, State, StateId, StateKind, StateMachine, StatePath, Value, check_machine};
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Deeper folder nesting than this is refused (real machines have about 10 levels).
const MAX_DEPTH: usize = 128;

/// How the machine was laid out on disk.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// Since 2.2: the root state's files are in the machine folder.
    Flat,
    /// 0.x–2.1: `root_state_storage_id` names the root's sub-folder.
    RootStateStorageId,
    /// Very old: `root_state_id` names the root's sub-folder.
    RootStateId,
}

/// The result of loading: the machine (unless it could not be built at all) and everything noticed.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub machine: Option<StateMachine>,
    /// What reading the files showed, then the checks of the model ([`checked`]).
    pub diagnostics: Vec<Diagnostic>,
    /// How many of `diagnostics`, at their end, are checks of the model.
    pub checks: usize,
    /// The folder each state was read from (library contents included, under their paths in the library).
    pub folders: HashMap<StatePath, PathBuf>,
    pub layout: Layout,
    /// The machine folder.
    pub dir: PathBuf,
    /// Whether the folder holds a machine at all: a `statemachine.json` that is a JSON object. Without one
    /// there is nothing to check (`rafcon validate` exits 2).
    pub machine_found: bool,
}

impl Loaded {
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }

    /// The diagnostics of reading the files (a missing library, an unreadable file), without the checks of the
    /// model, which can be made again on the model alone.
    pub fn file_diagnostics(&self) -> &[Diagnostic] {
        &self.diagnostics[..self.diagnostics.len() - self.checks]
    }

    /// The machine, if it loaded without errors.
    pub fn into_result(self) -> Result<StateMachine, Vec<Diagnostic>> {
        if self.has_errors() {
            return Err(self.diagnostics);
        }
        self.machine.ok_or(self.diagnostics)
    }
}

/// The outcome of loading one library machine, shared by all its uses.
#[derive(Clone)]
struct LibraryLoad {
    content: Option<Arc<State>>,
    version: Option<String>,
    /// The folder of every state of the library, by its path in the library (each use of the library gets
    /// them under its own path: breakpoints are keyed by folder name).
    folders: Arc<Vec<(StatePath, PathBuf)>>,
    /// Why there is no content.
    error: Option<String>,
}

/// Loads machines; resolves library states against its library roots and caches each library once.
pub struct Loader {
    libraries: LibraryPaths,
    cache: Mutex<HashMap<PathBuf, LibraryLoad>>,
    /// Config `LIBRARY_RECOVERY_MODE`: invalid transitions are dropped, default values of any type kept.
    recovery_mode: bool,
}

/// What one state folder produced.
struct Node {
    state: Option<State>,
    diags: Vec<Diagnostic>,
    folders: Vec<(StatePath, PathBuf)>,
}

impl Default for Loader {
    fn default() -> Self {
        Loader::new(LibraryPaths::new())
    }
}

impl Loader {
    pub fn new(libraries: LibraryPaths) -> Loader {
        Loader { libraries, cache: Mutex::new(HashMap::new()), recovery_mode: false }
    }

    /// With config `LIBRARY_RECOVERY_MODE` (spec 2.10, 3.3): an invalid transition is dropped with a warning
    /// instead of being an error, and a scoped variable's default of another type is kept with a warning.
    pub fn with_recovery_mode(mut self, on: bool) -> Loader {
        self.recovery_mode = on;
        self
    }

    pub fn libraries(&self) -> &LibraryPaths {
        &self.libraries
    }

    /// Forgets cached libraries (after a library changed on disk).
    pub fn clear_cache(&self) {
        if let Ok(mut c) = self.cache.lock() {
            c.clear();
        }
    }

    /// Loads the machine in `path` (the folder, or a file inside it).
    pub fn load(&self, path: &Path) -> Loaded {
        self.load_machine(path, &[])
    }

    /// The content (root state) and version of library `library_path/library_name` from this loader's
    /// library roots, for library states made at run time; an error names the library and its first error.
    pub fn library_content(
        &self,
        library_path: &str,
        library_name: &str,
    ) -> Result<(Arc<State>, Option<String>), LibraryLookupError> {
        let folder = self.libraries.resolve(library_path, library_name)?;
        let loaded = self.load(&folder);
        match loaded.machine {
            Some(sm) if !loaded.has_errors() => Ok((sm.root.clone(), sm.version.clone().filter(|v| v != "None"))),
            _ => {
                let why = loaded.diagnostics.iter().find(|d| d.is_error()).map(|d| d.to_string()).unwrap_or_default();
                Err(LibraryLookupError::NotLoadable { library: format!("{library_path}/{library_name}"), why })
            }
        }
    }

    fn load_machine(&self, path: &Path, library_chain: &[PathBuf]) -> Loaded {
        let dir =
            if path.is_file() { path.parent().map(Path::to_path_buf).unwrap_or_default() } else { path.to_path_buf() };
        let mut diags = Vec::new();
        let mut loaded = Loaded {
            machine: None,
            diagnostics: Vec::new(),
            checks: 0,
            folders: HashMap::new(),
            layout: Layout::Flat,
            dir: dir.clone(),
            machine_found: false,
        };
        if !dir.is_dir() {
            loaded.diagnostics.push(
                Diagnostic::error("folder-unreadable", format!("{} is not a readable folder", dir.display()))
                    .in_file(&dir),
            );
            return loaded;
        }
        let header_file = dir.join("statemachine.json");
        if header_file.exists() && !header_file.is_file() && !header_file.is_dir() {
            loaded.diagnostics.push(not_a_file(&header_file));
            return loaded;
        }
        if !header_file.is_file() {
            loaded.diagnostics.push(
                Diagnostic::error(
                    "not-a-state-machine",
                    format!("{} does not contain a state machine: statemachine.json is missing", dir.display()),
                )
                .in_file(&header_file),
            );
            return loaded;
        }
        let Some(header) = read_json(&header_file, &mut diags) else {
            loaded.diagnostics = diags;
            return loaded;
        };
        if !matches!(header, Json::Object(_)) {
            diags.push(
                Diagnostic::error(
                    "wrong-type",
                    format!("statemachine.json must hold an object, found {}", header.kind()),
                )
                .in_file(&header_file),
            );
            loaded.diagnostics = diags;
            return loaded;
        }
        loaded.machine_found = true;
        let creation_time = match header.get("creation_time") {
            Some(Json::Str(s)) => s.clone(),
            _ => {
                diags.push(
                    Diagnostic::error("header-invalid", "statemachine.json needs a creation_time string")
                        .in_file(&header_file),
                );
                String::new()
            }
        };
        let mut hr = Reader::new(&header_file);
        hr.decoder_problems(&header);
        diags.append(&mut hr.diags);
        // RAFCON compat (spec 2.4): `version` is read first, then `state_machine_version`; one is required.
        if header.get("version").is_none() && header.get("state_machine_version").is_none() {
            diags.push(
                Diagnostic::error("header-invalid", "statemachine.json needs a state_machine_version (it may be null)")
                    .in_file(&header_file),
            );
        }
        let version =
            header_string(&header, "version").or_else(|| header_string(&header, "state_machine_version")).flatten();
        // RAFCON compat (spec 2.4): a `used_rafcon_version` that is present must be a version (RAFCON parses it).
        let used_rafcon_version = match header.get("used_rafcon_version") {
            None => None,
            Some(Json::Str(v)) if is_pep440_version(v) => Some(v.clone()),
            Some(other) => {
                let shown = match other {
                    Json::Str(s) => format!("{s:?}"),
                    o => o.kind().to_string(),
                };
                diags.push(
                    Diagnostic::error(
                        "header-invalid",
                        format!(
                            "statemachine.json: used_rafcon_version must be a version like \"2.4.0\", found {shown} \
                             (rafcon save --force writes {})",
                            rafcon_model::RAFCON_FORMAT_VERSION
                        ),
                    )
                    .in_file(&header_file),
                );
                None
            }
        };
        let (root_dir, layout) = match (header.get("root_state_storage_id"), header.get("root_state_id")) {
            (Some(Json::Str(s)), _) => (dir.join(s), Layout::RootStateStorageId),
            (None, Some(Json::Str(s))) => (dir.join(s), Layout::RootStateId),
            (None, None) => (dir.clone(), Layout::Flat),
            _ => {
                diags.push(
                    Diagnostic::error("header-invalid", "root_state_storage_id / root_state_id must be a folder name")
                        .in_file(&header_file),
                );
                loaded.diagnostics = diags;
                return loaded;
            }
        };
        loaded.layout = layout;
        let canonical = std::fs::canonicalize(&root_dir).unwrap_or_else(|_| root_dir.clone());
        let node = self.load_state_dir(&root_dir, None, &[canonical], library_chain);
        diags.extend(node.diags);
        // How many diagnostics the files gave (without a machine there are no checks).
        let mut of_files = None;
        loaded.folders = node.folders.into_iter().collect();
        if let Some(root) = node.state {
            let sm_meta = dir.join("sm_meta_data.json");
            if sm_meta.exists() && !sm_meta.is_file() {
                diags.push(not_a_file(&sm_meta));
            }
            let meta = if layout == Layout::Flat && sm_meta.is_file() {
                read_optional_json(&sm_meta, &mut diags, Value::from_meta_json).unwrap_or_else(Value::empty_dict)
            } else {
                Value::empty_dict()
            };
            let sm = StateMachine { root: Arc::new(root), creation_time, version, used_rafcon_version, meta };
            // The files' diagnostics without duplicates first, so that removing duplicates later drops checks only.
            diags = dedup(diags);
            of_files = Some(diags.len());
            diags.extend(checked(&sm, &loaded.folders));
            for d in &mut diags {
                if let (Some(p), None) = (&d.state_path, &d.state_names)
                    && sm.state(p).is_ok()
                {
                    d.state_names = Some(sm.names_of(p));
                }
            }
            loaded.machine = Some(sm);
        }
        loaded.diagnostics = dedup(diags);
        loaded.checks = of_files.map_or(0, |n| loaded.diagnostics.len() - n);
        loaded
    }

    /// Loads one state folder and, for containers, its child folders (in parallel).
    fn load_state_dir(
        &self,
        dir: &Path,
        parent: Option<&StatePath>,
        ancestors: &[PathBuf],
        library_chain: &[PathBuf],
    ) -> Node {
        let mut node = Node { state: None, diags: Vec::new(), folders: Vec::new() };
        let listing = match Listing::read(dir) {
            Ok(l) => l,
            Err(e) => {
                let d =
                    Diagnostic::error("folder-unreadable", format!("cannot list {}: {e}", dir.display())).in_file(dir);
                node.diags.push(match parent {
                    Some(p) => d.at(p),
                    None => d,
                });
                return node;
            }
        };
        if listing.special(dir, "core_data.json", &mut node.diags) {
            return node;
        }
        let core = if listing.has("core_data.json") {
            dir.join("core_data.json")
        } else if listing.has("meta.json") {
            // Old machines named the core data file meta.json.
            dir.join("meta.json")
        } else {
            // A sub-folder without core data (e.g. `__pycache__`) is simply not a child state.
            if parent.is_none() {
                node.diags.push(
                    Diagnostic::error("core-data-missing", format!("{} has no core_data.json", dir.display()))
                        .in_file(dir.join("core_data.json")),
                );
            }
            return node;
        };
        let Some(json) = read_json(&core, &mut node.diags) else { return node };
        let mut r = Reader::new(&core);
        r.recovery = self.recovery_mode;
        // The state's path is known from its id even if the rest of the file is broken.
        let path = match (state_id_of(&json), parent) {
            (Some(id), Some(p)) => Some(p.child(&id)),
            (Some(id), None) => Some(StatePath::root(id)),
            (None, p) => p.cloned(),
        };
        let state = decode_state(json, &mut r, parent.is_none());
        for mut d in r.diags {
            d.state_path = d.state_path.or_else(|| path.clone());
            node.diags.push(d);
        }
        let (Some(mut state), Some(path)) = (state, path) else { return node };
        for name in ["script.py", "semantic_data.json", "meta_data.json"] {
            let mut found = Vec::new();
            listing.special(dir, name, &mut found);
            node.diags.extend(found.into_iter().map(|d| d.at(&path)));
        }
        if state.state_type().has_script() {
            let script = if listing.has("script.py") {
                read_text(&dir.join("script.py"), &mut node.diags).map(|s| Arc::<str>::from(s.as_str()))
            } else {
                None
            };
            if let StateKind::Execution { script: slot } | StateKind::Decider { script: slot } = &mut state.kind {
                *slot = script;
            }
        }
        if listing.has("semantic_data.json")
            && let Some(sem) = read_optional_json(&dir.join("semantic_data.json"), &mut node.diags, Value::from_json)
        {
            if matches!(sem, Value::Dict(_)) {
                state.semantic_data = sem;
            } else {
                node.diags.push(
                    Diagnostic::warning("semantic-data-invalid", "semantic_data.json must hold an object; ignored")
                        .in_file(dir.join("semantic_data.json"))
                        .at(&path),
                );
            }
        }
        if listing.has("meta_data.json")
            && let Some(meta) = read_optional_json(&dir.join("meta_data.json"), &mut node.diags, Value::from_meta_json)
        {
            state.meta = meta;
        }
        node.folders.push((path.clone(), dir.to_path_buf()));

        if state.container().is_some() {
            let subdirs = self.child_dirs(&listing, &path, ancestors, &mut node.diags);
            if ancestors.len() > MAX_DEPTH {
                node.diags.push(
                    Diagnostic::error("too-deep", format!("state folders nest deeper than {MAX_DEPTH} levels"))
                        .at(&path)
                        .in_file(dir),
                );
            } else {
                let children: Vec<Node> = subdirs
                    .par_iter()
                    .map(|(d, canon)| {
                        let mut anc = ancestors.to_vec();
                        anc.push(canon.clone());
                        self.load_state_dir(d, Some(&path), &anc, library_chain)
                    })
                    .collect();
                self.attach_children(&mut state, &path, children, &subdirs, &mut node);
                if self.recovery_mode {
                    drop_invalid_transitions(&mut state, &path, &core, &mut node);
                }
            }
        } else {
            let ignored: Vec<&PathBuf> =
                listing.dirs.iter().map(|(p, _, _)| p).filter(|p| p.join("core_data.json").is_file()).collect();
            if !ignored.is_empty() {
                node.diags.push(
                    Diagnostic::warning(
                        "children-ignored",
                        format!(
                            "{} state {} has child state folders, which are ignored",
                            state.state_type().class_name(),
                            state.id
                        ),
                    )
                    .at(&path)
                    .in_file(ignored[0]),
                );
            }
        }
        if matches!(state.kind, StateKind::Library(_)) {
            self.resolve_library(&mut state, &path, &core, library_chain, &mut node);
        }
        node.state = Some(state);
        node
    }

    fn attach_children(
        &self,
        state: &mut State,
        path: &StatePath,
        children: Vec<Node>,
        subdirs: &[(PathBuf, PathBuf)],
        node: &mut Node,
    ) {
        let own_id = state.id.clone();
        let mut placed: HashMap<StateId, PathBuf> = HashMap::new();
        let Some(c) = state.container_mut() else { return };
        for (child, (d, _)) in children.into_iter().zip(subdirs) {
            node.diags.extend(child.diags);
            node.folders.extend(child.folders);
            let Some(cs) = child.state else { continue };
            if cs.id == own_id {
                node.diags.push(
                    Diagnostic::error(
                        "state-id-clash",
                        format!("child folder {} has the id {} of its parent", d.display(), cs.id),
                    )
                    .at(path)
                    .in_file(d.join("core_data.json")),
                );
                continue;
            }
            if let Some(first) = placed.get(&cs.id) {
                node.diags.push(
                    Diagnostic::error(
                        "state-id-duplicate",
                        format!(
                            "folders {} and {} both hold state {}; the second is ignored",
                            first.display(),
                            d.display(),
                            cs.id
                        ),
                    )
                    .at(path)
                    .in_file(d.join("core_data.json")),
                );
                continue;
            }
            placed.insert(cs.id.clone(), d.clone());
            c.states.insert(cs.id.clone(), Arc::new(cs));
        }
        c.share_ids(&own_id);
        Self::fabricate_missing_library_ports(state);
    }

    /// Sub-folders that may hold a child state, sorted by name, each with its canonical path. Symlink
    /// loops become diagnostics.
    fn child_dirs(
        &self,
        listing: &Listing,
        path: &StatePath,
        ancestors: &[PathBuf],
        diags: &mut Vec<Diagnostic>,
    ) -> Vec<(PathBuf, PathBuf)> {
        let mut out = Vec::new();
        let parent_canon = ancestors.last().cloned().unwrap_or_default();
        for (p, name, is_symlink) in &listing.dirs {
            if name.to_str().is_none() {
                diags.push(
                    Diagnostic::warning(
                        "folder-name-not-utf8",
                        format!("folder name {name:?} is not valid UTF-8; it will be renamed when saved"),
                    )
                    .at(path)
                    .in_file(p),
                );
            }
            let canon = if *is_symlink {
                match std::fs::canonicalize(p) {
                    Ok(c) => c,
                    Err(e) => {
                        diags.push(
                            Diagnostic::error(
                                "folder-unreadable",
                                format!("cannot follow symlink {}: {e}", p.display()),
                            )
                            .at(path)
                            .in_file(p),
                        );
                        continue;
                    }
                }
            } else {
                parent_canon.join(name)
            };
            if ancestors.contains(&canon) {
                diags.push(
                    Diagnostic::error(
                        "symlink-loop",
                        format!("{} links back to an enclosing state folder; not followed", p.display()),
                    )
                    .at(path)
                    .in_file(p),
                );
                continue;
            }
            out.push((p.clone(), canon));
        }
        out
    }
}

/// RAFCON compat (spec 2.10, `LIBRARY_RECOVERY_MODE`): the transitions of a container that break a rule of
/// spec 3.2 are dropped, each with a warning, so that the machine loads (and saves) without them.
fn drop_invalid_transitions(state: &mut State, path: &StatePath, core: &Path, node: &mut Node) {
    let mut found = Vec::new();
    rafcon_model::rules::check_state(state, path, &mut found);
    let name = state.name.clone();
    let Some(c) = state.container_mut() else { return };
    for d in found {
        if let (true, Some(rafcon_model::Element::Transition(id))) = (d.is_error(), &d.element)
            && c.transitions.remove(id).is_some()
        {
            node.diags.push(
                Diagnostic::warning(
                    "transition-dropped",
                    format!("{} (LIBRARY_RECOVERY_MODE: transition {id} of {name:?} is dropped)", d.message),
                )
                .at(path)
                .on(rafcon_model::Element::Transition(*id))
                .in_file(core),
            );
        }
    }
}

fn dedup(diags: Vec<Diagnostic>) -> Vec<Diagnostic> {
    let mut seen = HashSet::new();
    diags.into_iter().filter(|d| seen.insert((d.code.clone(), d.message.clone(), d.file.clone()))).collect()
}

/// Loads a machine without library roots.
pub fn load(path: &Path) -> Loaded {
    Loader::default().load(path)
}

/// The checks of a machine's model (`check_machine`), each naming the file of its state in `folders`: the
/// script for script problems, `core_data.json` for the others.
pub fn checked(sm: &StateMachine, folders: &HashMap<StatePath, PathBuf>) -> Vec<Diagnostic> {
    let mut out = check_machine(sm);
    for d in &mut out {
        if let Some(folder) = d.state_path.as_ref().and_then(|p| folders.get(p)) {
            let file = if d.code.starts_with("script-") { "script.py" } else { "core_data.json" };
            d.file = Some(folder.join(file));
        }
    }
    out
}
