//! The run loop: one cycle at a time, set-points from the mode machine go to the boards as a
//! coordinated move, the replies come back as the measured state, the supervisor judges the
//! pair, and everything is logged. On any trip, emergency stop or bus failure the boards stop
//! smoothly on their own and the motors are switched off.

use std::time::Duration;

use nurse_controller::exercise::JointSetpoint;
use nurse_controller::firmware::path::PATH_BUFFER_CAPACITY;
use nurse_controller::mode::{Command, ModeMachine, ModeName};
use nurse_controller::safety::{Cycle, Supervisor};
use nurse_kinematics::{Geometry, JointAngles, Point};
use nurse_picservo::codec::{AuxStatus, StatusFlags};
use nurse_picservo::driver::{Clock, Transport};

use super::assisted::Interaction;
use super::device::{Device, Readout};
use super::path_feed::PathFeed;
use super::settings::Motion;
use crate::runlog::messages::{
    BoardStatus, EndEffector, Force, FrameTransforms, Joints, SafetyEvent,
};
use crate::runlog::{RunLog, Topic};
use crate::stop::EmergencyStop;

/// Linkage frames are logged every this many cycles (10 Hz at 50 Hz cycles): enough for
/// Foxglove's 3D panel, a fraction of the log.
const LINKAGE_EVERY: u64 = 5;

/// Time constant of the low-pass filter on the motor currents the supervisor judges, s. The
/// current sense of a PWM-driven motor swings from cycle to cycle; the over-current check is
/// there for a blocked arm or a runaway (a sustained current), while instant peaks are the
/// boards' own current limit's business.
const CURRENT_FILTER_S: f64 = 0.15;

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stopped {
    /// The motion ran to its end.
    Completed,
    /// The emergency stop (Ctrl-C or `nurse-ctl estop`) was pressed.
    Estop,
    /// The supervisor tripped or the bus failed; the reason is the one-line message.
    Fault(String),
}

impl Stopped {
    /// The exit status of a motion: `Ok` if it completed, a
    /// [`Fault`](crate::failure::Fault) (exit status 1) otherwise.
    ///
    /// # Errors
    /// The fault.
    pub fn into_result(&self) -> anyhow::Result<()> {
        match self {
            Stopped::Completed => Ok(()),
            Stopped::Estop => Err(crate::failure::Fault("emergency stop".into()).into()),
            Stopped::Fault(reason) => Err(crate::failure::Fault(reason.clone()).into()),
        }
    }

    /// The word of `exercise run`'s `stopped` key.
    #[must_use]
    pub const fn word(&self) -> &'static str {
        match self {
            Stopped::Completed => "completed",
            Stopped::Estop => "estop",
            Stopped::Fault(_) => "fault",
        }
    }
}

/// What the loop hands each cycle to whoever records the run.
#[derive(Debug, Clone, Copy)]
pub struct CycleRecord {
    /// Run time of the cycle, s.
    pub t_s: f64,
    /// The set-point for this instant (sent one cycle earlier).
    pub setpoint: JointSetpoint,
    /// F from the measured angles.
    pub measured_f: Point,
    /// What the boards said.
    pub readout: Readout,
    /// Output torques estimated from the currents, N mm.
    pub torque_nmm: [f64; 2],
    /// In an assisted exercise, the target the patient was last shown (the law's, which the
    /// set-point does not follow), mm; `None` otherwise, where the set-point is the target.
    pub target_mm: Option<Point>,
}

/// A set-point sent to the boards: `to` is the one for `to_s` (the instant the host computed
/// it for, a cycle after the samples it was computed from), `from` the one sent before it,
/// for `from_s`. Each is placed at its own instant, not at when its exchange happened: cycles
/// run back to back to catch up after a late exchange (a retry) carry set-points a cycle's
/// worth of motion apart or more, a few milliseconds apart on the clock.
#[derive(Debug, Clone, Copy)]
struct Sent {
    from_s: f64,
    from: JointSetpoint,
    to_s: f64,
    to: JointSetpoint,
}

impl Sent {
    /// The first set-point sent, for `to_s`: nothing before it.
    fn first(to: JointSetpoint, to_s: f64) -> Self {
        Self {
            from_s: to_s,
            from: to,
            to_s,
            to,
        }
    }

    /// The set-point `next`, for `next_s`, sent after this one.
    fn then(&self, next: JointSetpoint, next_s: f64) -> Self {
        Self {
            from_s: self.to_s,
            from: self.to,
            to_s: next_s,
            to: next,
        }
    }

