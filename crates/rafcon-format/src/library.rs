//! Library roots (spec 2.9): `LIBRARY_PATHS` of a RAFCON `config.yaml` (read as PyYAML reads it, see
//! `yaml.rs`), `RAFCON_LIBRARY_PATH` and `--library-path NAME=DIR`; the built-in default root `generic`
//! (rafcon-rs's own generic libraries, through `RAFCON_LIB_PATH`); how `library_path`/`library_name`
//! resolve to folders; the library tree.

use crate::yaml::{self, YamlValue};
use rafcon_model::Diagnostic;
use std::path::{Path, PathBuf};

/// The keys of RAFCON's core `config.yaml` that this implementation uses.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// The file it was read from.
    pub file: Option<PathBuf>,
    /// `LIBRARY_PATHS`, in file order, values expanded (not yet checked for existence); `None` if the file
    /// does not set it (then the built-in default applies, as in RAFCON).
    pub library_paths: Option<Vec<LibraryRoot>>,
    pub storage_path_with_state_name: bool,
    pub max_length_for_state_name_in_storage_path: Option<usize>,
    pub library_recovery_mode: bool,
    pub load_sm_with_checks: bool,
    pub script_recompilation_on_state_execution: bool,
    pub in_memory_execution_history_enable: bool,
    /// `FILE_SYSTEM_EXECUTION_HISTORY_ENABLE` if the file sets it (RAFCON's default is False; `rafcon run`
    /// writes its history unless this is explicitly False).
    pub file_system_execution_history_enable: Option<bool>,
    /// `EXECUTION_LOG_PATH` if the file sets it, `$`-variables expanded; RAFCON's `%RAFCON_TEMP_PATH_BASE`
    /// is left for the caller to replace.
    pub execution_log_path: Option<String>,
}

/// One entry of `LIBRARY_PATHS`: the root key, the value as written and the folder it names.
#[derive(Clone, Debug, PartialEq)]
pub struct LibraryRoot {
    pub key: String,
    pub written: String,
    pub folder: PathBuf,
    /// Environment variables the value uses that are not set (kept as written, as Python's
    /// `os.path.expandvars` does).
    pub unset: Vec<String>,
    /// Whether the value used `RAFCON_LIB_PATH` while the environment does not set it (then it is the
    /// folder of rafcon-rs's own libraries).
    pub default_lib_path: bool,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            file: None,
            library_paths: None,
            storage_path_with_state_name: true,
            max_length_for_state_name_in_storage_path: None,
            library_recovery_mode: false,
            load_sm_with_checks: true,
            script_recompilation_on_state_execution: true,
            in_memory_execution_history_enable: true,
            file_system_execution_history_enable: None,
            execution_log_path: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read config file {0}: {1}")]
    Unreadable(PathBuf, String),
    #[error("config file {0} is not valid YAML: {1}")]
    Syntax(PathBuf, String),
    #[error("config file {0} is not a RAFCON core config (it needs `TYPE: SM_CONFIG`)")]
    WrongType(PathBuf),
}

/// The `LIBRARY_PATHS` of the built-in config: RAFCON's lists `generic` and the folders of RAFCON's own
/// examples; rafcon-rs ships `generic` only.
pub const DEFAULT_LIBRARY_PATHS: &[(&str, &str)] = &[("generic", "${RAFCON_LIB_PATH}/generic")];

/// The folder of the libraries that ship with rafcon-rs (it holds `generic`): next to an installed binary
/// (`<prefix>/bin/rafcon` → `<prefix>/share/rafcon-rs/libraries`), else in the source tree it was built from.
pub fn shipped_libraries() -> Option<PathBuf> {
    let beside_binary = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent()?.parent().map(|prefix| prefix.join("share/rafcon-rs/libraries")));
    let source_tree = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../libraries");
    [beside_binary, Some(source_tree)]
        .into_iter()
        .flatten()
        .find(|d| d.join("generic").is_dir())
        .and_then(|d| std::fs::canonicalize(d).ok())
}

/// `RAFCON_LIB_PATH`: the environment's if set (RAFCON's start-up sets it to its own libraries), else
/// [`shipped_libraries`].
pub fn rafcon_lib_path() -> Option<String> {
    match std::env::var("RAFCON_LIB_PATH") {
        Ok(v) if !v.is_empty() => Some(v),
        _ => shipped_libraries().map(|d| d.to_string_lossy().into_owned()),
    }
}

