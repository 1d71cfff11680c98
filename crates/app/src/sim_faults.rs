//! `--sim-fault`: what goes wrong with the simulated device, for rehearsing faults and for
//! the reliability campaign (RELIABILITY.md). Each value is one of
//!
//! - `NAME@SECONDS[:ARG...]`, a fault striking at that time on the device's clock (which
//!   starts at power-up, about 0.3 s before the first motion): `cable@T` (the cable comes
//!   out), `mute@T:m1` (the board of motor 1 stops answering), `reset@T:m2` (the board of
//!   motor 2 browns out), `supply@T[:m1]` (the motor supply goes, or one motor's), `block@T` (something blocks
//!   the arm), `jump@T:m1:COUNTS` (the encoder of motor 1 jumps), `lostreply@T` (the reply
//!   to the next Add Path Points a board takes is lost on its way back);
//! - `NAME=VALUE`, noise on the wire, per byte and both ways: `drop=P`, `corrupt=P` (one bit
//!   flipped), `duplicate=P`, `delay=MS` (every read waits longer), `jitter=MS` (each read up to MS longer, drawn anew), `seed=N`;
//! - `hand=N`, a patient's hand that pulls F with up to N newtons towards a target wandering
//!   over a 160 x 80 mm patch about the exercise centre (the servos hold the path against it);
//! - `monitor=F`, the bus monitor's speed limit scaled by F (0 < F <= 1): a monitor stricter
//!   than the host, to rehearse a host that sends what the limits forbid (the run ends as a
//!   fault naming the command).

use std::time::Duration;

use nurse_controller::exercise::ExerciseParams;
use nurse_kinematics::Point;
use nurse_sim::{
    Axis, BOARD_AXES, DeviceFault, FaultPlan, Patient, ScheduledFault, SpringDamperHand,
};

use nurse_picservo::driver::{Clock as _, Transport};
use nurse_sim::SimulatedDevice;

use crate::failure::Refusal;
use crate::runlog::messages::SafetyEvent;
use crate::runlog::{RunLog, Topic};

/// The plan of all the `--sim-fault` values, in order.
///
/// # Errors
/// A [`Refusal`] naming the value and what is wrong with it.
pub fn parse_plan(values: &[String]) -> Result<FaultPlan, Refusal> {
    let mut plan = FaultPlan::none();
    for value in values {
        apply(value, &mut plan)
            .map_err(|why| Refusal::new(format!("--sim-fault {value}: {why}")))?;
    }
    Ok(plan)
}

fn apply(value: &str, plan: &mut FaultPlan) -> Result<(), String> {
    if let Some((name, number)) = value.split_once('=') {
        return apply_noise(name, number, plan);
    }
    let (name, rest) = value
        .split_once('@')
        .ok_or("expected NAME@SECONDS (a fault) or NAME=VALUE (noise)")?;
    let mut parts = rest.split(':');
    let at_s: f64 = parts
        .next()
        .unwrap_or_default()
        .parse()
        .map_err(|_| "the time after @ must be a number of seconds")?;
    if !(at_s.is_finite() && (0.0..=86_400.0).contains(&at_s)) {
        return Err(format!("the time {at_s} s must be between 0 and 86400"));
    }
    let args: Vec<&str> = parts.collect();
    let fault = match (name, args.as_slice()) {
        ("cable", []) => DeviceFault::CablePulled,
        ("supply", []) => DeviceFault::SupplyLost { board: None },
        ("supply", [motor]) => DeviceFault::SupplyLost {
            board: Some(board_of(motor)?),
        },
        ("block", []) => DeviceFault::ArmBlocked,
        ("mute", [motor]) => DeviceFault::BoardMute {
            board: board_of(motor)?,
        },
        ("reset", [motor]) => DeviceFault::BoardReset {
            board: board_of(motor)?,
        },
        ("jump", [motor, counts]) => DeviceFault::EncoderJump {
            axis: axis_of(motor)?,
            counts: counts
                .parse()
                .map_err(|_| format!("'{counts}' is not a whole number of counts"))?,
        },
        ("lostreply", []) => DeviceFault::PathReplyLost,
        ("cable" | "block" | "lostreply", _) => {
            return Err(format!("{name} takes no arguments"));
        }
        ("supply", _) => return Err("supply takes at most the motor: supply@T:m1".into()),
        ("mute" | "reset", _) => return Err(format!("{name} needs the motor: {name}@T:m1")),
        ("jump", _) => return Err("jump needs the motor and the counts: jump@T:m1:500".into()),
        _ => {
            return Err(format!(
                "unknown fault '{name}': use cable, mute, reset, supply, block, jump or lostreply"
            ));
        }
    };
    plan.faults.push(ScheduledFault {
        at: Duration::from_secs_f64(at_s),
        fault,
    });
    Ok(())
}