    /// The set-point at `t_s`, and the instant its rates are for. Angles and F by linear
    /// interpolation between the two (over 20 ms the path's curvature is far below the
    /// tracking error), on for up to half their interval past `to` (the boards cruise on at
    /// its pace); the rates no further than `to`'s: a sample that comes in late is not judged
    /// on rates the next set-point may contradict, and the supervisor takes their change over
    /// the instants they are for, a late sample's being `to_s`.
    fn at(&self, t_s: f64) -> (JointSetpoint, f64) {
        let span_s = self.to_s - self.from_s;
        if span_s <= 0.0 {
            return (self.to, self.to_s);
        }
        let share = (t_s - self.from_s) / span_s;
        let mut setpoint = self.from.lerp(&self.to, share.clamp(0.0, 1.5));
        let rates_share = share.clamp(0.0, 1.0);
        setpoint.rates_rad_s = self.from.lerp(&self.to, rates_share).rates_rad_s;
        (setpoint, self.from_s + rates_share * span_s)
    }
}

/// Why a cycle of path mode could not load its points.
enum FeedError {
    Unreachable(nurse_kinematics::Unreachable),
    Encoder(nurse_kinematics::EncoderError),
    /// A path point (after the blend-in from where the boards held) beyond a joint limit.
    OutOfRange {
        axis: usize,
        counts: i32,
        range: (i32, i32),
    },
    Device(nurse_picservo::driver::DriverError),
}

/// The loop's state: the device, the supervisor and the log of one run, across the motions
/// of that run (an approach, then the exercise).
pub struct Player<T: Transport + Clock> {
    device: Device<T>,
    geometry: Geometry,
    supervisor: Supervisor,
    log: Option<RunLog>,
    estop: EmergencyStop,
    /// Run time zero on the link's clock.
    epoch: Duration,
    cycles: u64,
    /// What else each recorded cycle writes into the log (the wrist riding on F).
    companion: Option<Companion>,
    /// The force estimate of an assisted exercise ([`Interaction`]).
    interaction: Option<Interaction>,
    /// Shows the patient the target of each cycle (on the simulated device, a simulated
    /// patient who tries follows it; elsewhere nothing).
    patient_view: Option<PatientView<T>>,
    /// The patient's true force on F, where the link knows it (the simulated device's
    /// physics): logged beside the estimate of an assisted exercise, never fed to the law.
    patient_truth: Option<PatientTruth<T>>,
    /// The target an assisted exercise showed the patient last, mm.
    shown_target: Option<Point>,
}

/// The patient's true force on F, N, if the link can tell it.
pub type PatientTruth<T> = fn(&T) -> Option<Point>;

/// Shows the patient on the other end of the link where to go, mm: what the screen shows them
/// (the set-point in passive guidance, the law's target when assisted).
pub type PatientView<T> = fn(&mut T, Point);

/// A writer called with every recorded cycle and the run's log, after the cycle's own
/// messages, on the run's clock: another device simulated inside the loop (the 5-DoF session's
/// wrist, the real handgrip's stream). An error it returns stops the motion as a fault: a
/// [`CompanionFault`] under its own kind, any other as a log failure.
pub type Companion = Box<dyn FnMut(&CycleRecord, &mut RunLog) -> anyhow::Result<()>>;

/// A [`Companion`]'s reason to stop the motion that is no log failure (a session that needs
/// the wrist, whose handgrip fell silent): the motion stops smoothly as a fault with this
/// reason, and the `/safety` event says `kind`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{reason}")]
pub struct CompanionFault {
    /// The `/safety` event's kind.
    pub kind: &'static str,
    /// Why, in a sentence.
    pub reason: String,
}

impl<T: Transport + Clock> Player<T> {
    /// A loop over `device`; `estop` is polled every cycle. Run time zero is now.
    pub fn new(
        device: Device<T>,
        geometry: Geometry,
        supervisor: Supervisor,
        log: Option<RunLog>,
        estop: EmergencyStop,
    ) -> Self {
        let epoch = device.now();
        Self {
            device,
            geometry,
            supervisor,
            log,
            estop,
            epoch,
            cycles: 0,
            companion: None,
            interaction: None,
            patient_view: None,
            patient_truth: None,
            shown_target: None,
        }
    }

    /// Sets how the patient's true force is read, for the log (the simulated device).
    pub fn set_patient_truth(&mut self, truth: Option<PatientTruth<T>>) {
        self.patient_truth = truth;
    }

    /// Sets (or removes) the force estimate the assisted exercises to come run with.
    pub fn set_interaction(&mut self, interaction: Option<Interaction>) {
        self.interaction = interaction;
    }

    /// Sets how the patient is shown each cycle's target.
    pub fn set_patient_view(&mut self, view: Option<PatientView<T>>) {
        self.patient_view = view;
    }

    fn show_patient(&mut self, target_mm: Point) {
        if let Some(view) = self.patient_view {
            view(self.device.transport_mut(), target_mm);
        }
    }

