//! The API's errors as the command line's: a [`Refusal`] (nothing moved) is a 400 with its one
//! line and the limit it names, as `--json` prints it; anything else is a 500 with its line.

use axum::Json;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};

use crate::failure::Refusal;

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

impl From<anyhow::Error> for ApiError {
    fn from(err: anyhow::Error) -> Self {
        let message = crate::failure::one_line(&format!("{err:#}"));
        match err.downcast_ref::<Refusal>() {
            Some(refusal) => Self {
                status: StatusCode::BAD_REQUEST,
                message,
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
