//! Writing to stdout and stderr without panicking. When the reader of stdout goes away (`rafcon tree … |
//! head`), the command stops quietly with status 141, as a Unix tool killed by SIGPIPE reports it to the
//! shell (`rafcon run` instead ends with its run's status, see `commands::run`). A closed stderr drops the
//! line (`eprintln!` of this crate).

use std::io::Write;

/// The status of a command whose stdout was closed by its reader: 128 + SIGPIPE.
pub const EXIT_CLOSED_STDOUT: i32 = 141;

/// Writes `text` to stdout; `Err` if stdout is closed or broken.
pub fn try_print(text: &str) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes()).and_then(|_| out.flush())
}

/// Writes `text` to stdout; on a closed pipe the process ends with status 141, on another error with 1.
pub fn print(text: &str) {
    if let Err(e) = try_print(text) {
        closed_stdout(&e);
    }
}

/// Ends the process after stdout failed: quietly for a reader that went away, with a message otherwise.
pub fn closed_stdout(e: &std::io::Error) -> ! {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(EXIT_CLOSED_STDOUT);
    }
    eprintln!("rafcon: cannot write to stdout: {e}");
    std::process::exit(1);
}

/// [`print`] with a final newline.
pub fn println(text: &str) {
    print(&format!("{text}\n"));
}