    /// Sets (or, with `None`, removes) the [`Companion`] of the motions to come.
    pub fn set_companion(&mut self, companion: Option<Companion>) {
        self.companion = companion;
    }

    /// Run time now, s.
    #[must_use]
    pub fn t_s(&self) -> f64 {
        (self.device.now().saturating_sub(self.epoch)).as_secs_f64()
    }

    /// When the boards sampled `readout`, in run time (the mean of the two boards' instants).
    fn sample_time_s(&self, readout: &Readout) -> f64 {
        let [a, b] = readout
            .sampled_at
            .map(|t| t.saturating_sub(self.epoch).as_secs_f64());
        0.5 * (a + b)
    }

    /// The device, between motions.
    pub fn device(&mut self) -> &mut Device<T> {
        &mut self.device
    }

    /// The log, between motions.
    pub fn log(&mut self) -> Option<&mut RunLog> {
        self.log.as_mut()
    }

    /// Closes and removes the log: for a run refused before its first motion, whose log
    /// holds nothing.
    pub fn discard_log(&mut self) {
        if let Some(log) = self.log.take() {
            log.discard();
        }
    }

    /// Ends the run: gives back the device and the log.
    #[must_use]
    pub fn into_parts(self) -> (Device<T>, Option<RunLog>) {
        (self.device, self.log)
    }

