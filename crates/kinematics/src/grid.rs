//! Workspace maps: every point of a regular grid with its reachability and transmission index,
//! produced one at a time so that no storage is needed.

use crate::error::{GridError, Unreachable};
use crate::geometry::Geometry;
use crate::joints::JointAngles;
use crate::point::Point;

/// An axis-aligned rectangle of the table, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Left edge, mm.
    pub x_min_mm: f64,
    /// Right edge, mm.
    pub x_max_mm: f64,
    /// Near edge (towards the motors), mm.
    pub y_min_mm: f64,
    /// Far edge (towards the patient), mm.
    pub y_max_mm: f64,
}

/// What the grid says about one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSample {
    /// The grid point.
    pub f: Point,
    /// The motor angles and transmission index there, or why the point is out of reach.
    pub reach: Result<Reachable, Unreachable>,
}

/// A reachable grid point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reachable {
    /// Motor angles that reach it.
    pub angles: JointAngles,
    /// Transmission index there.
    pub ti: f64,
}

/// The grid points of a [`Window`] at a fixed step, row by row from (x_min, y_min), x fastest.
/// Coordinates are computed from integer indices (x_min + i step), so no rounding accumulates
/// along a row.
#[derive(Debug, Clone)]
pub struct WorkspaceGrid<'g> {
    geometry: &'g Geometry,
    window: Window,
    step_mm: f64,
    columns: usize,
    next: usize,
    end: usize,
    /// Row and column of `next`, kept alongside it to spare a division per point.
    row: usize,
    column: usize,
}

/// Points whose coordinate lands within this fraction of a step of the window's far edge are
/// kept, so that 0..=720 at 1 mm has 721 columns despite floating-point division.
const EDGE_SLACK: f64 = 1e-9;

impl<'g> WorkspaceGrid<'g> {
    /// A grid over `window` with spacing `step_mm` in both directions.
    ///
    /// # Errors
    /// A step that is not a positive finite number, a window whose bounds are not finite and in
    /// order, or more points than `usize` counts.
    pub fn new(geometry: &'g Geometry, window: Window, step_mm: f64) -> Result<Self, GridError> {
        if !(step_mm.is_finite() && step_mm > 0.0) {
            return Err(GridError::BadStep { step_mm });
        }
        let span = |lo: f64, hi: f64| -> Result<usize, GridError> {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(GridError::BadWindow);
            }
            let n = crate::math::floor((hi - lo) / step_mm + EDGE_SLACK) + 1.0;
            if n > (usize::MAX as f64) / 2.0 {
                return Err(GridError::TooManyPoints);
            }
            Ok(n as usize)
        };
        let columns = span(window.x_min_mm, window.x_max_mm)?;
        let rows = span(window.y_min_mm, window.y_max_mm)?;
        let end = columns.checked_mul(rows).ok_or(GridError::TooManyPoints)?;
        Ok(Self {
            geometry,
            window,
            step_mm,
            columns,
            next: 0,
            end,
            row: 0,
            column: 0,
        })
    }

    /// Points per row.
    #[must_use]
    pub const fn columns(&self) -> usize {
        self.columns
    }

    /// The grid spacing, mm.
    #[must_use]
    pub const fn step_mm(&self) -> f64 {
        self.step_mm
    }

    // Inlined across crates: a caller folding its own samples (`from_samples`) then runs at
    // the speed of `from_grid`.
    #[inline]
    fn sample(&self) -> GridSample {
        let f = Point::new(
            self.window.x_min_mm + self.column as f64 * self.step_mm,
            self.window.y_min_mm + self.row as f64 * self.step_mm,
        );
        let reach = self
            .geometry
            .inverse_with_ti(f)
            .map(|(angles, ti)| Reachable { angles, ti });
        GridSample { f, reach }
    }
}

impl Iterator for WorkspaceGrid<'_> {
    type Item = GridSample;

    #[inline]
    fn next(&mut self) -> Option<GridSample> {
        (self.next < self.end).then(|| {
            let sample = self.sample();
            self.next += 1;
            self.column += 1;
            if self.column == self.columns {
                self.column = 0;
                self.row += 1;
            }
            sample
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.end - self.next;
        (left, Some(left))
    }
}

impl ExactSizeIterator for WorkspaceGrid<'_> {}

/// Figures of a workspace map: how much of the grid is reachable and how well force is
/// transmitted there. Built by folding a grid, so it needs no storage either.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceStats {
    /// Grid spacing, mm.
    pub step_mm: f64,
    /// Reachable grid points.
    pub points: usize,
    /// Grid points looked at, reachable or not.
    pub grid_points: usize,
    /// Lowest transmission index over the reachable points (NaN if none).
    pub ti_min: f64,
    /// Mean transmission index over the reachable points (NaN if none).
    pub ti_mean: f64,
    /// Fraction of the reachable points with TI >= 0.8 (NaN if none).
    pub ti_ge_0_8_fraction: f64,
    /// Bounding box of the reachable points (all NaN if none).
    pub bounds: Window,
}

