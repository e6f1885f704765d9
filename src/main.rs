//! `advisor` binary: parse the command line, run the library, map errors to exit codes (the
//! library's table, `advisor::request::ExitStatus`: 0 success, 1 infeasible or physical failure,
//! 2 invalid input, 3 a numerical failure of the solver). The command line itself
//! (clap definitions, formatting for people, progress bars) is the binary's own module [`cli`]:
//! the library knows no flag, prints nothing and does not depend on clap or indicatif.

mod cli;

use clap::error::ContextKind;
use cli::{finish, run};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match cli::parse() {
        Ok(cli) => cli,
        // Help and version go to stdout as clap prints them.
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            // clap's own rendering (with usage) on stderr, cut where it echoes an overlong
            // argument; under `--format json` its first line as the JSON error on stdout.
            let rendered = advisor::units::shorten_words(&e.render().to_string());
            eprint!("{rendered}");
            let args: Vec<String> = std::env::args_os()
                .map(|a| a.to_string_lossy().into_owned())
                .collect();
            if cli::json_requested(&args) {
                let first = rendered.lines().next().unwrap_or_default();
                let field = e
                    .get(ContextKind::InvalidArg)
                    .and_then(|a| a.to_string().split_whitespace().next().map(String::from));
                cli::print_error_json(first.trim_start_matches("error: "), field.as_deref(), 2);
            }
            return ExitCode::from(2);
        }
    };
    let json = cli.json_output();
    // From here on an interrupt removes the command's temporary files first; the server
    // writes none and stops on Ctrl-C by itself (it finishes its answers, then exits 0).
    if !matches!(cli.command, cli::Command::Serve(_)) {
        cli::interrupt::install();
    }
    finish(run(cli), json)
}
