//! `nurse-ctl ui`: the therapist's and the patient's interface, a local web application served
//! from the binary (pages embedded, nothing fetched from elsewhere, usable offline).
//!
//! - [`access`]: who may use the API: loopback only, or a token printed at start.
//! - [`api`]: the JSON API; each handler calls the library functions the command line calls.
//! - [`runs`]: one run at a time on a thread of its own, the live channel, the emergency stop
//!   and the dead man.
//! - [`history`]: a session's tracking and the progress figures, from the logs.
//! - [`assets`]: the pages (`src/ui/assets/`), compiled in.
//! - [`clinic`]: the clinic mode (`--clinic URL`): the view across devices, from the clinic's
//!   database, with no device behind it.
//!
//! The pages: `/` the therapist's (patients, prescriptions, the exercise library with its
//! preview over the workspace, the device, runs and the emergency stop, history) and
//! `/patient.html` the patient's (full screen: the target, the hand and its trail, the
//! repetition and the score). Both hold the WebSocket `/api/live` open and answer its samples,
//! which is what the dead man listens for. `docs/ui.md` describes the pages and the API.

pub mod access;
pub mod api;
pub mod assets;
pub mod clinic;
pub mod error;
pub mod history;
pub mod runs;

use std::net::SocketAddr;
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use axum::Router;
use axum::extract::State;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::response::Response;
use axum::routing::{any, get, post};
use serde_json::Value;
use tokio::sync::broadcast::error::RecvError;

use crate::cli::GlobalOptions;
use crate::config::Config;

/// Everything a handler reaches.
pub struct Ui {
    /// The device configuration.
    pub config: Config,
    /// The global options the server was started with (`--port`, `--data-dir`, ...).
    pub global: GlobalOptions,
    /// The access rule.
    pub access: access::Access,
    /// The runs and the live channel.
    pub runs: Arc<runs::Runs>,
    /// The workspace map, computed at the first request.
    pub workspace: OnceLock<Value>,
    /// The clinic's database, in clinic mode (`--clinic`): then there is no device.
    pub clinic: Option<Arc<clinic::ClinicDb>>,
}

/// The handlers' state.
pub type AppState = Arc<Ui>;

/// How often the server looks whether a stop signal asks it to end.
const SIGNAL_POLL: Duration = Duration::from_millis(100);

/// The application: pages and API (the clinic's, in clinic mode).
pub fn router(state: AppState) -> Router {
    if state.clinic.is_some() {
        return clinic_router(state);
    }
    let api = Router::new()
        .route("/exercises", get(api::exercises))
        .route("/preview", post(api::preview))
        .route("/workspace", get(api::workspace))
        .route(
            "/patients",
            get(api::patients::patients).post(api::patients::add_patient),
        )
        .route(
            "/patients/{id}",
            get(api::patients::patient).put(api::patients::edit_patient),
        )
        .route(
            "/patients/{id}/prescriptions",
            post(api::patients::prescribe),
        )
        .route("/patients/{id}/progress", get(api::patients::progress))
        .route("/sessions", get(api::sessions::sessions))
        .route("/sessions/{id}", get(api::sessions::session))
        .route("/sessions/{id}/tracking", get(api::sessions::tracking))
        .route("/sessions/{id}/log", get(api::sessions::log))
        .route("/runs", post(api::start_run))
        .route("/run", get(api::run_state))
        .route("/stop", post(api::stop))
        .route("/device", get(api::device))
        .route("/home", post(api::homing::home))
        .route("/live", get(live))
        .fallback(no_endpoint)
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            access::guard,
        ));
    Router::new()
        .nest("/api", api)
        .fallback(assets::page)
        .with_state(state)
}

/// The application of a clinic server: the clinic's page and API; every endpoint of the
/// device answers 403 (there is none behind this server).
fn clinic_router(state: AppState) -> Router {
    let api = Router::new()
        .route("/exercises", get(api::exercises))
        .route("/clinic/status", get(clinic::status))
        .route("/clinic/patients", get(clinic::patients))
        .route("/clinic/patients/{id}", get(clinic::patient))
        .route("/clinic/patients/{id}/progress", get(clinic::progress))
        .route("/clinic/patients/{id}/latest", get(clinic::latest))
        .route(
            "/clinic/patients/{id}/prescriptions",
            get(clinic::prescriptions).post(clinic::prescribe),
        );
    let api = DEVICE_ENDPOINTS
        .iter()
        .fold(api, |api, path| api.route(path, any(clinic::no_device)))
        .fallback(no_endpoint)
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            access::guard,
        ));
    Router::new()
        .nest("/api", api)
        .fallback(assets::clinic_page)
        .with_state(state)
}

/// The device's endpoints (under `/api`), refused on a clinic server.
const DEVICE_ENDPOINTS: &[&str] = &[
    "/preview",
    "/workspace",
    "/patients",
    "/patients/{*rest}",
    "/sessions",
    "/sessions/{*rest}",
    "/runs",
    "/run",
    "/stop",
    "/device",
    "/home",
    "/live",
];

async fn no_endpoint() -> error::ApiError {
    error::ApiError::status(
        axum::http::StatusCode::NOT_FOUND,
        "no such endpoint: docs/ui.md lists them",
    )
}

