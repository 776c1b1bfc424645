//! How one run applies the edits its scripts make and finds the libraries they ask for: through what the
//! engine's owner set (an [`EditHandler`], a [`LibraryResolver`], the [`Dialogs`]), else the engine itself.

use crate::dialog::Dialogs;
use crate::options::{EditHandler, LibraryError, LibraryResolver, LiveEditError, ScriptEditError};
use rafcon_model::{Applied, Edit, State};
use std::sync::{Arc, Weak};

/// The engine's own way of applying a live edit (`Engine::apply_edit`), as a run sees it.
pub(crate) trait ApplyEdit: Send + Sync {
    fn apply_edit(&self, edit: Edit) -> Result<Applied, LiveEditError>;
}

/// The edit handler if one is set, else the engine's own [`ApplyEdit`]; the library resolver; the dialogs.
pub(crate) struct ScriptEditor {
    pub(crate) engine: Weak<dyn ApplyEdit>,
    pub(crate) handler: Option<EditHandler>,
    pub(crate) resolver: Option<LibraryResolver>,
    pub(crate) dialogs: Option<Arc<dyn Dialogs>>,
}

impl ScriptEditor {
    pub fn apply(&self, edit: Edit) -> Result<Applied, ScriptEditError> {
        if let Some(h) = &self.handler {
            return h(edit);
        }
        let engine = self.engine.upgrade().ok_or(ScriptEditError::EngineGone)?;
        Ok(engine.apply_edit(edit)?)
    }

    pub fn library(
        &self,
        library_path: &str,
        library_name: &str,
    ) -> Result<(Arc<State>, Option<String>), LibraryError> {
        match &self.resolver {
            Some(r) => r(library_path, library_name),
            None => Err(LibraryError::NoResolver { path: library_path.into(), name: library_name.into() }),
        }
    }
}
