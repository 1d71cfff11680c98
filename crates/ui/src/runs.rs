//! Runs started from the interface: one at a time, on a thread of their own (the run loop is
//! blocking code and never runs on the server's workers), watched live over the WebSocket, and
//! stopped by the emergency stop (the button, Space or Escape) or by the dead man.
//!
//! Every stop from the interface presses the data folder's emergency-stop file, exactly as
//! `nurse-ctl estop` does: the run's watcher sees it within 10 ms and the run loop ends in the
//! smooth stop of `Player::stop`, motors off. The dead man presses it when no page has been
//! heard from for [`DEAD_MAN`] while a run is under way: a page answers the samples it receives
//! on the live channel (`{"type": "alive"}`, a few times a second), so a closed page, a lost
//! connection and a frozen one (a hung tab, a page kept in the browser's back-forward cache
//! with its socket open) all count as gone.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use serde::Serialize;
use serde_json::{Value, json};
use tokio::sync::{broadcast, oneshot};

use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::data::{CommandStore, data_dir};
use nurse_app::run::exercise::{ExerciseRequest, run_exercise_live};
use nurse_app::run::live::{LiveSample, LiveSink, RunStarted};
use nurse_app::run::ride_request::RideRequest;
use nurse_app::stop::{ESTOP_FILE, EmergencyStop, EstopFile, HolderSignal};

/// A run started from the interface stops when no page has been heard from this long.
pub const DEAD_MAN: Duration = Duration::from_secs(2);

/// How often the dead man looks.
const DEAD_MAN_POLL: Duration = Duration::from_millis(50);

/// Frames a slow reader of the live channel may fall behind before it loses the oldest
/// (a few seconds at 50 cycles per second).
const LIVE_BUFFER: usize = 256;

/// What the run slot holds.
#[derive(Debug, Clone)]
enum Slot {
    /// No run; the device is free.
    Idle,
    /// The device panel is reading the boards.
    Reading,
    /// A run is being checked and brought up.
    Starting,
    /// A run is moving.
    Running(Box<RunStarted>),
}

/// Why a run could not start, for the handler to answer.
pub enum StartError {
    /// Another run, or a status read, holds the device (409).
    Busy(String),
    /// The library's error: a refusal (400) or a failure (500).
    Failed(anyhow::Error),
}

