//! Tokens, roles and users: viewer (observe), operator (also execution control), editor (also changes); a
//! token may name its user, whose edits are theirs to undo.

use std::collections::HashMap;
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    Viewer,
    Operator,
    Editor,
}

impl Role {
    pub fn parse(s: &str) -> Option<Role> {
        match s.trim().to_ascii_lowercase().as_str() {
            "viewer" => Some(Role::Viewer),
            "operator" => Some(Role::Operator),
            "editor" => Some(Role::Editor),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Role::Viewer => "viewer",
            Role::Operator => "operator",
            Role::Editor => "editor",
        }
    }
}

/// The tokens the server accepts.
#[derive(Clone, Debug, Default)]
pub struct Tokens {
    tokens: HashMap<String, Grant>,
}

/// What a token gives: its role and, if the token file names one, its user.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Grant {
    pub role: Role,
    /// The user's name (`by` of their edits, the owner of their undo history); `None`: each session names
    /// itself by hello's `client`.
    pub user: Option<String>,
}

#[derive(Debug, thiserror::Error)]
pub enum TokenError {
    #[error("cannot read token file {0}: {1}")]
    Unreadable(String, std::io::Error),
    #[error("token file {file}, line {line}: expected `ROLE TOKEN [NAME]` with ROLE one of viewer, operator, editor")]
    Syntax { file: String, line: usize },
    #[error("token file {file}, line {line}: a token must be at least 16 characters")]
    TooShort { file: String, line: usize },
    #[error("{file}, line {line}: this token is already given the {earlier} role; a token has one role")]
    TwoRoles { file: String, line: usize, earlier: &'static str },
    #[error("{file}, line {line}: \"script\" names the running machine's own edits, not a user")]
    ReservedName { file: String, line: usize },
}

/// The `by` of edits made by the scripts of a running machine; no user may be called so.
pub const SCRIPT_USER: &str = "script";

/// A random token of 32 hex digits from the operating system's random source.
pub fn random_token() -> String {
    use std::io::Read;
    let mut bytes = [0u8; 16];
    let from_os = std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut bytes));
    if from_os.is_err() {
        // No /dev/urandom (not Linux): fall back to the process's seeded generator.
        fastrand::fill(&mut bytes);
    }
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

impl Tokens {
    pub fn new() -> Tokens {
        Tokens::default()
    }

    pub fn add(&mut self, token: &str, role: Role) {
        self.tokens.insert(token.to_string(), Grant { role, user: None });
    }

    /// Adds a token of a named user.
    pub fn add_user(&mut self, token: &str, role: Role, user: Option<String>) {
        self.tokens.insert(token.to_string(), Grant { role, user });
    }

    /// The role a token already has, if any.
    pub fn role_given(&self, token: &str) -> Option<Role> {
        self.tokens.get(token).map(|g| g.role)
    }

