//! Library roots (spec 2.9): the roots a [`Config`]'s `LIBRARY_PATHS`, `RAFCON_LIBRARY_PATH` and
//! `--library-path NAME=DIR` mount; how `library_path`/`library_name` resolve to folders; the library tree.

use crate::config::{Config, LibraryRoot, rafcon_lib_path};
use rafcon_model::Diagnostic;
use std::path::{Path, PathBuf};

/// Why a library reference (`library_path`, `library_name`) names no library folder.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LibraryLookupError {
    #[error("library_path {0:?} is malformed")]
    MalformedPath(String),
    #[error("library_name {0:?} is malformed")]
    MalformedName(String),
    #[error("library_path {library_path:?} may not contain {part:?}")]
    RelativePart { library_path: String, part: String },
    #[error(
        "library root {key:?} is not mounted (mounted: {mounted}); give it with --library-path {key}=DIR, RAFCON_LIBRARY_PATH or LIBRARY_PATHS in --config"
    )]
    NotMounted { key: String, mounted: String },
    /// `holds` names the libraries the category does hold ("; generic holds wait, ..."), or is empty.
    #[error("library {library} not found: no state machine in {folder}{holds}")]
    NotFound { library: String, folder: String, holds: String },
    /// The folder is there, but the machine in it does not load; `why` is its first error.
    #[error("library {library} could not be loaded: {why}")]
    NotLoadable { library: String, why: String },
}

/// The mounted library roots: root key → folder.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LibraryPaths {
    roots: Vec<(String, PathBuf)>,
}

/// One library found in the library roots.
#[derive(Clone, Debug, PartialEq)]
pub struct LibraryEntry {
    /// `library_path` of a library state using it: `<root key>[/<category>/…]`.
    pub library_path: String,
    /// `library_name`: the library's folder name.
    pub library_name: String,
    pub folder: PathBuf,
}

impl LibraryPaths {
    pub fn new() -> LibraryPaths {
        LibraryPaths::default()
    }

    /// Builds the roots as RAFCON does: config `LIBRARY_PATHS` (the built-in default if the config does not
    /// set it, and also if none of its folders exists), then `RAFCON_LIBRARY_PATH` (`:`-separated, key =
    /// last path component), then explicit `NAME=DIR` pairs; later sources override earlier keys. Missing
    /// folders are skipped with a warning that says what to set. `None`: no config roots at all.
    pub fn from_sources(
        config: Option<&Config>,
        env: Option<&str>,
        explicit: &[(String, PathBuf)],
    ) -> (LibraryPaths, Vec<Diagnostic>) {
        let mut lp = LibraryPaths::new();
        let mut diags = Vec::new();
        let missing = |key: &str, origin: &str, dir: &Path, hint: &str| {
            Diagnostic::warning(
                "library-root-missing",
                format!("library root {key:?} from {origin} does not exist: {}{hint}; skipped", dir.display()),
            )
        };
        if let Some(c) = config {
            let origin = c.file.as_ref().map_or("the built-in config".to_string(), |f| f.display().to_string());
            let configured = c.library_paths.clone().unwrap_or_else(|| c.default_library_paths());
            let mut mounted = 0;
            // Roots under RAFCON_LIB_PATH that rafcon-rs does not ship (RAFCON's examples): one warning.
            let mut not_shipped = Vec::new();
            for root in &configured {
                match existing_dir(&root.folder) {
                    Some(abs) => {
                        lp.mount(&root.key, abs);
                        mounted += 1;
                    }
                    None if root.default_lib_path && root.unset.is_empty() => {
                        not_shipped.push(format!("{:?}", root.key))
                    }
                    None => diags.push(missing(&root.key, &origin, &root.folder, &root.hint())),
                }
            }
            if !not_shipped.is_empty() {
                diags.push(Diagnostic::warning(
                    "library-root-missing",
                    format!(
                        "library roots {} from {origin} are not among rafcon-rs's libraries ({}: RAFCON_LIB_PATH is not set); skipped. Set RAFCON_LIB_PATH to RAFCON's share/rafcon/libraries folder to use RAFCON's",
                        not_shipped.join(", "),
                        rafcon_lib_path().unwrap_or_default()
                    ),
                ));
            }
            // RAFCON compat: spec 2.9 (all configured folders missing: the built-in default is used).
            if mounted == 0 && !configured.is_empty() && c.library_paths.is_some() {
                let defaults = c.default_library_paths();
                let names: Vec<String> = defaults.iter().map(|r| format!("{}: {}", r.key, r.written)).collect();
                diags.push(Diagnostic::warning(
                    "library-root-missing",
                    format!(
                        "none of the LIBRARY_PATHS of {origin} exists; using the built-in default ({})",
                        names.join(", ")
                    ),
                ));
                for root in &defaults {
                    match existing_dir(&root.folder) {
                        Some(abs) => lp.mount(&root.key, abs),
                        None => diags.push(missing(&root.key, "the built-in config", &root.folder, &root.hint())),
                    }
                }
            }
        }
        if let Some(env) = env {
            let dir_of_config = config.and_then(Config::folder);
            for part in env.split(':').filter(|p| !p.trim().is_empty()) {
                let root = LibraryRoot::new("", part, dir_of_config.as_deref());
                let key = root.folder.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
                match existing_dir(&root.folder) {
                    Some(abs) => lp.mount(&key, abs),
                    None => diags.push(missing(&key, "RAFCON_LIBRARY_PATH", &root.folder, &root.hint())),
                }
            }
        }
        for (k, d) in explicit {
            match existing_dir(d) {
                Some(abs) => lp.mount(k, abs),
                None => diags.push(missing(k, "--library-path", d, "")),
            }
        }
        (lp, diags)
    }

