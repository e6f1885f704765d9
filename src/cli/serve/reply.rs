//! What the server answers: the command line's JSON objects with an HTTP status, and the
//! errors as the command line's JSON error object (`{"error": {"message", "field",
//! "exit_code"}}`, and `allowed` where the value was out of its range), the setting named by
//! its key in the request ([`KEYS`]). The status follows the library's one exit-status table:
//! bad input (exit 2) is 400, a result that meets no limit or a run that failed physically
//! (exit 1) is 422 where there is no result to show (an optimisation that meets no limit is 200
//! with its result and `exit_code` 1), a solver failure (exit 3) is 500.

use advisor::problem::{Field, InputError};
use advisor::request::{Answer, ExitStatus, RequestError};
use advisor::spelling::{Describe, Plain, Setting, Spelling};
use serde_json::{json, Value};

/// How the server names settings: as the request's keys.
pub struct Keys;

/// The server's spelling.
pub const KEYS: Keys = Keys;

impl Spelling for Keys {
    fn spell(&self, setting: Setting<'_>) -> String {
        match setting {
            Setting::Name(n) => n.to_string(),
            Setting::Value(n, v) => format!("\"{n}\": \"{v}\""),
            Setting::AnyParameter => "a key of the request (any parameter)".into(),
            Setting::ParamList => "`advisor params`".into(),
        }
    }

    fn field(&self, field: &Field) -> String {
        match field {
            Field::Item(o, i) => format!("{o}.{i}"),
            other => Plain.field(other),
        }
    }
}

/// An HTTP status, the command line's exit status for the same outcome (sent as the header
/// `X-Advisor-Exit-Code`: a body that is the command line's JSON has no place for it) and the
/// JSON body.
#[derive(Debug, Clone)]
pub struct Reply {
    pub status: u16,
    pub exit_code: Option<u8>,
    pub body: Value,
}

impl Reply {
    /// A result (200), with the command line's exit status (0, or 1 when it meets no limit).
    pub fn result(body: Value, exit_code: u8) -> Self {
        Self {
            status: 200,
            exit_code: Some(exit_code),
            body,
        }
    }

    /// An answer (200), its JSON and its exit status.
    pub fn answer<A: Answer>(answer: &A) -> Self {
        Self::result(json_of(answer), answer.status().code())
    }
}

/// An answer's JSON, the command line's.
pub fn json_of<A: Answer>(answer: &A) -> Value {
    serde_json::to_value(answer).expect("an answer serialises")
}

/// The finished state of a job: its HTTP status, exit status (the command line's), the
/// message of an exit 1 or error, and the result (the command line's JSON, or the error
/// object).
#[derive(Debug, Clone)]
pub struct Outcome {
    pub status: u16,
    pub exit_code: u8,
    pub message: Option<String>,
    pub result: Value,
}

impl Outcome {
    /// An error reply as an outcome.
    pub fn error(status: u16, body: Value) -> Self {
        let e = &body["error"];
        Self {
            status,
            exit_code: e["exit_code"].as_u64().unwrap_or(3) as u8,
            message: e["message"].as_str().map(String::from),
            result: body,
        }
    }

    /// The answer of a run: its JSON (the command line's) and its exit status, with `message`
    /// when it meets no limit.
    pub fn answer<A: Answer>(answer: &A, message: Option<String>) -> Self {
        let status = answer.status();
        Self {
            status: 200,
            exit_code: status.code(),
            message: (status != ExitStatus::Success).then_some(message).flatten(),
            result: json_of(answer),
        }
    }

    pub fn of(r: Result<Outcome, RequestError>) -> Self {
        r.unwrap_or_else(|e| {
            let reply = request_error(&e);
            Self::error(reply.status, reply.body)
        })
    }
}

/// The JSON error object: the command line's keys, `allowed` when there is a range to give.
pub fn error_body(message: &str, field: Option<String>, exit_code: Option<u8>) -> Value {
    json!({"error": {"message": message, "field": field, "exit_code": exit_code}})
}

/// The HTTP status of an exit status.
pub fn http_status(s: ExitStatus) -> u16 {
    match s {
        ExitStatus::Success => 200,
        ExitStatus::Input => 400,
        ExitStatus::Unmet => 422,
        ExitStatus::Solver => 500,
    }
}

/// An input error as a reply (400).
pub fn input_error(e: &InputError) -> Reply {
    request_error(&RequestError::Input(e.clone()))
}

/// A request's error as a reply.
pub fn request_error(e: &RequestError) -> Reply {
    let status = e.status();
    let message = advisor::units::shorten_words(&e.describe(&KEYS));
    let mut body = error_body(&message, e.field(&KEYS), Some(status.code()));
    if let Some(InputError::OutOfRange { range, .. }) = e.input() {
        body["error"]["allowed"] = range.clone().into();
    }
    Reply {
        status: http_status(status),
        exit_code: Some(status.code()),
        body,
    }
}

/// A refusal of the server's own (not of the request's content): `status`, and the message.
pub fn refusal(status: u16, message: &str) -> Reply {
    Reply {
        status,
        exit_code: None,
        body: error_body(message, None, None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_key_and_the_range() {
        let e = InputError::out_of_range(Field::param("mass"), "-1 kg", "> 0");
        let r = input_error(&e);
        assert_eq!(r.status, 400);
        assert_eq!(r.body["error"]["field"], "mass");
        assert_eq!(r.body["error"]["allowed"], "> 0");
        assert_eq!(r.body["error"]["exit_code"], 2);
        assert_eq!(
            KEYS.field(&Field::item("bounds", "opening")),
            "bounds.opening"
        );
    }
}
