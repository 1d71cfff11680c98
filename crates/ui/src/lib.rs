//! `nurse-ctl ui`: the therapist's and the patient's interface, a local web application served
//! from the binary (pages embedded, nothing fetched from elsewhere, usable offline). It sits
//! beside the command line over `nurse_app`, not on it: `nurse-ctl ui` calls [`serve`].
//!
//! - [`access`]: who may use the API: its owner, with the token printed at start (a one-time
//!   code in the printed addresses, exchanged for a session cookie).
//! - [`connections`]: the accept loop: header timeouts and the cap on connections not yet
//!   proven to be the owner's.
//! - [`api`]: the JSON API; each handler calls the `nurse_app` functions the command line
//!   calls.
//! - [`runs`]: one run at a time on a thread of its own, the live channel, the emergency stop
//!   and the dead man.
//! - [`history`]: a session's tracking and the progress figures: what the run stored with
//!   the session (VARONE's, the hand's speed and SPARC), else from its log.
//! - [`assets`]: the pages (`crates/ui/assets/`), compiled in.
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
pub mod connections;
pub mod error;
pub mod history;
pub mod runs;
pub mod watchdog;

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

use nurse_app::Context;
use nurse_app::config::Config;

/// Everything a handler reaches.
pub struct Ui {
    /// The device configuration.
    pub config: Config,
    /// The global options the server was started with (`--port`, `--data-dir`, ...).
    pub global: Context,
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
        .route("/sessions/{id}/varone", get(api::sessions::varone))
        .route("/defaults", get(api::defaults))
        .route("/sessions/{id}/log", get(api::sessions::log))
        .route("/runs", post(api::start_run))
        .route("/run", get(api::run_state))
        .route("/stop", post(api::stop))
        .route("/device", get(api::device))
        .route("/device/read", post(api::read_device))
        .route("/login", post(access::sign_in))
        .route("/home", post(api::homing::home))
        .route("/live", get(live))
        .fallback(no_endpoint)
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            access::guard,
        ));
    Router::new()
        .nest("/api", api)
        .route("/login", get(access::login))
        .fallback(assets::page)
        .with_state(state)
}