/// A path value expanded as RAFCON's library manager does (`_clean_path`): every quote removed, `~`, then
/// `$X`/`${X}` (an unset variable is kept as written), `$RELATIVE_PATH{x}` = `<config folder>/x`.
struct Expanded {
    text: String,
    unset: Vec<String>,
    default_lib_path: bool,
}

fn expand(value: &str, config_dir: Option<&Path>) -> Expanded {
    let mut s = value.trim().replace(['"', '\''], "");
    while let Some(start) = s.find("$RELATIVE_PATH{") {
        let Some(end) = s[start..].find('}') else { break };
        let inner = s[start + "$RELATIVE_PATH{".len()..start + end].to_string();
        let base = config_dir.map(|d| d.join(&inner)).unwrap_or_else(|| PathBuf::from(&inner));
        s.replace_range(start..start + end + 1, &base.to_string_lossy());
    }
    if (s == "~" || s.starts_with("~/"))
        && let Some(home) = std::env::var_os("HOME")
    {
        s = format!("{}{}", home.to_string_lossy(), &s[1..]);
    }
    let mut out = Expanded { text: String::new(), unset: Vec::new(), default_lib_path: false };
    let mut rest = s.as_str();
    while let Some(pos) = rest.find('$') {
        out.text.push_str(&rest[..pos]);
        let after = &rest[pos + 1..];
        let (name, tail) = if let Some(braced) = after.strip_prefix('{') {
            match braced.find('}') {
                Some(end) => (&braced[..end], &braced[end + 1..]),
                None => ("", after),
            }
        } else {
            let end = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(after.len());
            (&after[..end], &after[end..])
        };
        if name.is_empty() {
            out.text.push('$');
            rest = after;
            continue;
        }
        let value = match std::env::var(name) {
            Ok(v) if name != "RAFCON_LIB_PATH" || !v.is_empty() => Some(v),
            _ if name == "RAFCON_LIB_PATH" => {
                out.default_lib_path = true;
                rafcon_lib_path()
            }
            _ => None,
        };
        match value {
            Some(v) => out.text.push_str(&v),
            None => {
                // RAFCON compat: spec 2.9 (os.path.expandvars keeps an unset variable as written).
                out.text.push_str(&rest[pos..rest.len() - tail.len()]);
                out.unset.push(name.to_string());
            }
        }
        rest = tail;
    }
    out.text.push_str(rest);
    out
}

impl LibraryRoot {
    /// An entry of `LIBRARY_PATHS`, a relative folder taken relative to `config_dir`.
    pub fn new(key: &str, written: &str, config_dir: Option<&Path>) -> LibraryRoot {
        let e = expand(written, config_dir);
        let mut folder = PathBuf::from(&e.text);
        if folder.is_relative()
            && let Some(d) = config_dir
        {
            folder = d.join(folder);
        }
        let folder = normalize(&folder);
        LibraryRoot {
            key: key.to_string(),
            written: written.to_string(),
            folder,
            unset: e.unset,
            default_lib_path: e.default_lib_path,
        }
    }

    /// What to tell a user whose root is missing: which variable to set.
    fn hint(&self) -> String {
        let mut hints = Vec::new();
        for v in &self.unset {
            hints.push(format!("${v} is not set: set it, or change this entry"));
        }
        if self.default_lib_path {
            hints.push(
                "RAFCON_LIB_PATH is not set, so it is rafcon-rs's own libraries folder; set RAFCON_LIB_PATH to \
                 RAFCON's share/rafcon/libraries folder to use RAFCON's libraries"
                    .to_string(),
            );
        }
        if hints.is_empty() { String::new() } else { format!(" ({})", hints.join("; ")) }
    }
}

fn yaml_bool(y: &YamlValue) -> Option<bool> {
    match y {
        YamlValue::Bool(b) => Some(*b),
        YamlValue::Str(s) => match s.to_ascii_lowercase().as_str() {
            "true" => Some(true),
            "false" => Some(false),
            _ => None,
        },
        _ => None,
    }
}

