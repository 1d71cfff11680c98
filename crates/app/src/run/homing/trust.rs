//! Whether the boards' counters can be trusted in this process: the rules of
//! `docs/device.md` ("Home: the counters are the one memory").

use super::record::{HomingRecord, RecordError, RecordedBoard};

/// How far each board's counter may lie from the count last recorded with the motors at rest
/// before the host stops believing it, counts at the motor's encoder: 20 counts, 0.025 deg at
/// the joint. Each count moves F by k H = 720 mm/rad times 2 pi / 284,000 = 0.016 mm wherever
/// the arm is, so 20 counts are 0.32 mm at F for one motor (0.45 mm with both at the square, at
/// most 0.64 mm). A counter that lost its zero is off by far more unless the arm stood within
/// that of home; the arm pushed by hand with the motors off moves it further too, and is
/// refused until homed, as the host cannot tell the two apart.
pub const TOLERANCE_COUNTS: i32 = 20;

/// What bring-up found, before anything is energised.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BusSeen {
    /// The boards answered as at power-up (their counters then mean nothing).
    pub fresh: bool,
    /// The boards found, axis by axis.
    pub boards: Vec<RecordedBoard>,
    /// Their encoder counts, M1 and M2.
    pub counts: [i32; 2],
    /// Their Home Position registers, M1 and M2 (Read Status with the home item).
    pub home_positions: [i32; 2],
}

/// Why the host does not trust the counters: the arm must be homed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NotHomed {
    /// No homing record for this port.
    NeverHomed {
        /// The port.
        port: String,
    },
    /// The record cannot be used.
    BadRecord(String),
    /// A homing was under way and did not finish.
    HomingInterrupted,
    /// The boards answered as at power-up: their logic supply was cut since homing.
    PowerCycled,
    /// A board did not answer (the bus, its supply, its cable).
    BoardMissing(String),
    /// Other boards than the ones homed answer on the port.
    BoardsChanged,
    /// Bring-up failed (after it may have addressed boards that had restarted).
    BringUpFailed(String),
    /// A board's Home Position register no longer holds the index count `home` latched in
    /// it: the board restarted (its supply was cut) since homing, whoever addressed it since.
    HomeTokenLost {
        /// 0 for M1, 1 for M2.
        axis: usize,
        /// The register as `home` left it.
        recorded: i32,
        /// The register now.
        found: i32,
    },
    /// A counter lies too far from the count recorded when the motors were last at rest.
    CountsDisagree {
        /// 0 for M1, 1 for M2.
        axis: usize,
        /// The recorded count.
        recorded: i32,
        /// The count now.
        found: i32,
    },
    /// After a run that did not close the bus, a counter reads a pose outside the joint
    /// limits.
    OutOfRange {
        /// 0 for M1, 1 for M2.
        axis: usize,
        /// The count now.
        found: i32,
    },
}

impl std::fmt::Display for NotHomed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NeverHomed { port } => write!(f, "the device on {port} has not been homed"),
            Self::BadRecord(why) => write!(f, "{why}"),
            Self::HomingInterrupted => f.write_str("the last homing did not finish"),
            Self::PowerCycled => f.write_str(
                "the boards answer as at power-up: their supply was cut since homing, so their \
                 counters no longer know where the arm is",
            ),
            Self::BoardMissing(why) => write!(f, "a board does not answer ({why})"),
            Self::BringUpFailed(why) => write!(f, "the device did not come up ({why})"),
            Self::BoardsChanged => {
                f.write_str("other boards answer on the port than the ones homed")
            }
            Self::HomeTokenLost {
                axis,
                recorded,
                found,
            } => write!(
                f,
                "M{}'s board holds home position {found} where homing left {recorded}: it has \
                 restarted (its supply was cut) since homing, so its counter no longer knows \
                 where the arm is",
                axis + 1
            ),
            Self::CountsDisagree {
                axis,
                recorded,
                found,
            } => write!(
                f,
                "M{}'s counter reads {found} counts where {recorded} were recorded at rest, \
                 beyond the {TOLERANCE_COUNTS} counts allowed (the arm was moved, or the counter \
                 changed, since)",
                axis + 1
            ),
            Self::OutOfRange { axis, found } => write!(
                f,
                "after a run that did not end, M{}'s counter reads {found} counts, outside the \
                 joint limits",
                axis + 1
            ),
        }
    }
}