    /// Plays the motion `mode` has been started on until it returns to Idle (or, with a
    /// `deadline_s`, until that run time: for learning mode, which never ends by itself),
    /// calling `record` each cycle.
    ///
    /// Nothing leaves this loop without the stop sequence: a trip, the emergency stop, a bus
    /// failure and a log that cannot be written (a full disk, a file-size limit) all end the
    /// motion smoothly with the motors off, as [`Stopped::Estop`] or [`Stopped::Fault`]. A log
    /// that failed before the motion starts means no motion at all.
    pub fn play(
        &mut self,
        mode: &mut ModeMachine,
        deadline_s: Option<f64>,
        mut record: impl FnMut(&CycleRecord),
    ) -> Stopped {
        if let Some(reason) = self.log.as_ref().and_then(RunLog::failure) {
            let reason = reason.to_owned();
            let t_s = self.t_s();
            return self.stop(Stopped::Fault(reason), "log", t_s);
        }
        let cycle = self.device.settings().cycle;
        let cycle_s = cycle.as_secs_f64();
        let mut readout = match self.device.read() {
            Ok(r) => r,
            Err(e) => return self.fault(format!("{e}")),
        };
        let mut previous_counts = readout.counts;
        let mut previous_sample_s = self.sample_time_s(&readout);
        // Path mode for a continuous motion: an exercise (a learning replay is one) or a line
        // of F (`goto`, the approach to an exercise). A hold and learning mode go cycle by
        // cycle. So does a joint move where the link's timing is exact (the in-process
        // simulated device): it ends at rest on a pose the servo then holds, where the
        // streamed trapezoid settles better (with a loaded arm and gearhead backlash, the
        // ISO 9283 run's point-to-point moves ended in a held position error whose integral
        // tripped the current limit in path mode; BENCHMARKS.md). Behind a serial port the
        // replies arrive a varying while late, and the streamed velocity steps, no longer at a
        // regular phase of the cycle, ring the servos up to the current limit within seconds
        // (RELIABILITY.md, `--sim-fault jitter=1`): there a joint move is played as a path,
        // whose segments the boards run on their own clock.
        let joint_behind_a_port =
            mode.mode() == ModeName::Joint && !self.device.transport().timing_exact();
        let path = self.device.settings().motion == Motion::Path
            && deadline_s.is_none()
            && (matches!(mode.mode(), ModeName::Cartesian | ModeName::Exercise)
                || joint_behind_a_port);
        let mut sent: Option<Sent> = None;
        let mut feed: Option<PathFeed> = None;
        // An assisted exercise is streamed (path mode's horizon would put the patient's
        // motion on the arm ten cycles late, `docs/assist.md`) and ends with the law's outcome.
        let assisted = mode.mode() == ModeName::Assisted;
        let smoothing = cycle_s / (CURRENT_FILTER_S + cycle_s);
        let mut current_a = readout.measured.current_a.map(f64::abs);
        // Whether the motors were last released (`Some(true)`) or switched off (`Some(false)`).
        let mut released: Option<bool> = None;
        loop {
            let t_s = self.t_s();
            if self.estop.pressed() {
                return self.stop(Stopped::Estop, "emergency stop pressed", t_s);
            }
            // Measured rates from the position change between samples: the board's velocity item
            // has a resolution of one count per tick, 2.5 degrees per second here.
            let sample_s = self.sample_time_s(&readout);
            let interval_s = (sample_s - previous_sample_s).max(1e-6);
            let rates = [0, 1].map(|j| {
                f64::from(readout.counts[j] - previous_counts[j])
                    * self.device.encoders()[j].rad_per_count()
                    / interval_s
            });
            readout.measured.rates_rad_s = rates;
            readout.measured.status_t_s = sample_s;
            for (filtered, now) in current_a.iter_mut().zip(readout.measured.current_a) {
                *filtered += (now.abs() - *filtered) * smoothing;
            }
            if let Some(axis) = readout
                .replies
                .iter()
                .position(|r| !r.status.contains(StatusFlags::POWER_ON))
            {
                // Without the motor supply the servos cannot hold the arm, and their integrators
                // wind up towards a jump when it returns: switch off now, before it does.
                return self.stop(
                    Stopped::Fault(format!(
                        "motor supply lost: POWER_ON clear on the board of motor {} (t = {sample_s:.3} s); check the 24 V supply and the emergency-stop switch",
                        axis + 1
                    )),
                    "power_lost",
                    t_s,
                );
            }
            if let Some(f) = feed.as_ref()
                && f.is_started()
                && !f.is_ended()
                && let Some(axis) = self.dry_board(&readout)
            {
                // The host fell behind (a run of failed exchanges, a stalled process): that
                // board stopped at its last point. Stop both the same way as any fault.
                return self.stop(
                    Stopped::Fault(format!(
                        "path buffer ran dry on the board of motor {} (t = {sample_s:.3} s): the host fell more than the path horizon behind",
                        axis + 1
                    )),
                    "path_dry",
                    t_s,
                );
            }
            // The set-point at the instant the boards sampled what they reported.
            let commanded = match feed.as_mut() {
                Some(f) => Some((self.path_commanded(f, &readout), sample_s)),
                None => sent.map(|sent| sent.at(sample_s)),
            };
            if let Some((sp, commanded_t_s)) = commanded {
                let cycle_state = Cycle {
                    t_s: sample_s,
                    commanded: sp,
                    commanded_t_s,
                    measured: nurse_controller::safety::Measured {
                        current_a,
                        ..readout.measured
                    },
                    emergency_stop: false,
                };
                if let Err(trip) = self.supervisor.check(&cycle_state) {
                    mode.trip(trip);
                    return self.stop(
                        Stopped::Fault(format!(
                            "safety: {} at {} (t = {:.3} s)",
                            trip.kind, trip.at, trip.t_s
                        )),
                        trip_kind_name(&trip.kind),
                        t_s,
                    );
                }
                let measured_f = self
                    .geometry
                    .forward_f(readout.measured.angles)
                    .unwrap_or(Point::new(f64::NAN, f64::NAN));
                let torque_nmm = readout
                    .measured
                    .current_a
                    .map(|i| i * self.device.settings().torque_nmm_per_a);
                let rec = CycleRecord {
                    t_s: sample_s,
                    setpoint: sp,
                    measured_f,
                    readout,
                    torque_nmm,
                    target_mm: if assisted { self.shown_target } else { None },
                };
                let logged = self.log_cycle(&rec);
                if let Err(e) = logged {
                    let kind = e.downcast_ref::<CompanionFault>().map_or("log", |f| f.kind);
                    return self.stop(Stopped::Fault(format!("{e:#}")), kind, t_s);
                }
                record(&rec);
                if !assisted {
                    self.show_patient(sp.f);
                }
            } else if released == Some(true)
                && let Err(e) = self.log_measured(sample_s, &readout)
            {
                return self.stop(Stopped::Fault(format!("{e:#}")), "log", t_s);
            }
            let done = match deadline_s {
                Some(deadline) => t_s >= deadline,
                None => match feed.as_ref() {
                    Some(f) => {
                        f.is_ended()
                            && sample_s >= f.last_time_s()
                            && self.dry_board(&readout).is_some()
                    }
                    None => mode.mode() == ModeName::Idle && sent.is_some(),
                },
            };
            if done {
                // The law's own smooth stop ended the exercise early: no supervisor rule
                // tripped and the motion is complete, but the log says why it ended.
                if assisted
                    && let Some((nurse_controller::assist::Outcome::Stopped(why), _)) =
                        mode.assisted()
                    && let Err(e) = self.log_event(
                        t_s,
                        why.name(),
                        &format!("{}: {why}", why.name()),
                        "assist_smooth_stop",
                    )
                {
                    return self.stop(Stopped::Fault(format!("{e:#}")), "log", t_s);
                }
                return Stopped::Completed;
            }
            if path {
                previous_counts = readout.counts;
                previous_sample_s = sample_s;
                readout = match self.feed_path(mode, &mut feed, &readout, t_s) {
                    Ok(r) => r,
                    Err(FeedError::Unreachable(why)) => {
                        return self.stop(
                            Stopped::Fault(format!("set-point out of reach: {why}")),
                            why.limit_name(),
                            t_s,
                        );
                    }
                    Err(FeedError::Encoder(e)) => {
                        return self.stop(
                            Stopped::Fault(format!("set-point: {e}")),
                            "encoder",
                            t_s,
                        );
                    }
                    Err(FeedError::OutOfRange {
                        axis,
                        counts,
                        range: (lowest, highest),
                    }) => {
                        return self.stop(
                            Stopped::Fault(format!(
                                "path point beyond the joint limit: motor {} at {counts} counts, the range is {lowest}..{highest} (t = {t_s:.3} s)",
                                axis + 1
                            )),
                            "joint_range",
                            t_s,
                        );
                    }
                    Err(FeedError::Device(e)) => return self.fault(format!("{e}")),
                };
                self.cycles += 1;
                let next = self.epoch + cycle * u32::try_from(self.cycles).unwrap_or(u32::MAX);
                self.device.wait_until(next);
                continue;
            }
            // The instant the next set-point is for: a cycle on from the samples the law is
            // stepped on, or from the cycle's own time.
            let (ticked, next_s) = if assisted && mode.mode() == ModeName::Assisted {
                let ticked = match self.assisted_tick(mode, &readout, sample_s) {
                    Ok(c) => Ok(c),
                    Err(AssistedTickError::Log(e)) => {
                        return self.stop(Stopped::Fault(format!("{e:#}")), "log", t_s);
                    }
                    Err(AssistedTickError::Unreachable(why)) => Err(why),
                };
                (ticked, sample_s + cycle_s)
            } else {
                (
                    mode.tick(t_s + cycle_s, readout.measured.angles),
                    t_s + cycle_s,
                )
            };
            let command = match ticked {
                Ok(c) => c,
                Err(why) => {
                    return self.stop(
                        Stopped::Fault(format!("set-point out of reach: {why}")),
                        why.limit_name(),
                        t_s,
                    );
                }
            };
            previous_counts = readout.counts;
            previous_sample_s = sample_s;
            let result = match command {
                Command::Track(next) => match next.counts(self.device.encoders()) {
                    Ok(goal) => {
                        if let Some(interaction) = self.interaction.as_mut() {
                            interaction.sent(next.angles);
                        }
                        sent =
                            Some(sent.map_or_else(
                                || Sent::first(next, next_s),
                                |s| s.then(next, next_s),
                            ));
                        self.device.command(goal, &readout)
                    }
                    Err(e) => {
                        return self.stop(
                            Stopped::Fault(format!("set-point: {e}")),
                            "encoder",
                            t_s,
                        );
                    }
                },
                // Free (learning): amplifiers off so the arm moves the motors without the
                // bridge braking them; Off: servo off, amplifiers on. Either is sent once.
                Command::Free | Command::Off => {
                    sent = None;
                    let free = matches!(command, Command::Free);
                    let switched = if released == Some(free) {
                        Ok(())
                    } else if free {
                        self.device.release()
                    } else {
                        self.device.motors_off()
                    };
                    released = Some(free);
                    switched.and_then(|()| self.device.read())
                }
            };
            readout = match result {
                Ok(r) => r,
                Err(e) => return self.fault(format!("{e}")),
            };
            self.cycles += 1;
            let next = self.epoch + cycle * u32::try_from(self.cycles).unwrap_or(u32::MAX);
            self.device.wait_until(next);
        }
    }

