//! The `gwo-keys` command: parse arguments, run, print one error line, exit.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = gwo_keys::cli::Cli::parse();
    match gwo_keys::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err}");
            ExitCode::from(if err.is_bad_input() { 2 } else { 1 })
        }
    }
}
