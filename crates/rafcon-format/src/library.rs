//! Library roots (spec 2.9): `LIBRARY_PATHS` of a RAFCON `config.yaml`, `RAFCON_LIBRARY_PATH` and
//! `--library-path NAME=DIR`; how `library_path`/`library_name` resolve to folders; the library tree.

use rafcon_model::Diagnostic;
use std::path::{Path, PathBuf};
use yaml_rust2::{Yaml, YamlLoader};

/// The keys of RAFCON's core `config.yaml` that this implementation uses.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// The file it was read from.
    pub file: Option<PathBuf>,
    /// `LIBRARY_PATHS`, in file order, values expanded (not yet checked for existence).
    pub library_paths: Vec<(String, PathBuf)>,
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

impl Default for Config {
    fn default() -> Self {
        Config {
            file: None,
            library_paths: Vec::new(),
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

/// `~`, `$X` and `${X}` expansion, and RAFCON's `$RELATIVE_PATH{x}` (relative to the config's folder).
fn expand(value: &str, config_dir: Option<&Path>) -> String {
    let mut s = value.trim().trim_matches(|c| c == '"' || c == '\'').to_string();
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
    let mut out = String::new();
    let mut rest = s.as_str();
    while let Some(pos) = rest.find('$') {
        out.push_str(&rest[..pos]);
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
            out.push('$');
            rest = after;
        } else {
            // Unset variables expand to nothing would silently point elsewhere; keep them as written.
            match std::env::var(name) {
                Ok(v) => out.push_str(&v),
                Err(_) => out.push_str(&rest[pos..rest.len() - tail.len()]),
            }
            rest = tail;
        }
    }
    out.push_str(rest);
    out
}

fn yaml_bool(y: &Yaml) -> Option<bool> {
    match y {
        Yaml::Boolean(b) => Some(*b),
        Yaml::String(s) => match s.to_ascii_lowercase().as_str() {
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
        let docs =
            YamlLoader::load_from_str(text).map_err(|e| ConfigError::Syntax(file.to_path_buf(), e.to_string()))?;
        let doc = docs.into_iter().next().unwrap_or(Yaml::Null);
        if doc["TYPE"].as_str() != Some("SM_CONFIG") {
            return Err(ConfigError::WrongType(file.to_path_buf()));
        }
        let dir = file.parent().map(Path::to_path_buf);
        let mut diags = Vec::new();
        let mut c = Config { file: Some(file.to_path_buf()), ..Config::default() };
        if let Yaml::Hash(h) = &doc["LIBRARY_PATHS"] {
            for (k, v) in h {
                let key = match k {
                    Yaml::String(s) => s.clone(),
                    Yaml::Integer(i) => i.to_string(),
                    _ => continue,
                };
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
                let mut p = PathBuf::from(expand(v, dir.as_deref()));
                if p.is_relative()
                    && let Some(d) = &dir
                {
                    p = d.join(p);
                }
                c.library_paths.push((key, p));
            }
        }
        let flag = |name: &str, default: bool, diags: &mut Vec<Diagnostic>| -> bool {
            match &doc[name] {
                Yaml::BadValue | Yaml::Null => default,
                y => yaml_bool(y).unwrap_or_else(|| {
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
        c.file_system_execution_history_enable = match &doc["FILE_SYSTEM_EXECUTION_HISTORY_ENABLE"] {
            Yaml::BadValue | Yaml::Null => None,
            _ => Some(flag("FILE_SYSTEM_EXECUTION_HISTORY_ENABLE", false, &mut diags)),
        };
        c.execution_log_path = match &doc["EXECUTION_LOG_PATH"] {
            Yaml::String(s) if !s.trim().is_empty() => Some(expand(s, dir.as_deref())),
            _ => None,
        };
        c.max_length_for_state_name_in_storage_path = match &doc["MAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH"] {
            Yaml::Integer(i) if *i > 0 => Some(*i as usize),
            Yaml::String(s) => s.trim().parse().ok(),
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

    /// Builds the roots as RAFCON does: config `LIBRARY_PATHS`, then `RAFCON_LIBRARY_PATH` (`:`-separated,
    /// key = last path component), then explicit `NAME=DIR` pairs; later sources override earlier keys.
    /// Missing folders are skipped with a warning.
    pub fn from_sources(
        config: Option<&Config>,
        env: Option<&str>,
        explicit: &[(String, PathBuf)],
    ) -> (LibraryPaths, Vec<Diagnostic>) {
        let mut lp = LibraryPaths::new();
        let mut diags = Vec::new();
        let mut add =
            |key: &str, dir: &Path, origin: &str, diags: &mut Vec<Diagnostic>| match std::fs::canonicalize(dir) {
                Ok(abs) if abs.is_dir() => lp.mount(key, abs),
                _ => diags.push(Diagnostic::warning(
                    "library-root-missing",
                    format!("library root {key:?} from {origin} does not exist: {}; skipped", dir.display()),
                )),
            };
        if let Some(c) = config {
            let origin = c.file.as_ref().map_or("the config".to_string(), |f| f.display().to_string());
            for (k, d) in &c.library_paths {
                add(k, d, &origin, &mut diags);
            }
        }
        if let Some(env) = env {
            for part in env.split(':').filter(|p| !p.trim().is_empty()) {
                let dir = PathBuf::from(expand(part, None));
                let key = dir.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
                add(&key, &dir, "RAFCON_LIBRARY_PATH", &mut diags);
            }
        }
        for (k, d) in explicit {
            add(k, d, "--library-path", &mut diags);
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
    pub fn resolve(&self, library_path: &str, library_name: &str) -> Result<PathBuf, String> {
        if library_path.starts_with('/')
            || library_path.ends_with('/')
            || library_path.contains("//")
            || library_path.is_empty()
        {
            return Err(format!("library_path {library_path:?} is malformed"));
        }
        if library_name.is_empty() || library_name.contains('/') || library_name == ".." || library_name == "." {
            return Err(format!("library_name {library_name:?} is malformed"));
        }
        let mut parts = library_path.split('/');
        let key = parts.next().unwrap_or_default();
        let Some((_, root)) = self.roots.iter().find(|(k, _)| k == key) else {
            let known: Vec<&str> = self.roots.iter().map(|(k, _)| k.as_str()).collect();
            return Err(format!(
                "library root {key:?} is not mounted (mounted: {}); give it with --library-path {key}=DIR, RAFCON_LIBRARY_PATH or LIBRARY_PATHS in --config",
                if known.is_empty() { "none".to_string() } else { known.join(", ") }
            ));
        };
        let mut dir = root.clone();
        for p in parts {
            if p == ".." || p == "." {
                return Err(format!("library_path {library_path:?} may not contain {p:?}"));
            }
            dir.push(p);
        }
        dir.push(library_name);
        if dir.join("statemachine.json").is_file() {
            Ok(dir)
        } else {
            Err(format!("library {library_path}/{library_name} not found: no state machine in {}", dir.display()))
        }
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

    #[test]
    fn config_library_paths_are_expanded_relative_to_the_config() {
        let text = "TYPE: SM_CONFIG\nLIBRARY_PATHS:\n  generic: libs/generic\n  mine: \"$RELATIVE_PATH{other}\"\n  abs: /opt/x\nSTORAGE_PATH_WITH_STATE_NAME: 'False'\nMAX_LENGTH_FOR_STATE_NAME_IN_STORAGE_PATH: 10\n";
        let (c, diags) = Config::parse(text, Path::new("/etc/rafcon/config.yaml")).unwrap();
        assert!(diags.is_empty());
        assert_eq!(
            c.library_paths,
            vec![
                ("generic".to_string(), PathBuf::from("/etc/rafcon/libs/generic")),
                ("mine".to_string(), PathBuf::from("/etc/rafcon/other")),
                ("abs".to_string(), PathBuf::from("/opt/x")),
            ]
        );
        assert!(!c.storage_path_with_state_name);
        assert_eq!(c.max_length_for_state_name_in_storage_path, Some(10));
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
        assert!(lp.resolve("generic", "wait").unwrap_err().contains("not found"));
        assert!(lp.resolve("other", "wait").unwrap_err().contains("not mounted"));
        assert!(lp.resolve("generic/..", "wait").is_err());
        assert!(lp.resolve("generic//cat", "wait").is_err());
        let libs = lp.libraries();
        assert_eq!(libs.len(), 1);
        assert_eq!((libs[0].library_path.as_str(), libs[0].library_name.as_str()), ("generic/cat", "wait"));
        assert_eq!(lp.reference_of(&lib), Some(("generic/cat".to_string(), "wait".to_string())));
    }
}