    /// One cycle of an assisted exercise: the patient's force estimated from `readout`, the
    /// law stepped on it (the mode machine's), both forces logged, the patient shown the
    /// law's target; the command for the next cycle. Without an [`Interaction`] the machine
    /// holds.
    fn assisted_tick(
        &mut self,
        mode: &mut ModeMachine,
        readout: &Readout,
        sample_s: f64,
    ) -> Result<Command, AssistedTickError> {
        let cycle_s = self.device.settings().cycle.as_secs_f64();
        let Some(interaction) = self.interaction.as_ref() else {
            return mode
                .tick(sample_s + cycle_s, readout.measured.angles)
                .map_err(AssistedTickError::Unreachable);
        };
        let input = interaction.input(sample_s, readout, &self.geometry, cycle_s);
        let Some(tick) = mode
            .tick_assisted(&input)
            .map_err(AssistedTickError::Unreachable)?
        else {
            return mode
                .tick(sample_s + cycle_s, readout.measured.angles)
                .map_err(AssistedTickError::Unreachable);
        };
        let truth = self
            .patient_truth
            .and_then(|truth| truth(self.device.transport()));
        if let Some(log) = self.log.as_mut()
            && log.has(Topic::ForceHand)
        {
            let t = Duration::from_secs_f64(sample_s);
            let force = |f: Point| Force {
                t_s: sample_s,
                x_n: f.x_mm,
                y_n: f.y_mm,
            };
            log.write(Topic::ForceHand, t, &force(input.patient_force_n))
                .and_then(|()| log.write(Topic::ForceAssist, t, &force(tick.output.robot_force_n)))
                .and_then(|()| log.write(Topic::ForceHelp, t, &force(tick.output.help_force_n)))
                .and_then(|()| match truth {
                    Some(f) if log.has(Topic::SimHand) => log.write(Topic::SimHand, t, &force(f)),
                    _ => Ok(()),
                })
                .map_err(AssistedTickError::Log)?;
        }
        self.show_patient(tick.output.target_mm);
        self.shown_target = Some(tick.output.target_mm);
        Ok(tick.command)
    }

