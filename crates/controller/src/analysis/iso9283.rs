//! ISO 9283 pose accuracy (AP) and pose repeatability (RP) at one commanded position.

use nurse_kinematics::Point;

use super::error::{AnalysisError, at_least};

/// Statistics of the positions attained when one commanded position is reached n times
/// (`docs/device.md`): l_i = |p_i - mean|, L = mean of l_i, S = sample standard deviation of l_i,
/// repeatability R = L + 3 S, accuracy AP = |mean - commanded|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseStats {
    /// How many attained positions.
    pub count: usize,
    /// Barycentre of the attained positions, mm.
    pub mean: Point,
    /// L: mean distance to the barycentre, mm.
    pub l_mean_mm: f64,
    /// S: sample standard deviation (n - 1) of those distances, mm.
    pub s_mm: f64,
    /// R = L + 3 S, mm.
    pub repeatability_mm: f64,
    /// AP = |mean - commanded|, mm.
    pub accuracy_mm: f64,
}

impl PoseStats {
    /// The statistics of `attained` (at least two) for `commanded`.
    pub fn new(commanded: Point, attained: &[Point]) -> Result<Self, AnalysisError> {
        at_least(attained.len(), 2)?;
        let n = attained.len() as f64;
        let sum = attained.iter().fold(Point::ORIGIN, |acc, &p| acc + p);
        let mean = sum * (1.0 / n);
        let l_mean_mm = attained.iter().map(|p| p.distance(mean)).sum::<f64>() / n;
        let variance = attained
            .iter()
            .map(|p| {
                let d = p.distance(mean) - l_mean_mm;
                d * d
            })
            .sum::<f64>()
            / (n - 1.0);
        let s_mm = libm::sqrt(variance);
        Ok(Self {
            count: attained.len(),
            mean,
            l_mean_mm,
            s_mm,
            repeatability_mm: l_mean_mm + 3.0 * s_mm,
            accuracy_mm: mean.distance(commanded),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_point_set() {
        // Four points about (10, 0) at distances 1, 1, 3, 3: mean (10, 0), L = 2,
        // S = sqrt(4 / 3), R = 2 + 3 * 1.1547 = 5.4641; commanded (10, 4): AP = 4.
        let attained = [
            Point::new(11.0, 0.0),
            Point::new(9.0, 0.0),
            Point::new(10.0, 3.0),
            Point::new(10.0, -3.0),
        ];
        let s = PoseStats::new(Point::new(10.0, 4.0), &attained).unwrap();
        assert_eq!(s.count, 4);
        assert!(s.mean.distance(Point::new(10.0, 0.0)) < 1e-12);
        assert!((s.l_mean_mm - 2.0).abs() < 1e-12);
        assert!((s.s_mm - (4.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!((s.repeatability_mm - (2.0 + 3.0 * (4.0f64 / 3.0).sqrt())).abs() < 1e-12);
        assert!((s.accuracy_mm - 4.0).abs() < 1e-12);
    }

    #[test]
    fn identical_points_have_zero_spread_and_one_point_is_refused() {
        let p = Point::new(-496.0, 700.0);
        let s = PoseStats::new(p, &[p; 30]).unwrap();
        assert_eq!((s.repeatability_mm, s.accuracy_mm), (0.0, 0.0));
        assert_eq!(
            PoseStats::new(p, &[p]),
            Err(AnalysisError::TooFewSamples { count: 1, min: 2 })
        );
    }
}