/// The application of a clinic server: the clinic's page and API; every endpoint of the
/// device answers 403 (there is none behind this server).
fn clinic_router(state: AppState) -> Router {
    let api = Router::new()
        .route("/exercises", get(api::exercises))
        .route("/login", post(access::sign_in))
        .route("/clinic/status", get(clinic::status))
        .route("/clinic/patients", get(clinic::patients))
        .route("/clinic/patients/{id}", get(clinic::patient))
        .route("/clinic/patients/{id}/progress", get(clinic::progress))
        .route("/clinic/patients/{id}/latest", get(clinic::latest))
        .route(
            "/clinic/patients/{id}/prescriptions",
            get(clinic::prescriptions).post(clinic::prescribe),
        )
        .route(
            "/clinic/patients/{id}/varone-prescriptions",
            get(clinic::varone_prescriptions).post(clinic::prescribe_varone),
        )
        .route(
            "/clinic/patients/{id}/sessions/{session}/log",
            get(clinic::session_log),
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
        .route("/login", get(access::login))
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
    "/device/read",
    "/home",
    "/live",
];

async fn no_endpoint() -> error::ApiError {
    error::ApiError::status(
        axum::http::StatusCode::NOT_FOUND,
        "no such endpoint: docs/ui.md lists them",
    )
}

/// The longest message a page may send on the live channel: its answers and its stop are a
/// few dozen bytes. A longer message, or a frame of one (fragments included), closes the
/// connection rather than be buffered (tungstenite's default is 64 MiB per connection).
pub const LIVE_MESSAGE_MAX_BYTES: usize = 1024;

/// `GET /api/live`: the WebSocket every page keeps open: the state when it connects, then
/// `started`, `sample` (one per control cycle), `stop_pressed` and `ended` events as JSON text.
/// Pages answer with `{"type": "alive"}` a few times a second while samples come: the dead
/// man's proof that someone is watching (connecting is no answer). `{"type": "stop"}` presses
/// the emergency stop over the connection the page already holds, answered `stop_answer`.
async fn live(State(state): State<AppState>, upgrade: WebSocketUpgrade) -> Response {
    upgrade
        .max_message_size(LIVE_MESSAGE_MAX_BYTES)
        .max_frame_size(LIVE_MESSAGE_MAX_BYTES)
        .on_upgrade(move |socket| follow(state, socket))
}

/// What a page says on the live channel.
fn is_stop(text: &str) -> bool {
    serde_json::from_str::<Value>(text).is_ok_and(|doc| doc["type"] == "stop")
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
                    Some(Ok(Message::Text(text))) if is_stop(&text) => {
                        let answer = api::press_stop(&runs, "button").await;
                        let answer = match answer {
                            Ok(doc) => serde_json::json!({ "type": "stop_answer", "answer": doc }),
                            Err(e) => serde_json::json!({ "type": "stop_answer", "error": e.message() }),
                        };
                        if socket.send(Message::Text(answer.to_string().into())).await.is_err() {
                            break;
                        }
                    }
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
    global: &Context,
    clinic: Option<&str>,
) -> anyhow::Result<()> {
    // Checked before anything listens: a clinic server that cannot reach its database says so
    // and ends (exit 2), rather than serve pages that can show nothing.
    let clinic = clinic
        .map(|url| {
            clinic::ClinicDb::open(url, config.clinic.ca_file.clone())
                .map(Arc::new)
                .map_err(nurse_app::failure::from_clinic)
        })
        .transpose()?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    // A person watches these runs: the simulated device keeps to the wall clock.
    let global = &Context {
        sim_wall_clock: true,
        ..global.clone()
    };
    runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind(listen).await.map_err(|e| {
            nurse_app::failure::Refusal::new(format!(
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
        announce(bound, &state)?;
        if state.clinic.is_none() {
            tokio::spawn(state.runs.clone().watch_dead_man());
        } else {
            // No run to watch: the pings say the server's runtime still turns.
            tokio::spawn(async {
                let mut dog = watchdog::Watchdog::from_env();
                while dog.enabled() {
                    dog.beat(None);
                    tokio::time::sleep(SIGNAL_POLL).await;
                }
            });
        }
        watchdog::ready();
        let runs = state.runs.clone();
        connections::serve(listener, router(state), async {
            while !nurse_app::stop::signalled() {
                tokio::time::sleep(SIGNAL_POLL).await;
            }
        })
        .await;
        watchdog::stopping();
        // The signal pressed the run's stop too; wait for its smooth stop and its session row.
        while runs.under_way() {
            tokio::time::sleep(SIGNAL_POLL).await;
        }
        anyhow::Ok(())
    })
}

/// Prints where to open the pages (on stdout, one line each, so a script can read them): each
/// address carries a one-time code of its own, spent by the browser that opens it for a session
/// cookie (so a patient view on another screen or a kiosk opens its own), then the token, for
/// scripts (`Authorization: Bearer`) and for a browser whose session ended.
///
/// # Errors
/// The system's random source cannot be read.
fn announce(bound: SocketAddr, state: &Ui) -> std::io::Result<()> {
    let host = if bound.ip().is_unspecified() {
        "THIS-COMPUTER".to_owned()
    } else {
        match bound {
            SocketAddr::V4(a) => a.ip().to_string(),
            SocketAddr::V6(a) => format!("[{}]", a.ip()),
        }
    };
    let base = format!("http://{host}:{}", bound.port());
    let access = &state.access;
    println!("therapist: {base}/login?code={}", access.new_code()?);
    if state.clinic.is_none() {
        println!(
            "patient:   {base}/login?code={}&page=patient",
            access.new_code()?
        );
    }
    println!("token:     {}", access.token);
    match &state.clinic {
        Some(db) => eprintln!(
            "nurse-ctl ui: serving the clinic's view as role {} (no device here); each address opens once; Ctrl-C ends it",
            db.therapist.role
        ),
        None => eprintln!(
            "nurse-ctl ui: serving; each address opens once; Ctrl-C ends it (and stops a run under way smoothly)"
        ),
    }
    Ok(())
}