    /// The set-point the path puts each board on at the instant that board sampled
    /// `readout` (the two replies are a couple of milliseconds apart, which at the figure
    /// eight's pace is a tenth of a millimetre at F), with F from those angles.
    fn path_commanded(&self, feed: &mut PathFeed, readout: &Readout) -> JointSetpoint {
        let [a, b] = readout
            .sampled_at
            .map(|t| t.saturating_sub(self.epoch).as_secs_f64());
        let (first, second) = if a <= b {
            let first = feed.commanded_at(a);
            (first, feed.commanded_at(b))
        } else {
            let second = feed.commanded_at(b);
            (feed.commanded_at(a), second)
        };
        let angles = JointAngles::new(first.angles.theta1_rad, second.angles.theta2_rad);
        JointSetpoint {
            f: self
                .geometry
                .forward_f(angles)
                .unwrap_or(first.lerp(&second, 0.5).f),
            angles,
            rates_rad_s: [first.rates_rad_s[0], second.rates_rad_s[1]],
        }
    }

    /// The first board that is not playing a path (its buffer ran dry, or the path ended), in
    /// a readout taken after the path started.
    fn dry_board(&self, readout: &Readout) -> Option<usize> {
        let started = self.device.path_started_at()?;
        if readout.sampled_at.iter().any(|&t| t <= started) {
            return None;
        }
        readout
            .replies
            .iter()
            .position(|r| !r.aux.is_some_and(|a| a.contains(AuxStatus::PATH_MODE)))
    }

    /// One cycle of path mode: asks `mode` for every point now due within the horizon, loads
    /// them on both boards (the first time: begins the path, loads it, starts both boards
    /// with one group command) and returns the boards' status.
    fn feed_path(
        &mut self,
        mode: &mut ModeMachine,
        feed: &mut Option<PathFeed>,
        readout: &Readout,
        t_s: f64,
    ) -> Result<Readout, FeedError> {
        let segment_s = self.device.path_segment().as_secs_f64();
        let horizon_s = self.device.settings().path_horizon.as_secs_f64();
        let first = feed.is_none();
        let f = feed.get_or_insert_with(|| {
            let command = JointAngles::new(
                self.device.encoders()[0].rad_from_counts(readout.command_counts[0]),
                self.device.encoders()[1].rad_from_counts(readout.command_counts[1]),
            );
            let origin = JointSetpoint {
                f: self
                    .geometry
                    .forward_f(command)
                    .unwrap_or(Point::new(f64::NAN, f64::NAN)),
                angles: command,
                rates_rad_s: [0.0; 2],
            };
            // The loads and the start take a few milliseconds; the start is measured.
            PathFeed::new(origin, t_s, segment_s, horizon_s)
        });
        if first {
            match mode.tick(f.motion_start_s(), readout.measured.angles) {
                Ok(Command::Track(start)) => f.merge_from(&start),
                Ok(Command::Free | Command::Off) => {}
                Err(why) => return Err(FeedError::Unreachable(why)),
            }
        }
        // Never more than the buffers hold, whatever the horizon.
        let left = readout
            .replies
            .iter()
            .map(|r| usize::from(r.path_points_left.unwrap_or(0)))
            .max()
            .unwrap_or(0);
        let room = PATH_BUFFER_CAPACITY.saturating_sub(left);
        let mut targets = Vec::new();
        while targets.len() < room
            && let Some(at_s) = f.due(t_s)
        {
            match mode.tick(at_s, readout.measured.angles) {
                Ok(Command::Track(sp)) => {
                    let sp = f.merged(sp);
                    let counts = sp
                        .counts(self.device.encoders())
                        .map_err(FeedError::Encoder)?;
                    // The boards never get a point beyond a joint limit, whatever the blend-in
                    // added: the streamed mode clamps its goals to the same range.
                    let ranges = self.device.goal_range_counts();
                    if let Some(axis) = (0..2).find(|&a| {
                        let (lowest, highest) = ranges[a];
                        !(lowest..=highest).contains(&counts[a])
                    }) {
                        return Err(FeedError::OutOfRange {
                            axis,
                            counts: counts[axis],
                            range: ranges[axis],
                        });
                    }
                    targets.push(counts);
                    f.push(sp);
                }
                // Not a motion any more (a trip handled elsewhere): no more points.
                Ok(Command::Free | Command::Off) => f.end(),
                Err(why) => return Err(FeedError::Unreachable(why)),
            }
            if mode.mode() == ModeName::Idle {
                f.end();
            }
        }
        if first {
            self.device.begin_path(readout).map_err(FeedError::Device)?;
            let loaded = self
                .device
                .add_path_points(&targets)
                .map_err(FeedError::Device)?;
            let started = self.device.start_path().map_err(FeedError::Device)?;
            f.started(started.saturating_sub(self.epoch).as_secs_f64());
            Ok(loaded)
        } else {
            self.device
                .add_path_points(&targets)
                .map_err(FeedError::Device)
        }
    }

