//! The no-progress rule in the law: an arm held still (caught on something, or a patient
//! holding it against the robot) ends the repetition soon after the help is whole; a slow
//! patient who moves is left to go on.

use super::*;

/// The 0 N patient carried along the line at `lvl` (the boards reach a set-point a cycle late
/// and report it a cycle later still, as in `run`) until the law's progress reaches
/// `block_at`, then the arm blocked there: F measured where it was, still, whatever the
/// set-point; the soft servo between them a spring of 0.3 N/mm the obstacle holds, which is
/// the force the estimate sees on F.
fn blocked(lvl: i32, block_at: f64, max_s: f64) -> Run {
    let path = line();
    let mut law = AssistLaw::new(path, level(lvl), AssistParams::PROTOTYPE).unwrap();
    let mut sent = [path.position(0.0); 2];
    let mut held: Option<Point> = (block_at <= 0.0).then(|| path.position(0.0));
    let mut steps = Vec::new();
    let mut outcome = None;
    for k in 0..=(max_s / CYCLE_S).round() as u32 {
        let (measured_f_mm, patient_force_n) =
            held.map_or((sent[0], Point::ORIGIN), |f| (f, (f - sent[0]) * 0.3));
        let input = AssistInput {
            t_s: f64::from(k) * CYCLE_S,
            measured_f_mm,
            measured_v_mm_s: Point::ORIGIN,
            patient_force_n,
            force_resolved: true,
        };
        let out = law.step(&input);
        steps.push((input, out));
        if held.is_none() && out.progress >= block_at {
            held = Some(sent[0]);
        }
        sent = [sent[1], out.setpoint.position];
        if let AssistState::Finished(o) = out.state {
            outcome = Some(o);
            break;
        }
    }
    Run {
        outcome,
        steps,
        summary: *law.summary(),
    }
}

/// Blocked from the start at level 60: the target runs on, the help grows to its whole share
/// (0.6 x 2.3 N) a second behind, and two seconds of that without the arm advancing end the
/// repetition as `no_progress`, smoothly, at about 3.5 s instead of the stall's 6 s.
#[test]
fn a_blocked_arm_stops_for_no_progress_before_the_stall() {
    let r = blocked(60, 0.0, 10.0);
    let Some(Outcome::Stopped(StopReason::NoProgress { held_s })) = r.outcome else {
        panic!("{:?}", r.outcome);
    };
    assert!((held_s - 2.0).abs() < 0.021, "{held_s}");
    let took = r.summary.elapsed_s;
    assert!(took > 2.5 && took < 4.0, "{took} s");
    let peak_help = r
        .steps
        .iter()
        .map(|(_, o)| o.help_force_n.norm())
        .fold(0.0, f64::max);
    assert!((peak_help - 0.6 * 2.3).abs() < 1e-6, "{peak_help}");
    for w in r.steps.windows(2) {
        let (a, b) = (w[0].1.setpoint.velocity_mm_s, w[1].1.setpoint.velocity_mm_s);
        assert!((a - b).norm() <= 2000.0 * CYCLE_S + 1e-6, "{a:?} -> {b:?}");
    }
    assert_eq!(StopReason::NoProgress { held_s }.name(), "no_progress");
}

/// Without help there is nothing at its whole share: at level 0 and resisting, a blocked arm is
/// left to the stall rule.
#[test]
fn without_help_a_blocked_arm_stalls() {
    for lvl in [0, -40] {
        let r = blocked(lvl, 0.0, 10.0);
        assert!(
            matches!(
                r.outcome,
                Some(Outcome::Stopped(StopReason::Stalled { .. }))
            ),
            "level {lvl}: {:?}",
            r.outcome
        );
    }
}

/// A patient whose arm drags (a viscous 120 N s/m against the level's 1.38 N: about 10 mm/s,
/// a twentieth of the line's pace) moves on with the whole help and is stopped only by the
/// stall rule, well along the line (a crawl under the rule's 5 mm in 2 s is
/// `no_progress::tests`).
#[test]
fn a_slow_patient_who_moves_is_not_stopped() {
    let slow = start_run(&line(), 60, 10.0, |_, _, v, _| v * -0.12);
    assert!(
        matches!(
            slow.outcome,
            Some(Outcome::Stopped(StopReason::Stalled { .. }))
        ),
        "{:?}",
        slow.outcome
    );
    let (last, _) = slow.steps.last().unwrap();
    let moved_mm = last.measured_f_mm.distance(line().position(0.0));
    assert!(moved_mm > 30.0, "{moved_mm} mm");
}

/// Blocked in the last second of pace (three quarters along the line), where the target waits at the path's end and cannot
/// lead by the second that makes the help whole: the help can grow no more there either, and
/// the repetition stops for no progress rather than stalling at 6 s.
#[test]
fn a_blocked_arm_near_the_end_stops_for_no_progress() {
    let r = blocked(60, 0.75, 10.0);
    assert!(
        matches!(
            r.outcome,
            Some(Outcome::Stopped(StopReason::NoProgress { .. }))
        ),
        "{:?}",
        r.outcome
    );
    assert!(r.summary.elapsed_s < 5.5, "{} s", r.summary.elapsed_s);
    // Held about 20 mm short of the end, the help there well under its whole 1.38 N.
    let (input, _) = r.steps.last().unwrap();
    let short_mm = input.measured_f_mm.distance(line().position(3.0));
    assert!(short_mm > 15.0 && short_mm < 30.0, "{short_mm} mm");
    let help_n = r
        .steps
        .iter()
        .rev()
        .find(|(_, o)| o.state == AssistState::Running)
        .map(|(_, o)| o.help_force_n.norm())
        .unwrap();
    assert!(help_n > 0.0 && help_n < 0.6 * 2.3 - 0.3, "{help_n} N");
}
