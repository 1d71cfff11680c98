//! The real handgrip's stream during a NURSE session (`exercise run --imu-port`, a
//! [`crate::Context`] with `imu_port` set): the 5-DoF session with the patient's own wrist.
//!
//! - The port is opened when the session is prepared: a port that is not there is refused
//!   before anything moves. The stream is asked for at the first cycle of the exercise (the
//!   handgrip's time zero is the exercise's), and read from then on by a thread of its own,
//!   which hands each read's samples over a channel: NURSE's loop only takes what has come,
//!   never waits on the handgrip.
//! - Each recorded cycle logs the samples that came since the last, on the run's clock (the
//!   exercise's first cycle plus the sensor's time): `/varone/imu` as the sensor gave it,
//!   `/varone/joints` the angles through the inverse kinematics with the prescription (no
//!   torques: the real handgrip measures none), `/varone/grip` the handgrip's pose in NURSE's
//!   frame from the motor angles measured in that cycle.
//! - A stream that ends before the exercise (a silent sensor, a closed port, a restarted
//!   handgrip) is a `/safety` event of kind `varone`; NURSE goes on, unless the session needs
//!   the wrist (`[varone] required = true`): then the cycle returns a
//!   [`CompanionFault`] and NURSE stops smoothly with the stream's reason.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, TryRecvError};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

use nurse_controller::varone::{AngleTracker, ImuSample, NEAR_SINGULAR_DEG, PrescribedMotion};
use nurse_kinematics::Geometry;
use nurse_kinematics::varone::VaroneGeometry;
use serde::Serialize;

use super::stream::{DEFAULT_SILENCE_S, End, HandgripStream, Health};
use crate::failure::Refusal;
use crate::run::CycleRecord;
use crate::run::fivedof::grip_pose;
use crate::run::live::LiveWrist;
use crate::run::player::{Companion, CompanionFault};
use crate::runlog::messages::{SafetyEvent, VaroneJoints};
use crate::runlog::{RunLog, Topic};

/// The `/safety` event's kind of a handgrip whose stream ended during the exercise.
pub const EVENT_KIND: &str = "varone";

/// How the handgrip's stream went, in the session's result (`varone.stream`).
#[derive(Debug, Clone, Serialize)]
pub struct StreamReport {
    /// The port, as given.
    pub port: String,
    /// How the stream ended: `duration` (with the exercise), `silent`, `closed`, `restart`.
    pub ended: &'static str,
    /// Why, for a stream that ended before the exercise did.
    pub reason: Option<String>,
    /// When it ended so, run time, s.
    pub ended_at_s: Option<f64>,
    /// The counts.
    #[serde(flatten)]
    pub health: Health,
}

impl StreamReport {
    /// The `stream_health` metadata record of the run's log.
    #[must_use]
    pub fn log_metadata(&self, end: &End) -> std::collections::BTreeMap<String, String> {
        self.health.log_metadata(end, self.reason.as_deref())
    }
}

/// What the reading thread hands the run loop.
enum Event {
    /// The samples of one read, in arrival order, on the sensor's clock.
    Samples(Vec<ImuSample>),
    /// The stream ended, with its health then.
    Ended(End, Health),
}

/// The stream before, during and after the exercise.
struct Reading {
    /// The opened port, until the exercise starts and a thread takes it.
    unstarted: Option<HandgripStream>,
    thread: Option<JoinHandle<(End, Health)>>,
    feed: Option<Receiver<Event>>,
    stop: Arc<AtomicBool>,
    path: String,
    silence_s: f64,
    required: bool,
    motion: PrescribedMotion,
    /// The exercise's first cycle, run time, s: the handgrip's time zero.
    start_s: Option<f64>,
    /// The samples logged, stamped in run time from the exercise's start.
    samples: Vec<ImuSample>,
    /// How the stream ended, and when (run time), once it has.
    ended: Option<(End, Health, f64)>,
    /// The latest sample's angles, for a live view.
    latest: Option<LiveWrist>,
    tracker: AngleTracker,
    nurse: Geometry,
    varone: VaroneGeometry,
}

