//! RAFCON's `config.yaml` as far as rafcon-rs reads it (spec 2.9): `LIBRARY_PATHS` (read as PyYAML reads
//! it, see `yaml.rs`, with RAFCON's `$RELATIVE_PATH{…}` and environment expansion), the storage and file
//! history settings; the built-in default root `generic` (rafcon-rs's own generic libraries, through
//! `RAFCON_LIB_PATH`).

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
    pub(crate) fn hint(&self) -> String {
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
    pub(crate) fn folder(&self) -> Option<PathBuf> {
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

/// `a/./b/../c` → `a/c`, without touching the file system (RAFCON's `os.path.abspath`); the folder need not
/// exist.
pub(crate) fn normalize(p: &Path) -> PathBuf {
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
}
