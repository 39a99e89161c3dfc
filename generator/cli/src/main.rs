//! The `tauforge` command line. See `tauforge --help` and the README.

use std::process::ExitCode;

fn main() -> ExitCode {
    match tauforge_cli::run(std::env::args_os()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
