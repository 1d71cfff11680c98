//! What a stream's sequence numbers and time stamps say: each frame's place in the stream
//! (16-bit numbers and 32-bit microsecond stamps unwrapped), gaps (numbers never received),
//! frames that arrive late (out of order) or twice, and a sequence that jumps back too far to
//! be a reordering (the handgrip restarted).

use std::collections::BTreeSet;

use super::frame::ImuFrame;

/// How far behind the newest frame a late frame may be and still count as reordered, frames:
/// a third of a second at 100 Hz. Farther back is a restart.
pub const REORDER_WINDOW: u64 = 32;

/// Where a frame belongs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arrival {
    /// The newest so far (after a gap of `missed` numbers, 0 if none).
    Next {
        /// Numbers skipped just before it.
        missed: u64,
    },
    /// Older than the newest, filling a gap: out of order.
    Late,
    /// A number already received.
    Duplicate,
    /// Far older than the newest, or newer with a time stamp no later: the sequence started
    /// again (not kept).
    Restart {
        /// The newest number before it (16-bit, as sent).
        from: u16,
        /// Its number.
        to: u16,
    },
}

/// The counts of a stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct SequenceCounts {
    /// Frames received and kept (in order or late).
    pub frames: u64,
    /// Runs of consecutive numbers never received.
    pub gaps: u64,
    /// Numbers never received (a frame that arrived bad also leaves its number missing).
    pub missing_frames: u64,
    /// Frames that arrived after a newer one (and filled their gap).
    pub out_of_order: u64,
    /// Frames whose number had already been received.
    pub duplicates: u64,
}

/// Unwraps sequence numbers and time stamps and counts what they show.
#[derive(Debug, Clone, Default)]
pub struct SequenceTracker {
    /// The newest frame's unwrapped number and time stamp (us).
    newest: Option<(u64, i64)>,
    /// The first frame's time stamp (us, unwrapped): time zero of the samples.
    first_t_us: i64,
    /// Missing numbers within [`REORDER_WINDOW`] of the newest, which a late frame may fill.
    missing: BTreeSet<u64>,
    counts: SequenceCounts,
}

impl SequenceTracker {
    /// A tracker that has seen nothing.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The counts so far.
    #[must_use]
    pub const fn counts(&self) -> SequenceCounts {
        self.counts
    }

    /// The newest number received (16-bit, as sent).
    #[must_use]
    #[allow(clippy::cast_possible_truncation)] // The wire's number is the low 16 bits.
    pub fn newest(&self) -> Option<u16> {
        self.newest.map(|(seq, _)| seq as u16)
    }