/// The interface's runs, and the live channel every page listens to.
pub struct Runs {
    slot: Mutex<Slot>,
    /// The last run's result (its `ExerciseResult`, or the error that ended it).
    last: Mutex<Option<Value>>,
    /// The last sample of the run under way (the device panel's positions).
    last_sample: Mutex<Option<LiveSample>>,
    /// The last read of the boards (`status --json`) and when, ms since the Unix epoch.
    last_read: Mutex<Option<(Value, u128)>>,
    /// Pages with the live channel open.
    clients: AtomicUsize,
    /// When a page was last heard from (or a run last started).
    last_heard: Mutex<Instant>,
    /// Whether the dead man pressed the stop for the run under way.
    dead_man_pressed: AtomicBool,
    /// When the run under way last cycled (or started), for systemd's watchdog.
    last_cycle: Mutex<Instant>,
    /// The emergency stop of the run under way, pressed in memory by every stop from the
    /// interface before the data folder's file is.
    stop: Mutex<Option<EmergencyStop>>,
    events: broadcast::Sender<Arc<str>>,
    config: Config,
    global: Context,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Runs {
    /// No run yet.
    #[must_use]
    pub fn new(config: Config, global: Context) -> Arc<Self> {
        let (events, _) = broadcast::channel(LIVE_BUFFER);
        Arc::new(Self {
            slot: Mutex::new(Slot::Idle),
            last: Mutex::new(None),
            last_sample: Mutex::new(None),
            last_read: Mutex::new(None),
            clients: AtomicUsize::new(0),
            last_heard: Mutex::new(Instant::now()),
            dead_man_pressed: AtomicBool::new(false),
            last_cycle: Mutex::new(Instant::now()),
            stop: Mutex::new(None),
            events,
            config,
            global,
        })
    }

    /// Sends an event to every page.
    fn send(&self, event: &Value) {
        // No page listening is no error.
        let _ = self.events.send(Arc::from(event.to_string()));
    }

    /// The process that holds the data folder's run lock, if it is not this server: a run
    /// from the command line, or another `nurse-ctl ui`, on the same folder.
    fn run_elsewhere(&self) -> Option<u32> {
        nurse_app::lock::run_under_way(&data_dir(&self.global))
            .filter(|pid| *pid != std::process::id())
    }

    /// The state a page is sent when it connects, and `GET /api/run` answers: `elsewhere` (and
    /// its `pid`) while another process runs on this data folder.
    #[must_use]
    pub fn state(&self) -> Value {
        let slot = lock(&self.slot).clone();
        let elsewhere = matches!(slot, Slot::Idle | Slot::Reading)
            .then(|| self.run_elsewhere())
            .flatten();
        let (state, run) = match slot {
            Slot::Idle | Slot::Reading if elsewhere.is_some() => ("elsewhere", None),
            Slot::Idle | Slot::Reading => ("idle", None),
            Slot::Starting => ("starting", None),
            Slot::Running(run) => ("running", Some(run)),
        };
        json!({
            "type": "state",
            "state": state,
            "elsewhere_pid": elsewhere,
            "run": run,
            "last": *lock(&self.last),
            "sample": *lock(&self.last_sample),
            "clients": self.clients.load(Ordering::SeqCst),
        })
    }

    /// Whether a run is being started or is moving.
    #[must_use]
    pub fn under_way(&self) -> bool {
        matches!(*lock(&self.slot), Slot::Starting | Slot::Running(_))
    }

    /// The last read of the boards and when (ms since the Unix epoch), if any.
    #[must_use]
    pub fn last_read(&self) -> Option<(Value, u128)> {
        lock(&self.last_read).clone()
    }

    /// The last sample of the run under way, if any.
    #[must_use]
    pub fn last_sample(&self) -> Option<LiveSample> {
        *lock(&self.last_sample)
    }

    /// Takes the device for a status read; `None` while a run holds it. The device is given
    /// back when the guard drops.
    #[must_use]
    pub fn reading(self: &Arc<Self>) -> Option<ReadingGuard> {
        let mut slot = lock(&self.slot);
        matches!(*slot, Slot::Idle).then(|| {
            *slot = Slot::Reading;
            ReadingGuard(Arc::clone(self))
        })
    }

    /// The live channel: a receiver of every event from now on.
    #[must_use]
    pub fn subscribe(&self) -> broadcast::Receiver<Arc<str>> {
        self.events.subscribe()
    }

    /// A page opened the live channel. Opening it is no answer: a client that only reconnects
    /// does not keep the dead man off.
    pub fn connected(&self) {
        self.clients.fetch_add(1, Ordering::SeqCst);
    }

    /// A page said something on the live channel: it is alive.
    pub fn heard(&self) {
        *lock(&self.last_heard) = Instant::now();
    }

    /// A page closed it.
    pub fn disconnected(&self) {
        self.clients.fetch_sub(1, Ordering::SeqCst);
    }

    /// Presses the emergency stop, as `nurse-ctl estop` does: this server's run in memory, the
    /// data folder's file, and when the file cannot be written (a full disk), the fallback
    /// `estop` has too: the run lock's holder is sent SIGTERM.
    ///
    /// # Errors
    /// Nothing could be pressed: no run of this server's, the file cannot be written and no
    /// other run could be signalled.
    pub fn press_stop(&self, why: &str) -> std::io::Result<Pressed> {
        // This server's run first, in memory: it stops even if the file cannot be written.
        let run_stopped = lock(&self.stop)
            .as_ref()
            .map(EmergencyStop::press)
            .is_some();
        let dir = data_dir(&self.global);
        let filed = nurse_app::stop::press_file(&dir);
        self.send(&json!({ "type": "stop_pressed", "by": why }));
        let Err(e) = filed else {
            return Ok(Pressed { signalled: None });
        };
        match nurse_app::stop::signal_run_holder(&dir) {
            HolderSignal::Sent(pid) => {
                eprintln!(
                    "nurse-ctl ui: the emergency-stop file cannot be written ({e}); the run under way (pid {pid}) was sent SIGTERM and stops"
                );
                Ok(Pressed {
                    signalled: Some(pid),
                })
            }
            // This server's own run holds the lock: pressed in memory above.
            HolderSignal::Ours | HolderSignal::NoRun if run_stopped => {
                eprintln!(
                    "nurse-ctl ui: the run is stopping; the emergency-stop file could not be written for other runs on this data folder: {e}"
                );
                Ok(Pressed { signalled: None })
            }
            other => Err(std::io::Error::new(e.kind(), format!("{e}; {other}"))),
        }
    }

    /// Ends a run's hold on the slot and on its emergency stop.
    fn free(&self) {
        *lock(&self.stop) = None;
        *lock(&self.slot) = Slot::Idle;
    }

    /// Checks and starts `request` on a thread of its own, with VARONE on F if `ride` asks for
    /// it (the 5-DoF session); answers once it moves (the session has started) or could not
    /// start.
    ///
    /// # Errors
    /// [`StartError`].
    pub async fn start(
        self: &Arc<Self>,
        request: ExerciseRequest,
        ride: Option<RideRequest>,
    ) -> Result<RunStarted, StartError> {
        {
            let mut slot = lock(&self.slot);
            match &*slot {
                Slot::Idle if let Some(pid) = self.run_elsewhere() => {
                    return Err(StartError::Busy(format!(
                        "a run from another process (pid {pid}) holds this data folder's device: wait for it to end or press the emergency stop"
                    )));
                }
                Slot::Idle => {
                    // A press from the interface from here on stops the run, in memory.
                    *lock(&self.stop) = Some(EmergencyStop::new());
                    *slot = Slot::Starting;
                }
                Slot::Reading => {
                    return Err(StartError::Busy(
                        "the device panel is reading the boards: try again in a moment".into(),
                    ));
                }
                Slot::Starting | Slot::Running(_) => {
                    return Err(StartError::Busy(
                        "a run is under way: one device, one run; wait for it to end or press the emergency stop".into(),
                    ));
                }
            }
        }
        // The emergency-stop file counts from this request on, as from a command's start: a
        // press while the run is checked and brought up stops it. Reading the file is disk
        // work, kept off the server's workers.
        let estop = data_dir(&self.global).join(ESTOP_FILE);
        if let Err(e) =
            tokio::task::spawn_blocking(move || EstopFile::note_command_start(estop)).await
        {
            self.free();
            return Err(StartError::Failed(anyhow::anyhow!(
                "cannot note the emergency-stop file: {e}"
            )));
        }
        self.heard();
        self.dead_man_pressed.store(false, Ordering::SeqCst);
        *lock(&self.last_sample) = None;
        let (answer, answered) = oneshot::channel();
        let runs = Arc::clone(self);
        let spawned = std::thread::Builder::new()
            .name("ui-run".into())
            .spawn(move || runs.run(&request, ride, answer));
        if let Err(e) = spawned {
            self.free();
            return Err(StartError::Failed(anyhow::anyhow!(
                "cannot start the run's thread: {e}"
            )));
        }
        match answered.await {
            Ok(answer) => answer,
            Err(_) => Err(StartError::Failed(anyhow::anyhow!(
                "the run ended before it could say whether it started"
            ))),
        }
    }

    /// The run's thread: the checks, the run, and its end for every page.
    fn run(
        self: &Arc<Self>,
        request: &ExerciseRequest,
        ride: Option<RideRequest>,
        answer: oneshot::Sender<Result<RunStarted, StartError>>,
    ) {
        // A panic on this thread frees the slot too.
        let _free = FreeOnDrop(Arc::clone(self));
        let stop = lock(&self.stop).clone().unwrap_or_default();
        let sink = Broadcast {
            runs: Arc::clone(self),
            answer: Mutex::new(Some(answer)),
        };
        // One store for the run: the patient's prescription, the session and the sync after it.
        let store = CommandStore::new(&self.global);
        // The one place a run's VARONE part becomes the ride: the levels and motion as the
        // command line chooses and checks them.
        let outcome = ride
            .map(|r| r.ride(request.patient.as_deref(), &self.config, &store))
            .transpose()
            .and_then(|ride| {
                run_exercise_live(
                    request,
                    ride,
                    &sink,
                    &stop,
                    &self.config,
                    &self.global,
                    &store,
                )
            });
        let ended = match outcome {
            Ok(result) => {
                let mut result = serde_json::to_value(&result).unwrap_or(Value::Null);
                if self.dead_man_pressed.load(Ordering::SeqCst)
                    && let Some(doc) = result.as_object_mut()
                {
                    doc.insert(
                        "stopped_by".into(),
                        json!("dead man: no interface heard from for 2 s"),
                    );
                }
                result
            }
            Err(e) => {
                let line = nurse_app::failure::one_line(&format!("{e:#}"));
                let refused = e.downcast_ref::<nurse_app::failure::Refusal>().is_some();
                match lock(&sink.answer).take() {
                    // It never moved: the request's answer says why.
                    Some(answer) => {
                        self.free();
                        drop(answer.send(Err(StartError::Failed(e))));
                        return;
                    }
                    None => json!({ "error": line, "refused": refused }),
                }
            }
        };
        let stored = ended.get("session").is_some_and(|s| !s.is_null());
        *lock(&self.last) = Some(ended.clone());
        self.free();
        self.send(&json!({ "type": "ended", "result": ended }));
        // As after `exercise run`: a stored session goes to the clinic the configuration names,
        // on this thread, after the pages have the end; a failed sync is one notice line.
        if stored {
            nurse_app::sync::after_session(&self.config, &store);
        }
    }

    /// The dead man: presses the stop when a run is under way and no page has been heard from
    /// for [`DEAD_MAN`]. Runs until the server ends.
    pub async fn watch_dead_man(self: Arc<Self>) {
        let mut tick = tokio::time::interval(DEAD_MAN_POLL);
        let mut watchdog = super::watchdog::Watchdog::from_env();
        loop {
            tick.tick().await;
            let running = matches!(*lock(&self.slot), Slot::Running(_));
            watchdog.beat(running.then(|| lock(&self.last_cycle).elapsed()));
            let silent_for = lock(&self.last_heard).elapsed();
            // Only once the run has started: nothing moves before, and a slow bring-up (the
            // device, the approach's plan) is not a page gone.
            if silent_for >= DEAD_MAN
                && matches!(*lock(&self.slot), Slot::Running(_))
                && !self.dead_man_pressed.swap(true, Ordering::SeqCst)
            {
                eprintln!(
                    "nurse-ctl ui: no interface heard from for {:.1} s: emergency stop",
                    silent_for.as_secs_f64()
                );
                // The file press syncs to disk: off the server's workers (the run's own stop
                // is pressed in memory first, inside it).
                let runs = Arc::clone(&self);
                let pressed = tokio::task::spawn_blocking(move || runs.press_stop("dead_man"))
                    .await
                    .unwrap_or_else(|e| Err(std::io::Error::other(e.to_string())));
                if let Err(e) = pressed {
                    eprintln!("nurse-ctl ui: the dead man cannot press the emergency stop: {e}");
                    self.dead_man_pressed.store(false, Ordering::SeqCst);
                }
            }
        }
    }
}

/// Frees the run slot when the run's thread panics (its normal ends free it themselves, before
/// they say so: freeing it again here could free the next run's).
struct FreeOnDrop(Arc<Runs>);

impl Drop for FreeOnDrop {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.free();
        }
    }
}

