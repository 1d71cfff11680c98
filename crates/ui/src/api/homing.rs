//! The device panel's homing: `POST /api/home` runs `nurse-ctl home` for the therapist who
//! has put the arm at the home alignment mark and said so. The panel's homed-or-not comes
//! from the data folder's record ([`recorded_state`]), never from the bus.

use axum::Json;
use axum::body::Bytes;
use axum::extract::State;
use axum::http::StatusCode;
use serde::Deserialize;
use serde_json::{Value, json};

use super::{blocking, body};
use crate::AppState;
use crate::error::{ApiError, ApiResult};
use nurse_app::Context;
use nurse_app::run::homing::plan::HomingPlan;
use nurse_app::run::homing::{RecordedState, recorded_state};

/// The body of `POST /api/home`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HomeRequest {
    /// The therapist's word: the arm stands at the home alignment mark, motors off, nothing
    /// in its way.
    at_mark: bool,
    /// Commissioning (`home --commission`).
    #[serde(default)]
    commission: bool,
}

/// The homing state for `GET /api/device`, from the record alone.
#[must_use]
pub fn panel_state(global: &Context) -> RecordedState {
    recorded_state(&nurse_app::data::data_dir(global), global.port.as_deref())
}

/// `POST /api/home`: homes the device (200 with `home`'s result), or why not (400 refused or
/// stopped, 409 a run under way).
pub async fn home(State(state): State<AppState>, bytes: Bytes) -> ApiResult<Json<Value>> {
    let request: HomeRequest = body(&bytes)?;
    if !request.at_mark {
        return Err(ApiError::bad_request(
            "homing needs the therapist's word that the arm stands at the home alignment mark \
             with the motors off: confirm it (at_mark: true)",
        ));
    }
    let guard = state.runs.reading().ok_or_else(|| {
        ApiError::status(
            StatusCode::CONFLICT,
            "a run holds the device: stop it before homing",
        )
    })?;
    let (config, global) = (state.config.clone(), state.global.clone());
    blocking(move || {
        let plan = HomingPlan::check(request.commission, &global)?;
        let report = plan.home(&config, &global);
        drop(guard);
        Ok(Json(json!({ "homed": report? })))
    })
    .await
}