    /// Places `frame`; with its time since the first frame, s, unless it is a duplicate or
    /// a restart (which is not kept).
    pub fn accept(&mut self, frame: &ImuFrame) -> (Arrival, Option<f64>) {
        let Some((newest, newest_t)) = self.newest else {
            self.newest = Some((u64::from(frame.seq), i64::from(frame.t_us)));
            self.first_t_us = i64::from(frame.t_us);
            self.counts.frames = 1;
            return (Arrival::Next { missed: 0 }, Some(0.0));
        };
        #[allow(clippy::cast_possible_truncation)]
        let ahead = i64::from(frame.seq.wrapping_sub(newest as u16) as i16);
        #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
        let t_us = newest_t + i64::from(frame.t_us.wrapping_sub(newest_t as u32) as i32);
        #[allow(clippy::cast_precision_loss)]
        let t_s = (t_us - self.first_t_us) as f64 * 1e-6;
        #[allow(clippy::cast_possible_truncation)]
        let restart = Arrival::Restart {
            from: newest as u16,
            to: frame.seq,
        };
        let behind = ahead.unsigned_abs();
        if ahead > 0 {
            let missed = behind - 1;
            if t_us <= newest_t {
                return (restart, None);
            }
            if missed > 0 {
                self.counts.gaps += 1;
                self.counts.missing_frames += missed;
                self.missing.extend(newest + 1..newest + behind);
            }
            let seq = newest + behind;
            self.newest = Some((seq, t_us));
            self.missing = self.missing.split_off(&seq.saturating_sub(REORDER_WINDOW));
            self.counts.frames += 1;
            return (Arrival::Next { missed }, Some(t_s));
        }
        if ahead == 0 {
            self.counts.duplicates += 1;
            return (Arrival::Duplicate, None);
        }
        let Some(seq) = newest.checked_sub(behind) else {
            return (restart, None);
        };
        if self.missing.remove(&seq) {
            let before = seq
                .checked_sub(1)
                .is_some_and(|s| self.missing.contains(&s));
            let after = self.missing.contains(&(seq + 1));
            match (before, after) {
                (false, false) => self.counts.gaps -= 1,
                (true, true) => self.counts.gaps += 1,
                _ => {}
            }
            self.counts.missing_frames -= 1;
            self.counts.out_of_order += 1;
            self.counts.frames += 1;
            (Arrival::Late, Some(t_s))
        } else if behind <= REORDER_WINDOW {
            self.counts.duplicates += 1;
            (Arrival::Duplicate, None)
        } else {
            (restart, None)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(seq: u16) -> ImuFrame {
        ImuFrame {
            seq,
            t_us: u32::from(seq).wrapping_mul(10_000),
            orientation_wxyz: [1.0, 0.0, 0.0, 0.0],
            rate_rad_s: [0.0; 3],
        }
    }

    fn feed(seqs: &[u16]) -> (SequenceTracker, Vec<Arrival>) {
        let mut t = SequenceTracker::new();
        let arrivals = seqs.iter().map(|&s| t.accept(&at(s)).0).collect();
        (t, arrivals)
    }

    #[test]
    fn gaps_reordering_and_duplicates_are_counted_apart() {
        // 3 and 4 lost; 7 and 8 swapped; 9 twice.
        let (t, arrivals) = feed(&[0, 1, 2, 5, 6, 8, 7, 9, 9, 10]);
        assert_eq!(arrivals[3], Arrival::Next { missed: 2 });
        assert_eq!(arrivals[6], Arrival::Late);
        assert_eq!(arrivals[8], Arrival::Duplicate);
        assert_eq!(
            t.counts(),
            SequenceCounts {
                frames: 9,
                gaps: 1,
                missing_frames: 2,
                out_of_order: 1,
                duplicates: 1,
            }
        );
    }

    #[test]
    fn a_late_frame_in_the_middle_of_a_gap_splits_it() {
        let (t, _) = feed(&[0, 4, 2]);
        assert_eq!(t.counts().gaps, 2);
        assert_eq!(t.counts().missing_frames, 2);
        let (t, _) = feed(&[0, 4, 1, 2, 3]);
        assert_eq!(t.counts().gaps, 0);
        assert_eq!(t.counts().out_of_order, 3);
    }

    #[test]
    fn numbers_and_stamps_unwrap() {
        let mut t = SequenceTracker::new();
        let mut f = at(65_534);
        f.t_us = u32::MAX - 5_000;
        assert_eq!(t.accept(&f), (Arrival::Next { missed: 0 }, Some(0.0)));
        let mut g = at(1);
        g.t_us = 25_000 - 5_001;
        let (arrival, t_s) = t.accept(&g);
        assert_eq!(arrival, Arrival::Next { missed: 2 });
        assert!((t_s.unwrap() - 0.025).abs() < 1e-9, "{t_s:?}");
    }

    #[test]
    fn a_jump_back_beyond_the_window_is_a_restart() {
        let seqs: Vec<u16> = (0..100).chain([0]).collect();
        let (t, arrivals) = feed(&seqs);
        assert_eq!(arrivals[100], Arrival::Restart { from: 99, to: 0 });
        assert_eq!(t.counts().frames, 100);
    }
}