impl NotHomed {
    /// The one line of the refusal: why, and what to do.
    #[must_use]
    pub fn refusal_line(&self) -> String {
        format!(
            "the arm must be homed before it moves: {self}; put it at the home alignment mark \
             with the motors off and run `nurse-ctl home` (docs/cli.md)"
        )
    }
}

/// A device whose counters the host trusts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Homed {
    /// The record that vouches for them.
    pub record: HomingRecord,
    /// The process whose run did not close the bus (killed, or its computer restarted), when
    /// that is how the record was left.
    pub run_not_closed: Option<u32>,
}

/// Judges the counters found by bring-up against the record. `range_counts` is each board's
/// lowest and highest count inside the joint limits.
///
/// - No record, a record that cannot be read, or a homing that did not finish: not homed.
/// - Boards that answer as at power-up: not homed, whatever the record says.
/// - Other boards (addresses, types, versions): not homed.
/// - A Home Position register that differs from the record's: not homed, whichever kind of
///   record (at rest, or left by a run that did not close the bus). Only `home` arms the
///   capture that writes it and a power-up clears it, so this catches a power cycle even after
///   another process (another data folder, a bring-up that failed) addressed the fresh boards.
/// - A record written at rest: each counter within [`TOLERANCE_COUNTS`] of the recorded one.
/// - A record left by a run that did not close the bus (the process killed, the computer
///   restarted): the boards, still powered, stopped on their own and kept counting, so their
///   counters stand; they must only read a pose inside the joint limits.
///
/// # Errors
/// Why the device is not homed.
pub fn judge(
    record: Result<Option<HomingRecord>, RecordError>,
    port: &str,
    seen: &BusSeen,
    range_counts: [(i32, i32); 2],
) -> Result<Homed, NotHomed> {
    let record = match record {
        Ok(Some(record)) => record,
        Ok(None) => {
            return Err(NotHomed::NeverHomed {
                port: port.to_owned(),
            });
        }
        Err(e) => return Err(NotHomed::BadRecord(e.to_string())),
    };
    if record.homing_under_way {
        return Err(NotHomed::HomingInterrupted);
    }
    if seen.fresh {
        return Err(NotHomed::PowerCycled);
    }
    if record.boards != seen.boards {
        return Err(NotHomed::BoardsChanged);
    }
    for (axis, (found, recorded)) in seen
        .home_positions
        .into_iter()
        .zip(record.home_positions)
        .enumerate()
    {
        if found != recorded {
            return Err(NotHomed::HomeTokenLost {
                axis,
                recorded,
                found,
            });
        }
    }
    let run_not_closed = record.under_way_pid;
    for (axis, (found, (low, high))) in seen.counts.into_iter().zip(range_counts).enumerate() {
        if run_not_closed.is_some() {
            if !(low..=high).contains(&found) {
                return Err(NotHomed::OutOfRange { axis, found });
            }
        } else {
            let recorded = record.last_counts[axis];
            if (i64::from(found) - i64::from(recorded)).abs() > i64::from(TOLERANCE_COUNTS) {
                return Err(NotHomed::CountsDisagree {
                    axis,
                    recorded,
                    found,
                });
            }
        }
    }
    Ok(Homed {
        record,
        run_not_closed,
    })
}

#[cfg(test)]
mod tests {
    use super::super::record::{HomedBy, RECORD_FORMAT};
    use super::*;

    const BOARDS: [RecordedBoard; 2] = [
        RecordedBoard {
            address: 1,
            device_type: 0,
            version: 10,
        },
        RecordedBoard {
            address: 2,
            device_type: 0,
            version: 10,
        },
    ];
    const RANGE: [(i32, i32); 2] = [(-106_500, 35_500), (-35_500, 106_500)];

    fn record(last_counts: [i32; 2], under_way_pid: Option<u32>) -> HomingRecord {
        HomingRecord {
            format: RECORD_FORMAT,
            port: "/dev/ttyX".into(),
            homed_at_unix_s: 1,
            homed_by: HomedBy::IndexPulse,
            boards: BOARDS.to_vec(),
            last_counts,
            recorded_at_unix_s: 2,
            under_way_pid,
            homing_under_way: false,
            home_positions: HOME,
        }
    }