    /// Ends the motion: the boards decelerate smoothly on their own, then the motors go off.
    /// The stop is logged if the log still takes messages; it happens either way.
    fn stop(&mut self, stopped: Stopped, kind: &str, t_s: f64) -> Stopped {
        let message = match &stopped {
            Stopped::Fault(reason) => reason.clone(),
            Stopped::Estop => "emergency stop".to_owned(),
            Stopped::Completed => "completed".to_owned(),
        };
        let action = match self.device.stop_smoothly() {
            Ok(()) => "smooth_stop_then_motor_off",
            Err(_) => match self.device.motors_off() {
                Ok(()) => "motor_off",
                Err(_) => "bus_unreachable",
            },
        };
        // A log that fails here is failed for the caller to see; the stop is done.
        let _ = self.log_event(t_s, kind, &message, action);
        stopped
    }

    /// A bus failure: try to stop, say so.
    fn fault(&mut self, reason: String) -> Stopped {
        let t_s = self.t_s();
        self.stop(
            Stopped::Fault(format!("device: {reason}")),
            "communication",
            t_s,
        )
    }

    fn log_event(
        &mut self,
        t_s: f64,
        kind: &str,
        message: &str,
        action: &str,
    ) -> anyhow::Result<()> {
        let Some(log) = self.log.as_mut() else {
            return Ok(());
        };
        let event = SafetyEvent {
            t_s,
            kind: kind.to_owned(),
            message: message.to_owned(),
            action: action.to_owned(),
        };
        log.write(Topic::Safety, Duration::from_secs_f64(t_s), &event)?;
        log.flush()
    }

    fn log_cycle(&mut self, rec: &CycleRecord) -> anyhow::Result<()> {
        let Some(log) = self.log.as_mut() else {
            return Ok(());
        };
        let t = Duration::from_secs_f64(rec.t_s);
        let sp_counts = rec
            .setpoint
            .counts(self.device.encoders())
            .unwrap_or([0, 0]);
        log.write(
            Topic::JointCommand,
            t,
            &Joints {
                t_s: rec.t_s,
                theta1_deg: rec.setpoint.angles.theta1_deg(),
                theta2_deg: rec.setpoint.angles.theta2_deg(),
                theta1_counts: sp_counts[0],
                theta2_counts: sp_counts[1],
            },
        )?;
        log.write(
            Topic::EndEffector,
            t,
            &EndEffector {
                t_s: rec.t_s,
                commanded_x_mm: rec.setpoint.f.x_mm,
                commanded_y_mm: rec.setpoint.f.y_mm,
                measured_x_mm: rec.measured_f.x_mm,
                measured_y_mm: rec.measured_f.y_mm,
                error_mm: rec.setpoint.f.distance(rec.measured_f),
            },
        )?;
        self.log_measured(rec.t_s, &rec.readout)?;
        match (&mut self.companion, self.log.as_mut()) {
            (Some(companion), Some(log)) => companion(rec, log),
            _ => Ok(()),
        }
    }

