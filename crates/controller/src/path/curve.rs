//! The curves of the exercise library: line, arc (and full circle), figure eight.

use core::f64::consts::TAU;

use nurse_kinematics::Point;

use super::Curve;
use super::error::{PathError, finite, positive};

/// A curve's point and its derivatives with respect to the parameter `s`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CurvePoint {
    /// The point, mm.
    pub point: Point,
    /// dP/ds, mm per unit of s.
    pub d1: Point,
    /// d2P/ds2, mm per unit of s squared.
    pub d2: Point,
}

fn check_point(what: &'static str, p: Point) -> Result<Point, PathError> {
    if p.is_finite() {
        Ok(p)
    } else {
        Err(PathError::NonFinite { what })
    }
}

/// The straight segment from `from` (s = 0) to `to` (s = 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    from: Point,
    to: Point,
}

impl Line {
    /// A segment between two finite points (they may coincide: the curve then holds still).
    pub fn new(from: Point, to: Point) -> Result<Self, PathError> {
        Ok(Self {
            from: check_point("line start", from)?,
            to: check_point("line end", to)?,
        })
    }

    /// Length, mm.
    #[must_use]
    pub fn length_mm(&self) -> f64 {
        self.from.distance(self.to)
    }
}

impl Curve for Line {
    fn at(&self, s: f64) -> CurvePoint {
        let d = self.to - self.from;
        CurvePoint {
            point: self.from + d * s,
            d1: d,
            d2: Point::ORIGIN,
        }
    }
}

/// A circular arc about `centre`: angle `start_rad + sweep_rad * s`, so s = 0 is the start and
/// s = 1 the end. A positive sweep turns counter-clockwise. A sweep of one turn is a full
/// circle, closed with period 1 in s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    centre: Point,
    radius_mm: f64,
    start_rad: f64,
    sweep_rad: f64,
}

impl Arc {
    /// An arc; the radius must be positive, the angles finite.
    pub fn new(
        centre: Point,
        radius_mm: f64,
        start_rad: f64,
        sweep_rad: f64,
    ) -> Result<Self, PathError> {
        Ok(Self {
            centre: check_point("arc centre", centre)?,
            radius_mm: positive("arc radius (mm)", radius_mm)?,
            start_rad: finite("arc start angle", start_rad)?,
            sweep_rad: finite("arc sweep", sweep_rad)?,
        })
    }

    /// A full counter-clockwise circle starting at angle `start_rad`.
    pub fn circle(centre: Point, radius_mm: f64, start_rad: f64) -> Result<Self, PathError> {
        Self::new(centre, radius_mm, start_rad, TAU)
    }

    /// The centre, mm.
    #[must_use]
    pub const fn centre(&self) -> Point {
        self.centre
    }

    /// The radius, mm.
    #[must_use]
    pub const fn radius_mm(&self) -> f64 {
        self.radius_mm
    }
}

impl Curve for Arc {
    fn at(&self, s: f64) -> CurvePoint {
        let angle = self.start_rad + self.sweep_rad * s;
        let radial = Point::from_angle(angle);
        let w = self.sweep_rad;
        CurvePoint {
            point: self.centre + radial * self.radius_mm,
            // d/ds of (cos, sin) is w (-sin, cos) = -w * perp_cw.
            d1: radial.perp_cw() * (-self.radius_mm * w),
            d2: radial * (-self.radius_mm * w * w),
        }
    }
}

/// The horizontal lemniscate of Gerono of `docs/device.md`, with `s` counted in loops:
/// x = cx - a cos(2 pi s), y = cy + b sin(4 pi s). It starts (s = 0) at its left tip and closes
/// with period 1; at s = t / T this is the device's x = cx - a cos(2 pi t / T).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FigureEight {
    centre: Point,
    half_width_mm: f64,
    half_height_mm: f64,
}

impl FigureEight {
    /// Default centre, mm.
    pub const DEFAULT_CENTRE: Point = Point::new(0.0, 424.0);
    /// Default half-width a, mm.
    pub const DEFAULT_HALF_WIDTH_MM: f64 = 150.0;
    /// Default half-height b, mm.
    pub const DEFAULT_HALF_HEIGHT_MM: f64 = 75.0;