    /// Mounts (or re-mounts) a root key.
    pub fn mount(&mut self, key: &str, dir: PathBuf) {
        if let Some(slot) = self.roots.iter_mut().find(|(k, _)| k == key) {
            slot.1 = dir;
        } else {
            self.roots.push((key.to_string(), dir));
        }
    }

    pub fn roots(&self) -> &[(String, PathBuf)] {
        &self.roots
    }

    pub fn is_empty(&self) -> bool {
        self.roots.is_empty()
    }

    /// The folder of `library_path`/`library_name`, or why there is none.
    pub fn resolve(&self, library_path: &str, library_name: &str) -> Result<PathBuf, LibraryLookupError> {
        if library_path.starts_with('/')
            || library_path.ends_with('/')
            || library_path.contains("//")
            || library_path.is_empty()
        {
            return Err(LibraryLookupError::MalformedPath(library_path.to_string()));
        }
        if library_name.is_empty() || library_name.contains('/') || library_name == ".." || library_name == "." {
            return Err(LibraryLookupError::MalformedName(library_name.to_string()));
        }
        let mut parts = library_path.split('/');
        let key = parts.next().unwrap_or_default();
        let Some((_, root)) = self.roots.iter().find(|(k, _)| k == key) else {
            let known: Vec<&str> = self.roots.iter().map(|(k, _)| k.as_str()).collect();
            return Err(LibraryLookupError::NotMounted {
                key: key.to_string(),
                mounted: if known.is_empty() { "none".to_string() } else { known.join(", ") },
            });
        };
        let mut dir = root.clone();
        for p in parts {
            if p == ".." || p == "." {
                return Err(LibraryLookupError::RelativePart {
                    library_path: library_path.to_string(),
                    part: p.to_string(),
                });
            }
            dir.push(p);
        }
        dir.push(library_name);
        if dir.join("statemachine.json").is_file() {
            return Ok(dir);
        }
        // Name what the category does hold, so that a typo or a library rafcon-rs lacks is plain to see.
        let here: Vec<String> = dir
            .parent()
            .and_then(|d| std::fs::read_dir(d).ok())
            .map(|rd| {
                let mut names: Vec<String> = rd
                    .flatten()
                    .filter(|e| e.path().join("statemachine.json").is_file())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect();
                names.sort();
                names
            })
            .unwrap_or_default();
        let holds = if here.is_empty() { String::new() } else { format!("; {library_path} holds {}", here.join(", ")) };
        Err(LibraryLookupError::NotFound {
            library: format!("{library_path}/{library_name}"),
            folder: dir.display().to_string(),
            holds,
        })
    }

    /// The root key and `library_path`/`library_name` under which `folder` (a library) is mounted.
    pub fn reference_of(&self, folder: &Path) -> Option<(String, String)> {
        let folder = std::fs::canonicalize(folder).ok()?;
        for (key, root) in &self.roots {
            if let Ok(rel) = folder.strip_prefix(root) {
                let mut comps: Vec<String> =
                    rel.components().map(|c| c.as_os_str().to_string_lossy().to_string()).collect();
                let name = comps.pop()?;
                let mut path = key.clone();
                for c in comps {
                    path.push('/');
                    path.push_str(&c);
                }
                return Some((path, name));
            }
        }
        None
    }

    /// Every library under the roots: a folder with `statemachine.json` is a library, any other folder
    /// (not starting with `.`) a category.
    pub fn libraries(&self) -> Vec<LibraryEntry> {
        let mut out = Vec::new();
        for (key, root) in &self.roots {
            walk(root, key, &mut out, 0);
        }
        out
    }
}

/// The folder made absolute with symlinks resolved, if it is one.
fn existing_dir(dir: &Path) -> Option<PathBuf> {
    std::fs::canonicalize(dir).ok().filter(|d| d.is_dir())
}