    /// Logs what the boards reported: joint positions, board status and, every few cycles,
    /// the linkage (also while the motors are free in learning mode, when nothing is
    /// commanded).
    fn log_measured(&mut self, t_s: f64, readout: &Readout) -> anyhow::Result<()> {
        let Some(log) = self.log.as_mut() else {
            return Ok(());
        };
        let t = Duration::from_secs_f64(t_s);
        let m = readout.measured.angles;
        log.write(
            Topic::JointMeasured,
            t,
            &Joints {
                t_s,
                theta1_deg: m.theta1_deg(),
                theta2_deg: m.theta2_deg(),
                theta1_counts: readout.counts[0],
                theta2_counts: readout.counts[1],
            },
        )?;
        let amps = self.device.settings().amps_per_adc_count;
        for (axis, reply) in readout.replies.iter().enumerate() {
            log.write(
                Topic::BoardStatus,
                t,
                &BoardStatus {
                    t_s,
                    axis,
                    address: u8::try_from(axis + 1).unwrap_or(0),
                    status: reply.status.bits(),
                    aux: reply.aux.map(|a| a.bits()),
                    position_counts: reply.position.map(|p| p.get()),
                    position_error_counts: reply.position_error.map(|e| e.get()),
                    current_sense: reply.current_sense.map(|c| c.get()),
                    current_a: reply.current_sense.map(|c| f64::from(c.get()) * amps),
                },
            )?;
        }
        if self.cycles.is_multiple_of(LINKAGE_EVERY)
            && let Ok(pose) = self.geometry.forward(m)
        {
            let frames = FrameTransforms::of_pose(&pose, log.stamp(t));
            log.write(Topic::Linkage, t, &frames)?;
        }
        Ok(())
    }
}

/// Why a cycle of an assisted exercise gave no command.
enum AssistedTickError {
    /// The law's set-point is out of reach.
    Unreachable(nurse_kinematics::Unreachable),
    /// The forces could not be logged.
    Log(anyhow::Error),
}

/// A short name for a trip, for the log's `kind`.
fn trip_kind_name(kind: &nurse_controller::safety::TripKind) -> &'static str {
    use nurse_controller::safety::TripKind as K;
    match kind {
        K::EmergencyStop => "estop",
        K::LostCommunication { .. } => "lost_communication",
        K::OverCurrent { .. } => "over_current",
        K::JointLimit { .. } => "joint_limit",
        K::Workspace { .. } => "workspace",
        K::Rate { .. } => "rate",
        K::Acceleration { .. } => "acceleration",
        K::FollowingError { .. } => "following_error",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setpoint(theta1_rad: f64, rate_rad_s: f64) -> JointSetpoint {
        JointSetpoint {
            f: Point::new(theta1_rad, 0.0),
            angles: JointAngles::new(theta1_rad, 0.0),
            rates_rad_s: [rate_rad_s, 0.0],
        }
    }

    /// Between two set-points the one at a sample's instant is interpolated, rates and all, and
    /// its rates are for that instant.
    #[test]
    fn a_sample_between_two_set_points_is_interpolated() {
        let sent = Sent::first(setpoint(0.0, 1.0), 0.02).then(setpoint(0.02, 1.2), 0.04);
        let (at, rates_s) = sent.at(0.025);
        assert!((at.angles.theta1_rad - 0.005).abs() < 1e-12);
        assert!((at.rates_rad_s[0] - 1.05).abs() < 1e-12);
        assert!((rates_s - 0.025).abs() < 1e-12);
    }

    /// A sample that comes in late, past the newer set-point's instant: the angles go on at
    /// the boards' pace (up to half an interval), the rates stay the newer set-point's, for its
    /// instant, so that the next set-point cannot contradict what was judged.
    #[test]
    fn a_late_sample_holds_the_newer_set_points_rates() {
        let sent = Sent::first(setpoint(0.0, 1.0), 0.02).then(setpoint(0.02, 1.2), 0.04);
        let (at, rates_s) = sent.at(0.05);
        assert!((at.angles.theta1_rad - 0.03).abs() < 1e-12);
        assert_eq!(at.rates_rad_s[0], 1.2);
        assert_eq!(rates_s, 0.04);
        // Far past it, the angles stop at half an interval on.
        let (far, _) = sent.at(1.0);
        assert!((far.angles.theta1_rad - 0.03).abs() < 1e-12);
    }

    /// Set-points sent back to back (cycles catching up, a few milliseconds apart) keep the
    /// instants they are for: the interval between two is theirs, not the exchanges'.
    #[test]
    fn set_points_sent_back_to_back_keep_their_own_instants() {
        let a = Sent::first(setpoint(0.0, 1.0), 0.02);
        let b = a.then(setpoint(0.0315, 1.06), 0.0515);
        let c = b.then(setpoint(0.04, 1.07), 0.0592);
        assert_eq!((c.from_s, c.to_s), (0.0515, 0.0592));
        let (at, rates_s) = c.at(0.05535);
        assert!((rates_s - 0.05535).abs() < 1e-12);
        assert!((at.rates_rad_s[0] - 1.065).abs() < 1e-9);
    }
}