/// The factor `monitor=F` puts on the bus monitor's speed limit (the last
/// one given; 1 without), for values [`parse_plan`] accepted.
#[must_use]
pub fn monitor_scale(values: &[String]) -> f64 {
    values
        .iter()
        .filter_map(|v| v.strip_prefix("monitor="))
        .filter_map(|f| f.parse::<f64>().ok())
        .rfind(|f| f.is_finite() && *f > 0.0 && *f <= 1.0)
        .unwrap_or(1.0)
}

fn apply_noise(name: &str, number: &str, plan: &mut FaultPlan) -> Result<(), String> {
    if name == "seed" {
        plan.seed = number
            .parse()
            .map_err(|_| format!("'{number}' is not a whole number"))?;
        return Ok(());
    }
    let value: f64 = number
        .parse()
        .map_err(|_| format!("'{number}' is not a number"))?;
    let probability = || {
        if (0.0..=1.0).contains(&value) {
            Ok(value)
        } else {
            Err(format!(
                "{name} is a probability per byte, between 0 and 1, not {value}"
            ))
        }
    };
    match name {
        // Read by `monitor_scale`; checked here like every value.
        "monitor" => {
            if !(value.is_finite() && value > 0.0 && value <= 1.0) {
                return Err(format!(
                    "monitor scales the bus monitor's speed limit, above 0 and at most 1, not {value}"
                ));
            }
        }
        "hand" => {
            if !(value.is_finite() && (0.0..=MAX_HAND_FORCE_N).contains(&value)) {
                return Err(format!(
                    "hand is a force in N, between 0 and {MAX_HAND_FORCE_N}, not {value}"
                ));
            }
            plan.patient = Some(wandering_hand(value));
        }
        "drop" => plan.noise.drop = probability()?,
        "corrupt" => plan.noise.corrupt = probability()?,
        "duplicate" => plan.noise.duplicate = probability()?,
        "delay" => {
            if !(value.is_finite() && (0.0..=1000.0).contains(&value)) {
                return Err(format!("delay is in ms, between 0 and 1000, not {value}"));
            }
            plan.noise.delay = Duration::from_secs_f64(value / 1000.0);
        }
        "jitter" => {
            if !(value.is_finite() && (0.0..=1000.0).contains(&value)) {
                return Err(format!("jitter is in ms, between 0 and 1000, not {value}"));
            }
            plan.noise.jitter = Duration::from_secs_f64(value / 1000.0);
        }
        _ => {
            return Err(format!(
                "unknown setting '{name}': use drop, corrupt, duplicate, delay, jitter, seed, hand or monitor"
            ));
        }
    }
    Ok(())
}

/// The strongest hand `hand=N` accepts, N: the motors push F with a few newtons only.
const MAX_HAND_FORCE_N: f64 = 50.0;

/// A patient's hand pulling F, with up to `max_force_n`, towards a target wandering slowly
/// over a 160 x 80 mm patch about the exercises' default centre.
fn wandering_hand(max_force_n: f64) -> Patient {
    Patient::SpringDamper(SpringDamperHand {
        centre_mm: ExerciseParams::DEFAULT_CENTRE,
        amplitude_mm: Point::new(80.0, 40.0),
        frequency_hz: [0.11, 0.17],
        stiffness_n_per_mm: 0.05,
        damping_n_s_per_mm: 0.001,
        max_force_n,
    })
}

fn axis_of(motor: &str) -> Result<Axis, String> {
    match motor {
        "m1" => Ok(Axis::M1),
        "m2" => Ok(Axis::M2),
        other => Err(format!("'{other}' is not a motor: use m1 or m2")),
    }
}

/// The board (chain index) that drives `motor`.
fn board_of(motor: &str) -> Result<usize, String> {
    let axis = axis_of(motor)?;
    Ok(BOARD_AXES
        .iter()
        .position(|a| *a == axis)
        .expect("both motors are wired"))
}