/// `GET /api/live`: the WebSocket every page keeps open: the state when it connects, then
/// `started`, `sample` (one per control cycle), `stop_pressed` and `ended` events as JSON text.
/// Pages answer with `{"type": "alive"}` (any text message counts) a few times a second while
/// samples come: the dead man's proof that someone is watching.
async fn live(State(state): State<AppState>, upgrade: WebSocketUpgrade) -> Response {
    upgrade.on_upgrade(move |socket| follow(state, socket))
}

async fn follow(state: AppState, mut socket: WebSocket) {
    let runs = state.runs.clone();
    // Subscribed before the state is read, so that nothing between the two is lost.
    let mut events = runs.subscribe();
    runs.connected();
    let hello = runs.state().to_string();
    if socket.send(Message::Text(hello.into())).await.is_ok() {
        loop {
            tokio::select! {
                event = events.recv() => match event {
                    Ok(text) => {
                        if socket.send(Message::Text(text.as_ref().into())).await.is_err() {
                            break;
                        }
                    }
                    // A slow page loses the oldest frames, not the connection.
                    Err(RecvError::Lagged(_)) => {}
                    Err(RecvError::Closed) => break,
                },
                incoming = socket.recv() => match incoming {
                    Some(Ok(Message::Close(_)) | Err(_)) | None => break,
                    // The page's answers to the samples: what keeps the dead man off.
                    Some(Ok(Message::Text(_))) => runs.heard(),
                    Some(Ok(_)) => {}
                },
            }
        }
    }
    runs.disconnected();
}

/// Serves the interface on `listen` until a stop signal (Ctrl-C, SIGTERM, SIGHUP), which also
/// stops a run under way; then waits for that run's smooth stop. With `clinic` (a therapist's
/// URL of the clinic database) it serves the clinic's view instead, with no device.
///
/// # Errors
/// The address cannot be listened on, the clinic database cannot be used (a refusal: a bad
/// URL, no server, a failed login, a schema of another version, a role that is not a
/// therapist's), or the server fails.
pub fn serve(
    listen: SocketAddr,
    config: &Config,
    global: &GlobalOptions,
    clinic: Option<&str>,
) -> anyhow::Result<()> {
    // Checked before anything listens: a clinic server that cannot reach its database says so
    // and ends (exit 2), rather than serve pages that can show nothing.
    let clinic = clinic
        .map(|url| {
            clinic::ClinicDb::open(url)
                .map(Arc::new)
                .map_err(crate::commands::clinic::into_anyhow)
        })
        .transpose()?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    // A person watches these runs: the simulated device keeps to the wall clock.
    let global = &GlobalOptions {
        sim_wall_clock: true,
        ..global.clone()
    };
    runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind(listen).await.map_err(|e| {
            crate::failure::Refusal::new(format!(
                "cannot listen on {listen}: {e}; choose another address with --listen"
            ))
        })?;
        let bound = listener.local_addr()?;
        let access = access::Access::for_address(bound)?;
        let state = Arc::new(Ui {
            config: config.clone(),
            global: global.clone(),
            runs: runs::Runs::new(config.clone(), global.clone()),
            access,
            workspace: OnceLock::new(),
            clinic,
        });
        announce(bound, &state);
        if state.clinic.is_none() {
            tokio::spawn(state.runs.clone().watch_dead_man());
        }
        let runs = state.runs.clone();
        axum::serve(listener, router(state))
            .with_graceful_shutdown(async {
                while !crate::stop::signalled() {
                    tokio::time::sleep(SIGNAL_POLL).await;
                }
            })
            .await?;
        // The signal pressed the run's stop too; wait for its smooth stop and its session row.
        while runs.under_way() {
            tokio::time::sleep(SIGNAL_POLL).await;
        }
        anyhow::Ok(())
    })
}

/// Prints where to open the pages (on stdout, one line each, so a script can read them). The
/// token, off loopback, is in the address's fragment (`#token=`), which a browser never sends
/// to a server: it stays out of request logs, and the page drops it from its address at once.
fn announce(bound: SocketAddr, state: &Ui) {
    let host = if bound.ip().is_unspecified() {
        "THIS-COMPUTER".to_owned()
    } else {
        match bound {
            SocketAddr::V4(a) => a.ip().to_string(),
            SocketAddr::V6(a) => format!("[{}]", a.ip()),
        }
    };
    let base = format!("http://{host}:{}", bound.port());
    let fragment = state
        .access
        .token
        .as_ref()
        .map_or(String::new(), |t| format!("#token={t}"));
    println!("therapist: {base}/{fragment}");
    if state.clinic.is_none() {
        println!("patient:   {base}/patient.html{fragment}");
    }
    if let Some(token) = &state.access.token {
        println!("token:     {token}");
    }
    match &state.clinic {
        Some(db) => eprintln!(
            "nurse-ctl ui: serving the clinic's view as role {} (no device here); Ctrl-C ends it",
            db.therapist.role
        ),
        None => {
            eprintln!("nurse-ctl ui: serving; Ctrl-C ends it (and stops a run under way smoothly)")
        }
    }
}
