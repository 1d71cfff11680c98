//! The API's errors as the command line's: a [`Refusal`] (nothing moved) is a 400 with its one
//! line and the limit it names, as `--json` prints it; anything else is a 500 with its line.

use axum::Json;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};

use nurse_app::failure::Refusal;

/// An error answer: a status and one line.
#[derive(Debug)]
pub struct ApiError {
    status: StatusCode,
    message: String,
    limit: Option<&'static str>,
}

impl ApiError {
    /// An answer with `status` and `message`.
    pub fn status(status: StatusCode, message: impl Into<String>) -> Self {
        Self {
            status,
            message: message.into(),
            limit: None,
        }
    }

    /// A 400 for input the interface refuses before it reaches the library (a body that is
    /// not the JSON the endpoint takes).
    pub fn bad_request(message: impl Into<String>) -> Self {
        Self::status(StatusCode::BAD_REQUEST, message)
    }

    /// Its one line.
    #[must_use]
    pub fn message(&self) -> &str {
        &self.message
    }
}

/// The command line's options of a customisation, as the API's fields name them.
const FIELDS: &[(&str, &str)] = &[
    ("--repeat", "repeat"),
    ("--scale", "scale"),
    ("--center", "center_mm"),
    ("--duration", "duration_s"),
    ("--patient", "patient"),
    ("--varone-levels", "varone.levels"),
    ("--varone-motion", "varone.motion"),
];

/// A library refusal's line as the API says it: the options of `exercise run` it names are the
/// body's fields here (`--duration 0.1` is `duration_s 0.1`); nothing else changes.
fn in_api_words(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let mut rest = line;
    'scan: while let Some(at) = rest.find("--") {
        out.push_str(&rest[..at]);
        let tail = &rest[at..];
        for (option, field) in FIELDS {
            let ends = tail
                .strip_prefix(option)
                .is_some_and(|after| !after.starts_with(|c: char| c.is_alphanumeric() || c == '-'));
            if ends {
                out.push_str(field);
                rest = &tail[option.len()..];
                continue 'scan;
            }
        }
        out.push_str("--");
        rest = &tail[2..];
    }
    out.push_str(rest);
    out
}

impl From<anyhow::Error> for ApiError {
    fn from(err: anyhow::Error) -> Self {
        let message = nurse_app::failure::one_line(&format!("{err:#}"));
        match err.downcast_ref::<Refusal>() {
            Some(refusal) => Self {
                status: StatusCode::BAD_REQUEST,
                message: in_api_words(&message),
                limit: refusal.limit,
            },
            None => Self::status(StatusCode::INTERNAL_SERVER_ERROR, message),
        }
    }
}

impl From<Refusal> for ApiError {
    fn from(refusal: Refusal) -> Self {
        anyhow::Error::from(refusal).into()
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = serde_json::json!({ "error": self.message, "limit": self.limit });
        (self.status, Json(body)).into_response()
    }
}

/// What a handler answers.
pub type ApiResult<T> = Result<T, ApiError>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refusal_names_the_bodys_fields_not_the_command_lines_options() {
        assert_eq!(
            in_api_words(
                "exercise circle: --duration 0.1 s is shorter; fewer repetitions (--repeat) or a larger --scale"
            ),
            "exercise circle: duration_s 0.1 s is shorter; fewer repetitions (repeat) or a larger scale"
        );
        // Other options, and words that only begin like one, are left alone.
        assert_eq!(
            in_api_words("choose another folder with --data-dir; --scaled --patients -- x"),
            "choose another folder with --data-dir; --scaled --patients -- x"
        );
        assert_eq!(
            in_api_words("--varone-levels: resistance level 11 is above the top level 10"),
            "varone.levels: resistance level 11 is above the top level 10"
        );
    }
}