    /// The index counts `home` latched (in the tests' records).
    const HOME: [i32; 2] = [1234, -987];

    fn seen(fresh: bool, counts: [i32; 2]) -> BusSeen {
        BusSeen {
            fresh,
            boards: BOARDS.to_vec(),
            counts,
            home_positions: HOME,
        }
    }

    fn judged(record: HomingRecord, seen: &BusSeen) -> Result<Homed, NotHomed> {
        judge(Ok(Some(record)), "/dev/ttyX", seen, RANGE)
    }

    #[test]
    fn counters_within_the_tolerance_of_the_record_at_rest_are_trusted() {
        let at_rest = record([1000, -2000], None);
        assert!(judged(at_rest.clone(), &seen(false, [1020, -2020])).is_ok());
        assert_eq!(
            judged(at_rest, &seen(false, [1000, -2021])),
            Err(NotHomed::CountsDisagree {
                axis: 1,
                recorded: -2000,
                found: -2021
            })
        );
    }

    #[test]
    fn boards_at_power_up_are_never_trusted_whatever_their_counts() {
        // A power cycle at home leaves counters at zero, where the record may say zero too.
        assert_eq!(
            judged(record([0, 0], None), &seen(true, [0, 0])),
            Err(NotHomed::PowerCycled)
        );
    }

    #[test]
    fn a_killed_run_leaves_the_counters_trusted_inside_the_joint_limits_only() {
        let killed = record([0, 0], Some(4242));
        let homed = judged(killed.clone(), &seen(false, [-50_000, 60_000])).unwrap();
        assert_eq!(homed.run_not_closed, Some(4242));
        assert_eq!(
            judged(killed, &seen(false, [-50_000, 106_501])),
            Err(NotHomed::OutOfRange {
                axis: 1,
                found: 106_501
            })
        );
    }

    #[test]
    fn no_record_an_unfinished_homing_or_other_boards_are_not_homed() {
        assert_eq!(
            judge(Ok(None), "/dev/ttyX", &seen(false, [0, 0]), RANGE),
            Err(NotHomed::NeverHomed {
                port: "/dev/ttyX".into()
            })
        );
        let mut homing = record([0, 0], None);
        homing.homing_under_way = true;
        assert_eq!(
            judged(homing, &seen(false, [0, 0])),
            Err(NotHomed::HomingInterrupted)
        );
        let mut other = seen(false, [0, 0]);
        other.boards[1].version = 11;
        assert_eq!(
            judged(record([0, 0], None), &other),
            Err(NotHomed::BoardsChanged)
        );
    }

    /// Boards power-cycled and then addressed by another process no longer look fresh, and
    /// at home their counters read what the record says: only the cleared Home Position
    /// register tells, for a record at rest and for one left by a killed run alike.
    #[test]
    fn boards_addressed_since_a_power_cycle_are_refused_by_their_cleared_home_register() {
        let mut cycled = seen(false, [0, 0]);
        cycled.home_positions = [0, 0];
        for under_way in [None, Some(4242)] {
            assert_eq!(
                judged(record([0, 0], under_way), &cycled),
                Err(NotHomed::HomeTokenLost {
                    axis: 0,
                    recorded: 1234,
                    found: 0
                })
            );
        }
        let mut one = seen(false, [0, 0]);
        one.home_positions[1] = 0;
        assert!(matches!(
            judged(record([0, 0], Some(4242)), &one),
            Err(NotHomed::HomeTokenLost { axis: 1, .. })
        ));
        let line = NotHomed::HomeTokenLost {
            axis: 1,
            recorded: -987,
            found: 0,
        }
        .refusal_line();
        assert!(line.contains("M2's board holds home position 0"), "{line}");
    }

    #[test]
    fn the_refusal_says_how_to_home() {
        let line = NotHomed::PowerCycled.refusal_line();
        assert!(line.starts_with("the arm must be homed before it moves: "));
        assert!(line.contains("`nurse-ctl home`"));
        assert!(!line.contains('\n'));
    }
}