impl Config {
    /// Reads a RAFCON core config. `path` may be the file or its folder (then `config.yaml` in it).
    pub fn load(path: &Path) -> Result<(Config, Vec<Diagnostic>), ConfigError> {
        let file = if path.is_dir() { path.join("config.yaml") } else { path.to_path_buf() };
        let text = std::fs::read_to_string(&file).map_err(|e| ConfigError::Unreadable(file.clone(), e.to_string()))?;
        Config::parse(&text, &file)
    }

    pub fn parse(text: &str, file: &Path) -> Result<(Config, Vec<Diagnostic>), ConfigError> {
        let doc = yaml::load(text).map_err(|e| ConfigError::Syntax(file.to_path_buf(), e.to_string()))?;
        if doc.get("TYPE").and_then(YamlValue::as_str) != Some("SM_CONFIG") {
            return Err(ConfigError::WrongType(file.to_path_buf()));
        }
        let dir = file.parent().map(Path::to_path_buf);
        let mut diags = Vec::new();
        let mut c = Config { file: Some(file.to_path_buf()), ..Config::default() };
        match doc.get("LIBRARY_PATHS") {
            None | Some(YamlValue::Null) => {}
            Some(YamlValue::Map(entries)) => {
                let mut roots = Vec::new();
                for (k, v) in entries {
                    let Some(key) = k.python_str() else { continue };
                    let Some(v) = v.as_str() else {
                        diags.push(
                            Diagnostic::warning(
                                "config-invalid",
                                format!("LIBRARY_PATHS entry {key:?} is not a path; ignored"),
                            )
                            .in_file(file),
                        );
                        continue;
                    };
                    roots.push(LibraryRoot::new(&key, v, dir.as_deref()));
                }
                c.library_paths = Some(roots);
            }
            Some(_) => diags.push(
                Diagnostic::warning(
                    "config-invalid",
                    "LIBRARY_PATHS must be a mapping of root keys to folders; ignored",
                )
                .in_file(file),
            ),
        }
        let flag = |name: &str, default: bool, diags: &mut Vec<Diagnostic>| -> bool {
            match doc.get(name) {
                None | Some(YamlValue::Null) => default,
                Some(y) => yaml_bool(y).unwrap_or_else(|| {
                    diags.push(
                        Diagnostic::warning("config-invalid", format!("{name} must be true or false; using {default}"))
                            .in_file(file),
                    );
                    default
                }),
            }
        };
        c.storage_path_with_state_name = flag("STORAGE_PATH_WITH_STATE_NAME", true, &mut diags);
        c.library_recovery_mode = flag("LIBRARY_RECOVERY_MODE", false, &mut diags);
        c.load_sm_with_checks = flag("LOAD_SM_WITH_CHECKS", true, &mut diags);
        c.script_recompilation_on_state_execution = flag("SCRIPT_RECOMPILATION_ON_STATE_EXECUTION", true, &mut diags);
        c.in_memory_execution_history_enable = flag("IN_MEMORY_EXECUTION_HISTORY_ENABLE", true, &mut diags);
        c.file_system_execution_history_enable = match doc.get("FILE_SYSTEM_EXECUTION_HISTORY_ENABLE") {
            None | Some(YamlValue::Null) => None,
            Some(_) => Some(flag("FILE_SYSTEM_EXECUTION_HISTORY_ENABLE", false, &mut diags)),
        };
        c.execution_log_path = match doc.get("EXECUTION_LOG_PATH") {
            Some(YamlValue::Str(s)) if !s.trim().is_empty() => Some(expand(s, dir.as_deref()).text),
            _ => None,
        };
        c.max_length_for_state_name_in_storage_path = match doc.get("MAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH") {
            Some(YamlValue::Int(i)) if *i > 0 => usize::try_from(*i).ok(),
            Some(YamlValue::Str(s)) => s.trim().parse().ok(),
            _ => None,
        };
        Ok((c, diags))
    }

    /// The config RAFCON would use without `--config`: `~/.config/rafcon/config.yaml` if it exists.
    pub fn default_location() -> Option<PathBuf> {
        let home = std::env::var_os("HOME")?;
        let p = PathBuf::from(home).join(".config/rafcon/config.yaml");
        p.is_file().then_some(p)
    }

    /// The folder relative paths are taken from: the config's, or RAFCON's default config folder.
    fn folder(&self) -> Option<PathBuf> {
        match &self.file {
            Some(f) => f.parent().map(Path::to_path_buf),
            None => std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config/rafcon")),
        }
    }

