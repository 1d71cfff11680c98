//! A session's VARONE and hand figures as the view reads them (migration V5's columns): the
//! store's own types, [`VaroneFigures`] and [`HandFigures`], so that the device, the wire and
//! the page carry one shape of them.

use nurse_store::{HandFigures, VaroneFigures};

/// The columns [`read`] reads, in order, of the session aliased `s`.
pub(super) const COLUMNS: &str = "s.varone_motion, s.varone_levels, s.varone_rms_error_deg, \
     s.varone_rom_pronosupination_deg, s.varone_rom_deviation_deg, s.varone_rom_flexion_deg, \
     s.varone_sparc, s.hand_mean_speed_mm_s, s.hand_peak_speed_mm_s, s.hand_sparc";

/// The figures in [`COLUMNS`] from column `first` of `row` on. The schema's checks hold the
/// levels to three of 0 to 10; a row that breaks them anyway (written before the check, or by
/// hand as the owner) shows no VARONE figures rather than wrong ones.
pub(super) fn read(
    row: &postgres::Row,
    first: usize,
) -> (Option<VaroneFigures>, Option<HandFigures>) {
    let at = |k: usize| first + k;
    let motion: Option<String> = row.get(at(0));
    let levels: Option<Vec<i32>> = row.get(at(1));
    let levels = levels.and_then(|l| {
        let l: Vec<u8> = l
            .into_iter()
            .map(|v| u8::try_from(v).ok())
            .collect::<Option<_>>()?;
        <[u8; 3]>::try_from(l).ok()
    });
    let range: [Option<f64>; 3] = [row.get(at(3)), row.get(at(4)), row.get(at(5))];
    let varone = motion.zip(levels).map(|(motion, levels)| VaroneFigures {
        motion,
        levels,
        rms_error_deg: row.get(at(2)),
        range_of_motion_deg: match range {
            [Some(p), Some(d), Some(f)] => Some([p, d, f]),
            _ => None,
        },
        sparc: row.get(at(6)),
    });
    let (mean, peak): (Option<f64>, Option<f64>) = (row.get(at(7)), row.get(at(8)));
    let hand = mean.zip(peak).map(|(mean, peak)| HandFigures {
        mean_speed_mm_s: mean,
        peak_speed_mm_s: peak,
        sparc: row.get(at(9)),
    });
    (varone, hand)
}
