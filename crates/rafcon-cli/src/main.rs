//! The `rafcon` binary: validating, inspecting, converting, running, debugging and serving RAFCON state
//! machines (the commands are in the library, src/lib.rs).

use std::process::ExitCode;

// Loading a large machine allocates many small objects; mimalloc does that markedly faster than glibc.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    ExitCode::from(rafcon_cli::main(std::env::args_os()))
}