    /// The built-in default `LIBRARY_PATHS` ([`DEFAULT_LIBRARY_PATHS`]).
    pub fn default_library_paths(&self) -> Vec<LibraryRoot> {
        let dir = self.folder();
        DEFAULT_LIBRARY_PATHS.iter().map(|(k, v)| LibraryRoot::new(k, v, dir.as_deref())).collect()
    }
}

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

/// `a/./b/../c` → `a/c`, without touching the file system (RAFCON's `os.path.abspath`); the folder need not
/// exist.
fn normalize(p: &Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.components().next_back(), Some(Component::Normal(_))) => {
                out.pop();
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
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

    fn folders(c: &Config) -> Vec<(String, PathBuf)> {
        c.library_paths.iter().flatten().map(|r| (r.key.clone(), r.folder.clone())).collect()
    }

    #[test]
    fn config_library_paths_are_expanded_relative_to_the_config() {
        let text = "TYPE: SM_CONFIG\nLIBRARY_PATHS:\n  generic: libs/generic\n  mine: \"$RELATIVE_PATH{other}\"\n  abs: /opt/x\n  q: \"'/opt/\\\"y\\\"'\"\nSTORAGE_PATH_WITH_STATE_NAME: 'False'\nMAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH: 10\n";
        let (c, diags) = Config::parse(text, Path::new("/etc/rafcon/config.yaml")).unwrap();
        assert!(diags.is_empty());
        assert_eq!(
            folders(&c),
            vec![
                ("generic".to_string(), PathBuf::from("/etc/rafcon/libs/generic")),
                ("mine".to_string(), PathBuf::from("/etc/rafcon/other")),
                ("abs".to_string(), PathBuf::from("/opt/x")),
                ("q".to_string(), PathBuf::from("/opt/y")),
            ]
        );
        assert!(!c.storage_path_with_state_name);
        assert_eq!(c.max_length_for_state_name_in_storage_path, Some(10));
    }

    #[test]
    fn rafcons_own_config_with_its_flow_mapping_is_read() {
        let text = "TYPE: SM_CONFIG\n\nLIBRARY_PATHS: {\n\"generic\": \"${RAFCON_LIB_PATH}/generic\",\n\"tutorials\": \"${RAFCON_LIB_PATH}/../examples/tutorials\"\n}\nLIBRARY_RECOVERY_MODE: False\nMAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH: None\nLOAD_SM_WITH_CHECKS: yes\n";
        let (c, diags) = Config::parse(text, Path::new("/c/config.yaml")).unwrap();
        assert!(diags.is_empty(), "{diags:?}");
        let roots = c.library_paths.unwrap();
        assert_eq!(roots.iter().map(|r| r.key.as_str()).collect::<Vec<_>>(), ["generic", "tutorials"]);
        assert_eq!(roots[0].written, "${RAFCON_LIB_PATH}/generic");
        assert!(c.load_sm_with_checks && !c.library_recovery_mode);
        assert_eq!(c.max_length_for_state_name_in_storage_path, None);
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
    fn the_file_history_settings_are_known_only_when_the_config_sets_them() {
        let (c, _) = Config::parse("TYPE: SM_CONFIG\n", Path::new("/c/config.yaml")).unwrap();
        assert_eq!((c.file_system_execution_history_enable, c.execution_log_path), (None, None));
        let text = "TYPE: SM_CONFIG\nFILE_SYSTEM_EXECUTION_HISTORY_ENABLE: False\nEXECUTION_LOG_PATH: '%RAFCON_TEMP_PATH_BASE/execution_logs'\n";
        let (c, _) = Config::parse(text, Path::new("/c/config.yaml")).unwrap();
        assert_eq!(c.file_system_execution_history_enable, Some(false));
        assert_eq!(c.execution_log_path.as_deref(), Some("%RAFCON_TEMP_PATH_BASE/execution_logs"));
    }

    #[test]
    fn a_config_without_its_type_is_refused() {
        let e = Config::parse("LIBRARY_PATHS: {}\n", Path::new("c.yaml")).unwrap_err();
        assert!(matches!(e, ConfigError::WrongType(_)));
        assert!(matches!(Config::parse("a: [", Path::new("c.yaml")).unwrap_err(), ConfigError::Syntax(..)));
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
}
