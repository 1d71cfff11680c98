//! The linkage's dimensions and joint limits, validated once so that every later computation
//! can rely on them.

use core::f64::consts::PI;

use crate::error::{GeometryError, Link};
use crate::point::Point;

/// Which side of the line A -> E the pantograph's B joint lies on (and with it C, which is on
/// the same side, four times as far out).
///
/// Given A and E, the isosceles triangle A-B-E has two mirror-image solutions; both carry F to
/// the same place, so the choice only matters for drawing, for the simulator's initial pose and
/// for collision checks. The papers' figures do not settle it; [`Side::Right`] is this
/// project's default.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Side {
    /// B to the right of A -> E (clockwise from it).
    #[default]
    Right,
    /// B to the left of A -> E (counter-clockwise from it).
    Left,
}

/// Link lengths and limits as a user writes them down (for example in a configuration file).
/// Turn it into a [`Geometry`] with [`Geometry::new`], which checks that it can close.
///
/// The defaults are the prototype's (`docs/device.md`): a rhombic five-bar with 180 mm links and a
/// 4x pantograph pivoted at A = (0, 180) mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometryParams {
    /// H = L1 = L2 = L3 = L4: the four links of the rhombic five-bar, mm.
    pub h_mm: f64,
    /// L5: the frame link from O to the pantograph pivot A = (0, L5), mm.
    pub l5_mm: f64,
    /// L6 = AC: the pantograph link through A, mm.
    pub l6_mm: f64,
    /// AB: where B sits on L6, measured from A, mm.
    pub ab_mm: f64,
    /// L7 = ED, mm. Equal to BC = AC - AB in a pantograph.
    pub l7_mm: f64,
    /// L8 = BE (and CD), mm.
    pub l8_mm: f64,
    /// L9 = CF, mm. CF / CD must equal AC / AB.
    pub l9_mm: f64,
    /// Lowest allowed motor angle (both motors), rad.
    pub joint_min_rad: f64,
    /// Highest allowed motor angle (both motors), rad.
    pub joint_max_rad: f64,
    /// Side of B and C, see [`Side`].
    pub pantograph_side: Side,
}

impl GeometryParams {
    /// The prototype described in the NURSE design paper.
    pub const PROTOTYPE: GeometryParams = GeometryParams {
        h_mm: 180.0,
        l5_mm: 180.0,
        l6_mm: 360.0,
        ab_mm: 90.0,
        l7_mm: 270.0,
        l8_mm: 90.0,
        l9_mm: 360.0,
        joint_min_rad: 0.0,
        joint_max_rad: PI,
        pantograph_side: Side::Right,
    };
}

impl Default for GeometryParams {
    fn default() -> Self {
        Self::PROTOTYPE
    }
}

/// Relative tolerance for the pantograph's equalities (ED = AC - AB, CF/CD = AC/AB): lengths
/// typed in millimetres with a few decimals must pass, a wrong linkage must not.
const RATIO_TOLERANCE: f64 = 1e-9;

/// A validated linkage: every length positive and finite, a true pantograph, joint limits in
/// order, and a non-empty reach. Construct with [`Geometry::new`] or take
/// [`Geometry::prototype`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    params: GeometryParams,
    /// Pantograph amplification k = AC / AB = CF / CD.
    k: f64,
}

impl Default for Geometry {
    fn default() -> Self {
        Self::prototype()
    }
}

impl Geometry {
    /// The prototype's geometry ([`GeometryParams::PROTOTYPE`]).
    #[must_use]
    pub const fn prototype() -> Self {
        let p = GeometryParams::PROTOTYPE;
        Self {
            params: p,
            k: p.l6_mm / p.ab_mm,
        }
    }

    /// Checks `params` and returns the geometry, or the first reason it cannot be built.
    ///
    /// # Errors
    /// A length that is not a positive finite number, B not between A and C, a linkage that is
    /// not a pantograph, joint limits out of order, or a pantograph that cannot reach the
    /// five-bar's workspace.
    pub fn new(params: GeometryParams) -> Result<Self, GeometryError> {
        let lengths = [
            (Link::H, params.h_mm),
            (Link::L5, params.l5_mm),
            (Link::L6, params.l6_mm),
            (Link::Ab, params.ab_mm),
            (Link::L7, params.l7_mm),
            (Link::L8, params.l8_mm),
            (Link::L9, params.l9_mm),
        ];
        for (link, value_mm) in lengths {
            if !(value_mm.is_finite() && value_mm > 0.0) {
                return Err(GeometryError::BadLength { link, value_mm });
            }
        }
        if params.ab_mm >= params.l6_mm {
            return Err(GeometryError::PivotOutsideLink {
                ab_mm: params.ab_mm,
                ac_mm: params.l6_mm,
            });
        }
        let bc_mm = params.l6_mm - params.ab_mm;
        if !nearly_equal(params.l7_mm, bc_mm) {
            return Err(GeometryError::NotParallelogram {
                ed_mm: params.l7_mm,
                bc_mm,
            });
        }
        let k = params.l6_mm / params.ab_mm;
        if !nearly_equal(params.l9_mm / params.l8_mm, k) {
            return Err(GeometryError::RatioMismatch {
                ac_over_ab: k,
                cf_over_cd: params.l9_mm / params.l8_mm,
            });
        }
        let (lo, hi) = (params.joint_min_rad, params.joint_max_rad);
        if !(lo.is_finite() && hi.is_finite() && lo < hi && hi - lo <= 2.0 * PI) {
            return Err(GeometryError::JointLimits {
                min_rad: lo,
                max_rad: hi,
            });
        }
        // E must lie both within 2H of O (five-bar) and within AB + BE of A (pantograph).
        let gap_mm = params.l5_mm - (params.ab_mm + params.l8_mm) - 2.0 * params.h_mm;
        if gap_mm >= 0.0 {
            return Err(GeometryError::CannotClose { gap_mm });
        }
        Ok(Self { params, k })
    }