fn walk(dir: &Path, library_path: &str, out: &mut Vec<LibraryEntry>, depth: usize) {
    if depth > 32 {
        return;
    }
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<PathBuf> = rd.flatten().map(|e| e.path()).filter(|p| p.is_dir()).collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        if name.starts_with('.') {
            continue;
        }
        if p.join("statemachine.json").is_file() {
            out.push(LibraryEntry { library_path: library_path.to_string(), library_name: name, folder: p });
        } else {
            walk(&p, &format!("{library_path}/{name}"), out, depth + 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::shipped_libraries;

    #[test]
    fn without_library_paths_and_when_none_exists_the_shipped_generic_libraries_are_mounted() {
        let shipped = shipped_libraries().expect("the source tree has libraries/generic");
        for text in ["TYPE: SM_CONFIG\n", "TYPE: SM_CONFIG\nLIBRARY_PATHS: {gone: /nonexistent-root}\n"] {
            let (c, _) = Config::parse(text, Path::new("/c/config.yaml")).unwrap();
            let (lp, diags) = LibraryPaths::from_sources(Some(&c), None, &[]);
            if std::env::var_os("RAFCON_LIB_PATH").is_none() {
                assert_eq!(lp.roots(), [("generic".to_string(), shipped.join("generic"))], "{text}: {diags:?}");
            }
            assert_eq!(diags.len(), usize::from(c.library_paths.is_some()) * 2, "{text}: {diags:?}");
        }
    }

    #[test]
    fn rafcons_written_config_mounts_our_generic_and_names_the_missing_roots_in_one_warning() {
        if std::env::var_os("RAFCON_LIB_PATH").is_some() {
            return; // the rule is about RAFCON_LIB_PATH unset
        }
        let text = "TYPE: SM_CONFIG\nLIBRARY_PATHS: {\n\"generic\": \"${RAFCON_LIB_PATH}/generic\",\n\"tutorials\": \"${RAFCON_LIB_PATH}/../examples/tutorials\",\n\"ros2\": \"${RAFCON_LIB_PATH}/../examples/ros2_libraries\"\n}\n";
        let (c, _) = Config::parse(text, Path::new("/home/u/.config/rafcon/config.yaml")).unwrap();
        let (lp, diags) = LibraryPaths::from_sources(Some(&c), None, &[]);
        assert_eq!(lp.roots().iter().map(|(k, _)| k.as_str()).collect::<Vec<_>>(), ["generic"]);
        assert_eq!(diags.len(), 1, "{diags:?}");
        let m = &diags[0].message;
        assert!(m.contains("\"tutorials\", \"ros2\"") && m.contains("Set RAFCON_LIB_PATH"), "{m}");
        let tutorials = &c.library_paths.as_ref().unwrap()[1].folder;
        assert!(!tutorials.to_string_lossy().contains(".."), "normalised: {}", tutorials.display());
    }

    #[test]
    fn library_references_resolve_inside_their_root_only() {
        let dir = tempfile::tempdir().unwrap();
        let lib = dir.path().join("cat/wait");
        std::fs::create_dir_all(&lib).unwrap();
        std::fs::write(lib.join("statemachine.json"), "{}").unwrap();
        let (lp, diags) = LibraryPaths::from_sources(None, None, &[("generic".into(), dir.path().to_path_buf())]);
        assert!(diags.is_empty());
        assert!(lp.resolve("generic/cat", "wait").is_ok());
        assert!(matches!(lp.resolve("generic", "wait"), Err(LibraryLookupError::NotFound { .. })));
        assert!(matches!(lp.resolve("other", "wait"), Err(LibraryLookupError::NotMounted { .. })));
        assert!(matches!(lp.resolve("generic/..", "wait"), Err(LibraryLookupError::RelativePart { .. })));
        assert!(matches!(lp.resolve("generic//cat", "wait"), Err(LibraryLookupError::MalformedPath(_))));
        let libs = lp.libraries();
        assert_eq!(libs.len(), 1);
        assert_eq!((libs[0].library_path.as_str(), libs[0].library_name.as_str()), ("generic/cat", "wait"));
        assert_eq!(lp.reference_of(&lib), Some(("generic/cat".to_string(), "wait".to_string())));
    }

    #[test]
    fn an_unset_variable_is_kept_as_written_and_named_in_the_warning() {
        let text = "TYPE: SM_CONFIG\nLIBRARY_PATHS:\n  mine: ${RAFCON_RS_TEST_SURELY_UNSET}/libs\n";
        let (c, _) = Config::parse(text, Path::new("/nonexistent-dir/config.yaml")).unwrap();
        let root = &c.library_paths.as_ref().unwrap()[0];
        assert_eq!(root.folder, PathBuf::from("/nonexistent-dir/${RAFCON_RS_TEST_SURELY_UNSET}/libs"));
        assert_eq!(root.unset, ["RAFCON_RS_TEST_SURELY_UNSET"]);
        let (_, diags) = LibraryPaths::from_sources(Some(&c), None, &[]);
        assert!(diags[0].message.contains("$RAFCON_RS_TEST_SURELY_UNSET is not set"), "{diags:?}");
    }
}