/// What a press of the emergency stop did beyond this server's own run.
#[derive(Debug, Clone, Copy)]
pub struct Pressed {
    /// The run from another process that was sent SIGTERM (the file could not be written).
    pub signalled: Option<u32>,
}

/// Gives the device back after a status read.
pub struct ReadingGuard(Arc<Runs>);

impl ReadingGuard {
    /// Keeps `status`, the boards as just read, for `GET /api/device`.
    pub fn read(&self, status: Value) {
        let at_ms = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_millis());
        *lock(&self.0.last_read) = Some((status, at_ms));
    }
}

impl Drop for ReadingGuard {
    fn drop(&mut self) {
        let mut slot = lock(&self.0.slot);
        if matches!(*slot, Slot::Reading) {
            *slot = Slot::Idle;
        }
    }
}

/// The live view of one run: every page gets its start and its samples.
struct Broadcast {
    runs: Arc<Runs>,
    answer: Mutex<Option<oneshot::Sender<Result<RunStarted, StartError>>>>,
}

#[derive(Serialize)]
struct Tagged<'a, T: Serialize> {
    #[serde(rename = "type")]
    kind: &'static str,
    #[serde(flatten)]
    body: &'a T,
}

impl LiveSink for Broadcast {
    fn started(&self, run: &RunStarted) {
        // The dead man counts from here, where the arm is about to move.
        self.runs.heard();
        *lock(&self.runs.last_cycle) = Instant::now();
        *lock(&self.runs.slot) = Slot::Running(Box::new(run.clone()));
        if let Some(answer) = lock(&self.answer).take() {
            let _ = answer.send(Ok(run.clone()));
        }
        self.runs.send(
            &serde_json::to_value(Tagged {
                kind: "started",
                body: run,
            })
            .unwrap_or(Value::Null),
        );
    }

    fn sample(&self, sample: &LiveSample) {
        if let Ok(mut at) = self.runs.last_cycle.try_lock() {
            *at = Instant::now();
        }
        // Never wait for the device panel: skip the copy if it is being read.
        if let Ok(mut last) = self.runs.last_sample.try_lock() {
            *last = Some(*sample);
        }
        if let Ok(text) = serde_json::to_string(&Tagged {
            kind: "sample",
            body: sample,
        }) {
            let _ = self.runs.events.send(Arc::from(text));
        }
    }
}
