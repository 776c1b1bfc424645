//! Folder names of states (spec 2.2): `NAME_ID`, with the name sanitised and length-limited.

/// `sanitize(text, max_len)` of spec 2.2: spaces and `*` become `_`, characters outside `[A-Za-z0-9_-]` are
/// dropped, and an over-long result keeps its head and tail around a `_`.
pub fn sanitize(text: &str, max_len: usize) -> String {
    let s: String = text
        .chars()
        .map(|c| if c == ' ' || c == '*' { '_' } else { c })
        .filter(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '-')
        .collect();
    if s.len() <= max_len || max_len == 0 {
        return s;
    }
    let head = max_len / 2; // ceil((L-1)/2)
    let tail = (max_len - 1) / 2; // floor((L-1)/2)
    format!("{}_{}", &s[..head], &s[s.len() - tail..])
}

/// The folder name RAFCON gives a state: `sanitize(name) + "_" + state_id` (or only the id).
pub fn storage_id(name: &str, state_id: &str, with_name: bool, max_name_len: Option<usize>) -> String {
    if !with_name {
        return state_id.to_string();
    }
    let cap = 255usize.saturating_sub(state_id.len() + 1);
    let limit = max_name_len.map_or(cap, |l| l.min(cap));
    format!("{}_{}", sanitize(name, limit), state_id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folder_names_match_rafcons() {
        assert_eq!(storage_id("Decimate bottles", "NDIVLD", true, None), "Decimate_bottles_NDIVLD");
        assert_eq!(storage_id("Check: done?", "CHECKC", true, None), "Check_done_CHECKC");
        assert_eq!(storage_id("1 & 2", "LLCJCC", true, None), "1__2_LLCJCC");
        assert_eq!(storage_id("Decider", "unique_decider_state_id", true, None), "Decider_unique_decider_state_id");
        assert_eq!(storage_id("Grüße", "ABCDEF", true, None), "Gre_ABCDEF");
        assert_eq!(storage_id("x", "ABCDEF", false, None), "ABCDEF");
        assert_eq!(sanitize("abcdefghijklmnop", 10), "abcde_mnop");
    }
}
