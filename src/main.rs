//! `advisor` binary: parse the command line, run the library, map errors to exit codes
//! (0 success, 1 infeasible or physical failure, 2 invalid input). Nothing else lives here.

use advisor::cli::{run, Cli};
use clap::Parser;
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