    /// The lengths and limits this geometry was built from.
    #[must_use]
    pub const fn params(&self) -> &GeometryParams {
        &self.params
    }

    /// H, the length of each of the five-bar's four links, mm.
    #[must_use]
    pub const fn h_mm(&self) -> f64 {
        self.params.h_mm
    }

    /// The pantograph's fixed pivot A = (0, L5).
    #[must_use]
    pub const fn pivot_a(&self) -> Point {
        Point::new(0.0, self.params.l5_mm)
    }

    /// Pantograph amplification k: F = A + k (E - A).
    #[must_use]
    pub const fn amplification(&self) -> f64 {
        self.k
    }

    /// Longest reach of the pantograph's tracing point, |E - A| <= AB + BE, mm.
    #[must_use]
    pub const fn pantograph_reach_mm(&self) -> f64 {
        self.params.ab_mm + self.params.l8_mm
    }

    /// The five-bar's longest reach, |E| <= 2H (the stretched, singular pose), mm.
    #[must_use]
    pub const fn five_bar_reach_mm(&self) -> f64 {
        2.0 * self.params.h_mm
    }

    /// E for a given end-effector point F (the pantograph scaled back by 1/k about A).
    #[must_use]
    pub fn e_from_f(&self, f: Point) -> Point {
        let a = self.pivot_a();
        a + (f - a) * (1.0 / self.k)
    }

    /// F for a given five-bar tracing point E.
    #[must_use]
    pub fn f_from_e(&self, e: Point) -> Point {
        let a = self.pivot_a();
        a + (e - a) * self.k
    }

    /// The smallest axis-aligned window that holds every point F could reach if only the
    /// pantograph limited it: the disc of radius k (AB + BE) about A. A good default window for
    /// workspace maps.
    #[must_use]
    pub fn reach_window(&self) -> crate::grid::Window {
        let a = self.pivot_a();
        let r = self.k * self.pantograph_reach_mm();
        crate::grid::Window {
            x_min_mm: a.x_mm - r,
            x_max_mm: a.x_mm + r,
            y_min_mm: a.y_mm - r,
            y_max_mm: a.y_mm + r,
        }
    }
}

fn nearly_equal(a: f64, b: f64) -> bool {
    libm::fabs(a - b) <= RATIO_TOLERANCE * libm::fmax(libm::fabs(a), libm::fabs(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prototype_is_valid_and_amplifies_four_times() {
        let g = Geometry::new(GeometryParams::PROTOTYPE).unwrap();
        assert_eq!(g, Geometry::prototype());
        assert_eq!(g.amplification(), 4.0);
        assert_eq!(g.pivot_a(), Point::new(0.0, 180.0));
        assert_eq!(g.pantograph_reach_mm(), 180.0);
    }

    #[test]
    fn refuses_each_kind_of_bad_geometry() {
        let p = GeometryParams::PROTOTYPE;
        let bad = |params| Geometry::new(params).unwrap_err();
        assert!(matches!(
            bad(GeometryParams { l8_mm: -1.0, ..p }),
            GeometryError::BadLength { link: Link::L8, .. }
        ));
        assert!(matches!(
            bad(GeometryParams {
                h_mm: f64::NAN,
                ..p
            }),
            GeometryError::BadLength { link: Link::H, .. }
        ));
        assert!(matches!(
            bad(GeometryParams { ab_mm: 400.0, ..p }),
            GeometryError::PivotOutsideLink { .. }
        ));
        assert!(matches!(
            bad(GeometryParams { l7_mm: 271.0, ..p }),
            GeometryError::NotParallelogram { .. }
        ));
        assert!(matches!(
            bad(GeometryParams { l9_mm: 350.0, ..p }),
            GeometryError::RatioMismatch { .. }
        ));
        assert!(matches!(
            bad(GeometryParams {
                joint_min_rad: 1.0,
                joint_max_rad: 0.5,
                ..p
            }),
            GeometryError::JointLimits { .. }
        ));
        assert!(matches!(
            bad(GeometryParams { l5_mm: 600.0, ..p }),
            GeometryError::CannotClose { .. }
        ));
    }

    #[test]
    fn pantograph_maps_e_and_f_both_ways() {
        let g = Geometry::prototype();
        let f = Point::new(-496.0, 700.0);
        let e = g.e_from_f(f);
        assert!((e.x_mm + 124.0).abs() < 1e-12 && (e.y_mm - 310.0).abs() < 1e-12);
        assert!(g.f_from_e(e).distance(f) < 1e-12);
    }
}
