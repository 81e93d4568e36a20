//! The `gwo-keys` command: parse arguments, run, print one error line, exit.
//!
//! Everything a subcommand does is in the library; `cli/` turns arguments
//! into its configs, prints, and maps results to exit codes.

mod cli;

use std::process::ExitCode;

use clap::Parser;
use clap::error::{ContextKind, ContextValue, ErrorKind};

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
            // clap's "a similar argument exists" tip, kept on the same line
            // (clap lists the likeliest last).
            let suggested = [ContextKind::SuggestedArg, ContextKind::SuggestedSubcommand]
                .into_iter()
                .find_map(|kind| match err.get(kind) {
                    Some(ContextValue::String(one)) => Some(vec![one.clone()]),
                    Some(ContextValue::Strings(many)) if !many.is_empty() => {
                        Some(many.iter().rev().cloned().collect())
                    }
                    _ => None,
                })
                .map_or(String::new(), |names: Vec<String>| {
                    let quoted: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
                    format!("; did you mean {}?", quoted.join(" or "))
                });
            cli::say(&format!("{}{suggested} (see --help)", message.join(" ")));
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