    /// A figure eight of half-width `a` and half-height `b` (both positive) about `centre`.
    pub fn new(centre: Point, half_width_mm: f64, half_height_mm: f64) -> Result<Self, PathError> {
        Ok(Self {
            centre: check_point("figure-eight centre", centre)?,
            half_width_mm: positive("figure-eight half-width (mm)", half_width_mm)?,
            half_height_mm: positive("figure-eight half-height (mm)", half_height_mm)?,
        })
    }

    /// The figure eight of `docs/device.md`: centre (0, 424) mm, a = 150 mm, b = 75 mm.
    #[must_use]
    pub const fn device_default() -> Self {
        Self {
            centre: Self::DEFAULT_CENTRE,
            half_width_mm: Self::DEFAULT_HALF_WIDTH_MM,
            half_height_mm: Self::DEFAULT_HALF_HEIGHT_MM,
        }
    }
}

impl Curve for FigureEight {
    fn at(&self, s: f64) -> CurvePoint {
        let (a, b) = (self.half_width_mm, self.half_height_mm);
        let (w1, w2) = (TAU, 2.0 * TAU);
        let (sin1, cos1) = (libm::sin(w1 * s), libm::cos(w1 * s));
        let (sin2, cos2) = (libm::sin(w2 * s), libm::cos(w2 * s));
        CurvePoint {
            point: self.centre + Point::new(-a * cos1, b * sin2),
            d1: Point::new(a * w1 * sin1, b * w2 * cos2),
            d2: Point::new(a * w1 * w1 * cos1, -b * w2 * w2 * sin2),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Point, b: Point, tol_mm: f64) -> bool {
        a.distance(b) <= tol_mm
    }

    /// Central differences in s against the analytic derivatives.
    fn assert_derivatives(curve: &impl Curve) {
        let h = 1e-5;
        for i in 0..=20 {
            let s = f64::from(i) / 20.0;
            let c = curve.at(s);
            let (lo, hi) = (curve.at(s - h).point, curve.at(s + h).point);
            let d1 = (hi - lo) * (0.5 / h);
            let d2 = (hi + lo - c.point * 2.0) * (1.0 / (h * h));
            assert!(close(c.d1, d1, 1e-4 * (1.0 + c.d1.norm())), "d1 at s = {s}");
            assert!(close(c.d2, d2, 1e-2 * (1.0 + c.d2.norm())), "d2 at s = {s}");
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        assert_derivatives(&Line::new(Point::new(1.0, 2.0), Point::new(40.0, -3.0)).unwrap());
        assert_derivatives(&Arc::new(Point::new(5.0, 400.0), 120.0, 0.3, -1.2).unwrap());
        assert_derivatives(&FigureEight::device_default());
    }

    #[test]
    fn figure_eight_starts_at_its_left_tip_and_crosses_at_the_centre() {
        let f8 = FigureEight::device_default();
        assert!(close(f8.at(0.0).point, Point::new(-150.0, 424.0), 1e-12));
        assert!(close(f8.at(0.25).point, Point::new(0.0, 424.0), 1e-9));
        assert!(close(f8.at(0.5).point, Point::new(150.0, 424.0), 1e-9));
        assert!(close(f8.at(1.0).point, f8.at(0.0).point, 1e-9));
        // Highest point of the first lobe: s = 1/8, y = cy + b.
        assert!((f8.at(0.125).point.y_mm - 499.0).abs() < 1e-9);
    }

    #[test]
    fn arc_and_circle_geometry() {
        let arc = Arc::new(Point::ORIGIN, 100.0, 0.0, core::f64::consts::FRAC_PI_2).unwrap();
        assert!(close(arc.at(0.0).point, Point::new(100.0, 0.0), 1e-12));
        assert!(close(arc.at(1.0).point, Point::new(0.0, 100.0), 1e-12));
        let circle = Arc::circle(Point::new(0.0, 424.0), 50.0, 0.0).unwrap();
        assert!(close(circle.at(1.0).point, circle.at(0.0).point, 1e-12));
    }

    #[test]
    fn refuses_bad_parameters() {
        assert!(matches!(
            Arc::new(Point::ORIGIN, 0.0, 0.0, 1.0),
            Err(PathError::NotPositive { .. })
        ));
        assert!(matches!(
            FigureEight::new(Point::new(f64::NAN, 0.0), 1.0, 1.0),
            Err(PathError::NonFinite { .. })
        ));
        assert!(matches!(
            FigureEight::new(Point::ORIGIN, 150.0, -1.0),
            Err(PathError::NotPositive { value, .. }) if value == -1.0
        ));
    }
}