    /// Reads `ROLE TOKEN [NAME]` lines (`#` starts a comment line); NAME, the rest of the line, names the
    /// token's user.
    pub fn add_file(&mut self, file: &Path) -> Result<(), TokenError> {
        let name = file.display().to_string();
        let text = std::fs::read_to_string(file).map_err(|e| TokenError::Unreadable(name.clone(), e))?;
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let (role, rest) = line.split_once(char::is_whitespace).unwrap_or((line, ""));
            let rest = rest.trim_start();
            let (token, user) = rest.split_once(char::is_whitespace).unwrap_or((rest, ""));
            let (Some(role), false) = (Role::parse(role), token.is_empty()) else {
                return Err(TokenError::Syntax { file: name, line: i + 1 });
            };
            let user = Some(user.trim()).filter(|u| !u.is_empty()).map(String::from);
            if user.as_deref() == Some(SCRIPT_USER) {
                return Err(TokenError::ReservedName { file: name, line: i + 1 });
            }
            if token.len() < 16 {
                return Err(TokenError::TooShort { file: name, line: i + 1 });
            }
            // Which role would count is not for the file's order to decide.
            if let Some(earlier) = self.role_given(token).filter(|r| *r != role) {
                return Err(TokenError::TwoRoles { file: name, line: i + 1, earlier: earlier.name() });
            }
            self.add_user(token, role, user);
        }
        Ok(())
    }

    pub fn is_empty(&self) -> bool {
        self.tokens.is_empty()
    }

    /// The role of a presented token. Every known token is compared in full, so that the time taken says
    /// nothing about how much of a token was right.
    pub fn role_of(&self, presented: &str) -> Option<Role> {
        self.grant_of(presented).map(|g| g.role)
    }

    /// The role and user of a presented token, compared as [`Tokens::role_of`] does.
    pub fn grant_of(&self, presented: &str) -> Option<Grant> {
        let mut found = None;
        for (token, grant) in &self.tokens {
            if constant_time_eq(token.as_bytes(), presented.as_bytes()) {
                found = Some(grant);
            }
        }
        found.cloned()
    }

    /// One token of the given role (the one printed at start-up).
    pub fn any_with(&self, role: Role) -> Option<&str> {
        let mut all: Vec<&String> = self.tokens.iter().filter(|(_, g)| g.role == role).map(|(t, _)| t).collect();
        all.sort();
        all.first().map(|s| s.as_str())
    }
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    let mut diff = a.len() ^ b.len();
    for i in 0..a.len().max(b.len()) {
        let x = a.get(i).copied().unwrap_or(0);
        let y = b.get(i).copied().unwrap_or(0);
        diff |= usize::from(x ^ y);
    }
    diff == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_map_to_roles() {
        let mut t = Tokens::new();
        t.add("editor-token-0123456789", Role::Editor);
        t.add("viewer-token-0123456789", Role::Viewer);
        assert_eq!(t.role_of("editor-token-0123456789"), Some(Role::Editor));
        assert_eq!(t.role_of("viewer-token-0123456789"), Some(Role::Viewer));
        assert_eq!(t.role_of("editor-token-012345678"), None);
        assert_eq!(t.role_of(""), None);
        assert!(Role::Viewer < Role::Operator && Role::Operator < Role::Editor);
    }

    #[test]
    fn token_files_list_role_and_token() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("tokens");
        std::fs::write(&f, "# ground station\nviewer aaaaaaaaaaaaaaaa\noperator bbbbbbbbbbbbbbbb\n").unwrap();
        let mut t = Tokens::new();
        t.add_file(&f).unwrap();
        assert_eq!(t.role_of("bbbbbbbbbbbbbbbb"), Some(Role::Operator));
        std::fs::write(&f, "admin cccccccccccccccc\n").unwrap();
        assert!(matches!(t.add_file(&f), Err(TokenError::Syntax { line: 1, .. })));
        std::fs::write(&f, "viewer short\n").unwrap();
        assert!(matches!(t.add_file(&f), Err(TokenError::TooShort { .. })));
    }

    #[test]
    fn a_token_file_line_may_name_the_tokens_user() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("tokens");
        std::fs::write(&f, "editor aaaaaaaaaaaaaaaa Ada Lovelace\neditor bbbbbbbbbbbbbbbb\n").unwrap();
        let mut t = Tokens::new();
        t.add_file(&f).unwrap();
        let ada = t.grant_of("aaaaaaaaaaaaaaaa").unwrap();
        assert_eq!((ada.role, ada.user.as_deref()), (Role::Editor, Some("Ada Lovelace")));
        assert_eq!(t.grant_of("bbbbbbbbbbbbbbbb").unwrap().user, None);
        std::fs::write(&f, "editor cccccccccccccccc script\n").unwrap();
        assert!(matches!(t.add_file(&f), Err(TokenError::ReservedName { line: 1, .. })));
    }

    #[test]
    fn a_token_listed_with_two_roles_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("tokens");
        std::fs::write(&f, "viewer dddddddddddddddd\neditor dddddddddddddddd\n").unwrap();
        let err = Tokens::new().add_file(&f).unwrap_err();
        assert!(matches!(err, TokenError::TwoRoles { line: 2, earlier: "viewer", .. }), "{err}");
        std::fs::write(&f, "viewer eeeeeeeeeeeeeeee\nviewer eeeeeeeeeeeeeeee\n").unwrap();
        let mut t = Tokens::new();
        t.add_file(&f).unwrap();
        assert_eq!(t.role_of("eeeeeeeeeeeeeeee"), Some(Role::Viewer), "the same role twice is harmless");
    }

    #[test]
    fn random_tokens_are_long_and_differ() {
        let a = random_token();
        assert_eq!(a.len(), 32);
        assert_ne!(a, random_token());
    }
}
