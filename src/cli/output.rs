//! How the command line prints an answer: `--format json` is the answer's serde JSON (the
//! object every door returns), pretty-printed; the exit status is the answer's
//! ([`advisor::request::Answer::status`]).

use super::error::CliError;
use advisor::request::{Answer, ExitStatus};

/// The answer's JSON as the command line prints it.
pub fn json<A: serde::Serialize>(answer: &A) -> String {
    format!(
        "{:#}\n",
        serde_json::to_value(answer).expect("an answer serialises")
    )
}

/// The command's output for an answer: its `text` (table or JSON) on stdout, and the answer's
/// exit status; an answer that meets no limit also gives `message` on stderr.
pub fn finish<A: Answer>(
    answer: &A,
    text: String,
    message: Option<String>,
) -> Result<String, CliError> {
    match answer.status() {
        ExitStatus::Success => Ok(text),
        status => Err(CliError::Unmet {
            output: text,
            message: message.unwrap_or_default(),
            status,
        }),
    }
}
