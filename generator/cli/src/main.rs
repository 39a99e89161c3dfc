//! The `tauforge` command line. See `tauforge --help` and docs/cli.md.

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
