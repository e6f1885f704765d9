//! `advisor` binary: parse the command line, run the library, map errors to exit codes
//! (0 success, 1 infeasible or physical failure, 2 invalid input). The command line itself
//! (clap definitions, formatting for people, progress bars) is the binary's own module [`cli`]:
//! the library knows no flag, prints nothing and does not depend on clap or indicatif.

mod cli;

use clap::Parser;
use cli::{run, Cli};
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // Help and version go to stdout as clap prints them; usage errors are cut where they
        // echo an overlong argument.
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            eprint!("{}", advisor::units::shorten_words(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(text) => {
            let mut out = std::io::stdout().lock();
            // A closed pipe (e.g. `| head`) is not an error worth a message.
            let _ = out.write_all(text.as_bytes());
            ExitCode::SUCCESS
        }
        Err(e) => {
            let code = e.exit_code();
            let message = format!("{:#}", anyhow::Error::new(e));
            eprintln!("error: {}", advisor::units::shorten_words(&message));
            ExitCode::from(code)
        }
    }
}
