//! `core_data.json` ⇄ `State` (spec 2.3, 2.5): read as strictly as RAFCON 2.5.2 reads it (every key its
//! classes require, every type they check, the legacy spellings it still maps), written as RAFCON writes it.

mod read;
mod state;
mod write;

pub(crate) use read::Reader;
pub(crate) use state::{decode_state, state_id_of};
pub(crate) use write::encode_state;