/// How long the simulated device is watched after a run with faults, s of its clock: long
/// enough for a board left cruising by a silent host to reach its goal and stop.
const WATCH_AFTER_RUN: Duration = Duration::from_secs(2);

/// On the simulated device, one `injected_fault` safety event per scheduled fault: when it
/// struck (run time and device clock) and how long after it the motors had no drive and the
/// linkage was at rest, watched for a while after the run as the hardware would carry on
/// without the host; or that it never struck because the run ended first.
///
/// # Errors
/// The log cannot be written.
pub fn log_injected_faults(
    device: &mut SimulatedDevice,
    epoch: Duration,
    log: &mut RunLog,
) -> anyhow::Result<()> {
    if device.fired().is_empty() && device.pending().is_empty() {
        return Ok(());
    }
    Transport::delay(device, WATCH_AFTER_RUN);
    let run_s = |t: Duration| t.saturating_sub(epoch).as_secs_f64();
    let end_s = run_s(device.now());
    let mut events = Vec::new();
    for fired in device.fired() {
        let at = fired.scheduled.at;
        let after = |since: Option<Duration>, done: &str, not: &str| {
            since.map_or_else(
                || not.to_owned(),
                |t| format!("{done} {:.3} s later", t.saturating_sub(at).as_secs_f64()),
            )
        };
        events.push((
            run_s(at),
            format!(
                "{} at t = {:.3} s (device clock {:.3} s): {}; {}",
                fired.scheduled.fault,
                run_s(at),
                at.as_secs_f64(),
                after(
                    fired.undriven_since,
                    "motors without drive",
                    "a motor still driven (holding its goal) at the end"
                ),
                after(
                    fired.at_rest_since,
                    "linkage at rest",
                    "the linkage still moving at the end"
                ),
            ),
        ));
    }
    for pending in device.pending() {
        events.push((
            run_s(pending.at),
            format!(
                "never struck ({}): it was due at device clock {:.3} s, and the run ended at t = {end_s:.3} s",
                pending.fault,
                pending.at.as_secs_f64()
            ),
        ));
    }
    for (t_s, message) in events {
        log.write(
            Topic::Safety,
            Duration::from_secs_f64(end_s),
            &SafetyEvent {
                t_s,
                kind: "injected_fault".into(),
                message,
                action: "none".into(),
            },
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(values: &[&str]) -> Result<FaultPlan, Refusal> {
        parse_plan(&values.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>())
    }

    #[test]
    fn faults_and_noise_parse() {
        let p = plan(&["cable@2.5", "jump@1:m2:-300", "drop=0.001", "seed=9"]).unwrap();
        assert_eq!(p.faults.len(), 2);
        assert_eq!(p.faults[0].at, Duration::from_millis(2500));
        assert_eq!(p.faults[0].fault, DeviceFault::CablePulled);
        assert_eq!(
            p.faults[1].fault,
            DeviceFault::EncoderJump {
                axis: Axis::M2,
                counts: -300
            }
        );
        assert_eq!(p.noise.drop, 0.001);
        assert_eq!(p.seed, 9);
    }

    #[test]
    fn motor_one_is_the_far_board() {
        let p = plan(&["mute@1:m1", "reset@1:m2"]).unwrap();
        assert_eq!(p.faults[0].fault, DeviceFault::BoardMute { board: 1 });
        assert_eq!(p.faults[1].fault, DeviceFault::BoardReset { board: 0 });
    }

    #[test]
    fn bad_values_are_refused_with_the_value_named() {
        for bad in [
            "cable",
            "cable@x",
            "cable@-1",
            "cable@NaN",
            "cable@1:m1",
            "mute@1",
            "mute@1:m3",
            "jump@1:m1",
            "jump@1:m1:1.5",
            "lostreply@1:m1",
            "melt@1",
            "drop=2",
            "drop=NaN",
            "delay=-1",
            "jitter=-1",
            "jitter=NaN",
            "hum=0.1",
            "hand=-1",
            "hand=1e9",
            "seed=-1",
        ] {
            let refusal = plan(&[bad]).unwrap_err();
            assert!(refusal.to_string().contains(bad), "{bad}: {refusal}");
        }
    }
}
