//! Writing to stdout without panicking: when the reader goes away (`rafcon tree … | head`), the command
//! stops quietly, as other Unix tools do.

use std::io::Write;

/// Writes `text` to stdout; on a closed pipe the process exits with status 0.
pub fn print(text: &str) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("rafcon: cannot write to stdout: {e}");
        std::process::exit(1);
    }
}

/// [`print`] with a final newline.
pub fn println(text: &str) {
    print(&format!("{text}\n"));
}