/// The real handgrip of one 5-DoF session, shared between the run loop (which logs its
/// samples) and the caller (who reads its figures at the end).
#[derive(Clone)]
pub struct HandgripRide {
    state: Arc<Mutex<Reading>>,
}

impl HandgripRide {
    /// The handgrip on `path` for a session whose patient is prescribed `motion`, on NURSE of
    /// `nurse` geometry; `required`: the session stops with the stream.
    ///
    /// # Errors
    /// A [`Refusal`] for a port that is not there or cannot be opened.
    pub fn open(
        path: &str,
        motion: PrescribedMotion,
        nurse: Geometry,
        required: bool,
    ) -> Result<Self, Refusal> {
        let stream = HandgripStream::open(path, super::port::DEFAULT_BAUD, DEFAULT_SILENCE_S)?;
        let varone = VaroneGeometry::PROTOTYPE;
        Ok(Self {
            state: Arc::new(Mutex::new(Reading {
                unstarted: Some(stream),
                thread: None,
                feed: None,
                stop: Arc::new(AtomicBool::new(false)),
                path: path.to_owned(),
                silence_s: DEFAULT_SILENCE_S,
                required,
                motion,
                start_s: None,
                samples: Vec::new(),
                ended: None,
                latest: None,
                tracker: AngleTracker::new(varone, NEAR_SINGULAR_DEG),
                nurse,
                varone,
            })),
        })
    }

    /// The run loop's writer: starts the stream at the exercise's first cycle, then logs
    /// what has come at each.
    #[must_use]
    pub fn companion(&self) -> Companion {
        let state = Arc::clone(&self.state);
        Box::new(move |rec: &CycleRecord, log: &mut RunLog| {
            let mut reading = state.lock().unwrap_or_else(PoisonError::into_inner);
            reading.cycle(rec, log)
        })
    }

    /// The latest sample's angles, for a live view; none before the first.
    #[must_use]
    pub fn latest(&self) -> Option<LiveWrist> {
        self.state
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .latest
    }

    /// Stops the reading (the exercise is over) and returns the samples logged, in time
    /// order and stamped from the exercise's start, and how the stream went.
    #[must_use]
    pub fn finish(&self) -> (Vec<ImuSample>, StreamReport, End) {
        let mut reading = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        reading.stop.store(true, Ordering::Relaxed);
        let joined = reading.thread.take().map(JoinHandle::join);
        let (end, health, at) = match (reading.ended.take(), joined) {
            (Some(ended), _) => ended,
            (None, Some(Ok((end, health)))) => (end, health, f64::NAN),
            (None, Some(Err(_))) => (
                End::Closed("the handgrip's reading thread failed".to_owned()),
                Health::none(reading.silence_s),
                f64::NAN,
            ),
            // NURSE stopped before the exercise: the stream was never asked for.
            (None, None) => (
                End::Duration,
                reading
                    .unstarted
                    .as_ref()
                    .map_or(Health::none(reading.silence_s), HandgripStream::health),
                f64::NAN,
            ),
        };
        let reason = end.fault(reading.silence_s);
        let report = StreamReport {
            port: reading.path.clone(),
            ended: end.word(),
            ended_at_s: reason.as_ref().map(|_| at).filter(|t| t.is_finite()),
            reason,
            health,
        };
        let mut samples = std::mem::take(&mut reading.samples);
        samples.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        samples.dedup_by(|a, b| a.t_s == b.t_s);
        (samples, report, end)
    }
}

