//! The `lunarlab` binary: the command line of `lunarlab_cli`.

#![forbid(unsafe_code)]

use std::process::ExitCode;

fn main() -> ExitCode {
    ExitCode::from(lunarlab_cli::main_with(std::env::args_os(), None))
}
