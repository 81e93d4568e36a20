//! The `gwo-keys` command: parse arguments, run, print one error line, exit.
//!
//! Everything a subcommand does is in the library; `cli/` turns arguments
//! into its configs, prints, and maps results to exit codes.

mod cli;

use std::process::ExitCode;

use clap::Parser;
use clap::error::ErrorKind;

fn main() -> ExitCode {
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        Err(err) if !err.use_stderr() => {
            // --help and --version: print as clap formats them.
            let _ = err.print();
            return ExitCode::SUCCESS;
        }
        Err(err) if err.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = err.print();
            return ExitCode::from(cli::EXIT_BAD_INPUT);
        }
        Err(err) => {
            // One line, like every other error; `--help` has the details.
            let text = err.render().to_string();
            let message: Vec<&str> = text
                .lines()
                .take_while(|l| !l.trim().is_empty() && !l.starts_with("Usage:"))
                .map(str::trim)
                .collect();
            cli::say(&format!("{} (see --help)", message.join(" ")));
            return ExitCode::from(cli::EXIT_BAD_INPUT);
        }
    };
    match cli::run(args) {
        Ok(code) => ExitCode::from(code),
        // The reader of stdout went away (`| head`): stop quietly.
        Err(err) if err.is_closed_pipe() => ExitCode::SUCCESS,
        Err(err) => {
            cli::say(&format!("error: {err}"));
            ExitCode::from(if err.is_bad_input() {
                cli::EXIT_BAD_INPUT
            } else {
                cli::EXIT_FAILURE
            })
        }
    }
}