impl Reading {
    fn cycle(&mut self, rec: &CycleRecord, log: &mut RunLog) -> anyhow::Result<()> {
        let start_s = *self.start_s.get_or_insert(rec.t_s);
        if let Some(stream) = self.unstarted.take() {
            let (to_loop, feed) = mpsc::channel();
            let stop = Arc::clone(&self.stop);
            self.feed = Some(feed);
            self.thread = Some(std::thread::spawn(move || read(stream, &to_loop, &stop)));
        }
        let Some(feed) = self.feed.as_ref() else {
            return Ok(());
        };
        let mut came = Vec::new();
        let mut ended = None;
        loop {
            match feed.try_recv() {
                Ok(Event::Samples(s)) => came.extend(s),
                Ok(Event::Ended(end, health)) => ended = Some((end, health)),
                Err(TryRecvError::Empty | TryRecvError::Disconnected) => break,
            }
        }
        for sample in came {
            self.log_sample(start_s, sample, rec, log)?;
        }
        let Some((end, health)) = ended else {
            return Ok(());
        };
        self.feed = None;
        let reason = end.fault(self.silence_s);
        self.ended = Some((end, health, rec.t_s));
        let Some(reason) = reason else {
            return Ok(());
        };
        if self.required {
            return Err(CompanionFault {
                kind: EVENT_KIND,
                reason: format!("VARONE is required ([varone] required = true): {reason}"),
            }
            .into());
        }
        log.write(
            Topic::Safety,
            Duration::from_secs_f64(rec.t_s),
            &SafetyEvent {
                t_s: rec.t_s,
                kind: EVENT_KIND.to_owned(),
                message: reason,
                action: "nurse_continues".to_owned(),
            },
        )
    }

    /// Logs one sample, stamped in run time, and keeps it.
    fn log_sample(
        &mut self,
        start_s: f64,
        mut sample: ImuSample,
        rec: &CycleRecord,
        log: &mut RunLog,
    ) -> anyhow::Result<()> {
        let exercise_t_s = sample.t_s;
        sample.t_s += start_s;
        let t = Duration::from_secs_f64(sample.t_s);
        log.write(
            Topic::VaroneImu,
            t,
            &crate::varone_stream::to_message(&sample),
        )?;
        if let Ok(r) = self.tracker.update(sample.orientation) {
            let angles_deg = r.angles.anatomical().to_degrees();
            let [pronosupination_deg, deviation_deg, flexion_deg] = angles_deg;
            let prescribed_deg = self.motion.angle_deg(exercise_t_s);
            self.latest = Some(LiveWrist {
                t_s: sample.t_s,
                joint: self.motion.joint.name(),
                angles_deg,
                prescribed_deg,
            });
            log.write(
                Topic::VaroneJoints,
                t,
                &VaroneJoints {
                    t_s: sample.t_s,
                    prescribed_deg,
                    pronosupination_deg,
                    deviation_deg,
                    flexion_deg,
                    resistance_nmm: None,
                    hand_nmm: None,
                },
            )?;
            let motors = rec.readout.measured.angles;
            let grip = grip_pose(&self.varone, &self.nurse, motors, r.angles, sample.t_s);
            if let Some(grip) = grip {
                log.write(Topic::VaroneGrip, t, &grip)?;
            }
        }
        self.samples.push(sample);
        Ok(())
    }
}

/// The reading thread: asks for the stream, then hands each read's samples to the loop
/// until the stream ends, or `stop` is set or the loop's end of the channel is gone (the
/// exercise is over: an [`End::Duration`]).
fn read(
    mut stream: HandgripStream,
    to_loop: &mpsc::Sender<Event>,
    stop: &AtomicBool,
) -> (End, Health) {
    if let Err(e) = stream.start() {
        let end = End::Closed(format!("{e:#}"));
        let _ = to_loop.send(Event::Ended(end.clone(), stream.health()));
        return (end, stream.health());
    }
    loop {
        if stop.load(Ordering::Relaxed) {
            return (End::Duration, stream.health());
        }
        let mut came = Vec::new();
        let read = stream.read(&mut came);
        // The run gone (its loop and its handle dropped): nobody reads on.
        if !came.is_empty() && to_loop.send(Event::Samples(came)).is_err() {
            return (End::Duration, stream.health());
        }
        if let Err(end) = read {
            let _ = to_loop.send(Event::Ended(end.clone(), stream.health()));
            return (end, stream.health());
        }
    }
}