impl WorkspaceStats {
    /// Walks `grid` once and summarises it.
    #[must_use]
    pub fn from_grid(grid: WorkspaceGrid<'_>) -> Self {
        Self::from_samples(grid.step_mm(), grid)
    }

    /// Summarises the samples of a grid of spacing `step_mm` as they go by, so that a caller
    /// keeping each sample (a map's layers) walks the grid only once.
    #[must_use]
    pub fn from_samples(step_mm: f64, samples: impl IntoIterator<Item = GridSample>) -> Self {
        let mut stats = Self {
            step_mm,
            points: 0,
            grid_points: 0,
            ti_min: f64::INFINITY,
            ti_mean: 0.0,
            ti_ge_0_8_fraction: 0.0,
            bounds: Window {
                x_min_mm: f64::INFINITY,
                x_max_mm: f64::NEG_INFINITY,
                y_min_mm: f64::INFINITY,
                y_max_mm: f64::NEG_INFINITY,
            },
        };
        let (mut ti_sum, mut good) = (0.0, 0usize);
        for sample in samples {
            stats.grid_points += 1;
            let Ok(reach) = sample.reach else { continue };
            stats.points += 1;
            ti_sum += reach.ti;
            good += usize::from(reach.ti >= 0.8);
            stats.ti_min = libm::fmin(stats.ti_min, reach.ti);
            let b = &mut stats.bounds;
            b.x_min_mm = libm::fmin(b.x_min_mm, sample.f.x_mm);
            b.x_max_mm = libm::fmax(b.x_max_mm, sample.f.x_mm);
            b.y_min_mm = libm::fmin(b.y_min_mm, sample.f.y_mm);
            b.y_max_mm = libm::fmax(b.y_max_mm, sample.f.y_mm);
        }
        if stats.points == 0 {
            let nan = f64::NAN;
            stats.ti_min = nan;
            stats.ti_mean = nan;
            stats.ti_ge_0_8_fraction = nan;
            stats.bounds = Window {
                x_min_mm: nan,
                x_max_mm: nan,
                y_min_mm: nan,
                y_max_mm: nan,
            };
        } else {
            stats.ti_mean = ti_sum / stats.points as f64;
            stats.ti_ge_0_8_fraction = good as f64 / stats.points as f64;
        }
        stats
    }

    /// Reachable area, mm^2: each reachable point stands for one step x step cell.
    #[must_use]
    pub fn area_mm2(&self) -> f64 {
        self.points as f64 * self.step_mm * self.step_mm
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_points_including_both_edges() {
        let g = Geometry::prototype();
        let w = Window {
            x_min_mm: -1.0,
            x_max_mm: 1.0,
            y_min_mm: 400.0,
            y_max_mm: 400.3,
        };
        let grid = WorkspaceGrid::new(&g, w, 0.1).unwrap();
        assert_eq!(grid.columns(), 21);
        assert_eq!(grid.len(), 21 * 4);
        let last = grid.last().unwrap();
        assert!((last.f.x_mm - 1.0).abs() < 1e-12 && (last.f.y_mm - 400.3).abs() < 1e-12);
    }

    #[test]
    fn refuses_bad_steps_and_windows() {
        let g = Geometry::prototype();
        let w = g.reach_window();
        for step in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                WorkspaceGrid::new(&g, w, step),
                Err(GridError::BadStep { .. })
            ));
        }
        let flipped = Window {
            x_min_mm: 1.0,
            x_max_mm: 0.0,
            ..w
        };
        assert_eq!(
            WorkspaceGrid::new(&g, flipped, 1.0).unwrap_err(),
            GridError::BadWindow
        );
        assert_eq!(
            WorkspaceGrid::new(&g, w, 1e-300).unwrap_err(),
            GridError::TooManyPoints
        );
    }

    #[test]
    fn an_unreachable_window_has_no_figures() {
        let g = Geometry::prototype();
        let far = Window {
            x_min_mm: 2000.0,
            x_max_mm: 2010.0,
            y_min_mm: 0.0,
            y_max_mm: 10.0,
        };
        let stats = WorkspaceStats::from_grid(WorkspaceGrid::new(&g, far, 5.0).unwrap());
        assert_eq!((stats.points, stats.grid_points), (0, 9));
        assert!(stats.ti_min.is_nan() && stats.bounds.x_min_mm.is_nan());
        assert_eq!(stats.area_mm2(), 0.0);
    }
}
