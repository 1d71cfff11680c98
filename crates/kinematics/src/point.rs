//! Points and vectors in the table plane, in millimetres.

use core::ops::{Add, Mul, Sub};

use nalgebra::Vector2;

/// A point (or a vector) in the device frame: origin at the motor axis O, X to the right, Y
/// towards the patient. Millimetres.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Point {
    /// X coordinate, mm.
    pub x_mm: f64,
    /// Y coordinate, mm.
    pub y_mm: f64,
}

impl Point {
    /// The origin O, on the common axis of the two motors.
    pub const ORIGIN: Point = Point::new(0.0, 0.0);

    /// A point from its coordinates in millimetres.
    #[must_use]
    pub const fn new(x_mm: f64, y_mm: f64) -> Self {
        Self { x_mm, y_mm }
    }

    /// The unit vector at `angle_rad` from +X, counter-clockwise.
    #[must_use]
    pub fn from_angle(angle_rad: f64) -> Self {
        Self::new(crate::math::cos(angle_rad), crate::math::sin(angle_rad))
    }

    /// Euclidean length of the vector from O to this point, mm.
    ///
    /// A plain square root rather than `hypot`: table coordinates never come near the range
    /// where squaring overflows, and an input that does gives infinity, which every reach check
    /// refuses.
    #[must_use]
    pub fn norm(self) -> f64 {
        crate::math::sqrt(self.x_mm * self.x_mm + self.y_mm * self.y_mm)
    }

    /// The dot product with `other` (mm^2 for two points; a force dotted with a velocity is a
    /// power in N mm/s).
    #[must_use]
    pub fn dot(self, other: Point) -> f64 {
        self.x_mm * other.x_mm + self.y_mm * other.y_mm
    }

    /// Distance to `other`, mm.
    #[must_use]
    pub fn distance(self, other: Point) -> f64 {
        (self - other).norm()
    }

    /// Angle of the vector from +X, counter-clockwise, in (-pi, pi].
    #[must_use]
    pub fn angle_rad(self) -> f64 {
        crate::math::atan2(self.y_mm, self.x_mm)
    }

    /// The vector turned by -90 degrees (clockwise).
    #[must_use]
    pub const fn perp_cw(self) -> Self {
        Self::new(self.y_mm, -self.x_mm)
    }

    /// Whether both coordinates are finite.
    #[must_use]
    pub fn is_finite(self) -> bool {
        self.x_mm.is_finite() && self.y_mm.is_finite()
    }
}

impl Add for Point {
    type Output = Point;
    fn add(self, rhs: Point) -> Point {
        Point::new(self.x_mm + rhs.x_mm, self.y_mm + rhs.y_mm)
    }
}

impl Sub for Point {
    type Output = Point;
    fn sub(self, rhs: Point) -> Point {
        Point::new(self.x_mm - rhs.x_mm, self.y_mm - rhs.y_mm)
    }
}

impl Mul<f64> for Point {
    type Output = Point;
    fn mul(self, k: f64) -> Point {
        Point::new(self.x_mm * k, self.y_mm * k)
    }
}

/// The coordinates as a column vector `(x, y)`, mm, for products with nalgebra matrices.
impl From<Point> for Vector2<f64> {
    fn from(p: Point) -> Self {
        Vector2::new(p.x_mm, p.y_mm)
    }
}

/// A column vector `(x, y)` read as millimetres in the device frame.
impl From<Vector2<f64>> for Point {
    fn from(v: Vector2<f64>) -> Self {
        Point::new(v.x, v.y)
    }
}
