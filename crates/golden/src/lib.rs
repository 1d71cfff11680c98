//! Golden snapshots of the project's seeded runs, for its tests: one comparison rule and one
//! way to write a snapshot anew.
//!
//! A seeded run on the simulated device repeats to the bit on one platform, so its summary is
//! compared with a committed JSON snapshot to a tight [`Tolerance`]: a change that moves the
//! figures at all fails, even one every targeted test still accepts. The tolerance absorbs
//! only what another `libm` or compiler could change. A deliberate change of behaviour means a
//! new snapshot, written by the same test run with `NURSE_UPDATE_GOLDEN=1`, and a commit that
//! says why the figures moved.
//!
//! ```
//! use nurse_golden::{Tolerance, mismatches};
//! use serde_json::json;
//!
//! let snapshot = json!({"rms_error_mm": 0.2, "samples": 400});
//! let now = json!({"rms_error_mm": 0.2000001, "samples": 400});
//! assert!(mismatches(&snapshot, &now, Tolerance::SNAPSHOT).is_empty());
//! let moved = json!({"rms_error_mm": 0.21, "samples": 401});
//! assert_eq!(mismatches(&snapshot, &moved, Tolerance::SNAPSHOT).len(), 2);
//! ```

#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

use serde_json::Value;

/// The environment variable that makes [`Snapshot::check`] write the snapshot instead.
pub const UPDATE_VAR: &str = "NURSE_UPDATE_GOLDEN";

/// How close a real figure must stay to its snapshot. Integers are always compared exactly,
/// and a NaN on either side is a mismatch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Allowed difference, relative to the snapshot's magnitude.
    pub relative: f64,
    /// Below this magnitude a figure is compared absolutely, to `relative * absolute_floor`
    /// (a figure near zero has no meaningful relative error).
    pub absolute_floor: f64,
}

impl Tolerance {
    /// The rule of every golden snapshot: 1e-6 relative, absolute below 1e-3.
    pub const SNAPSHOT: Self = Self {
        relative: 1e-6,
        absolute_floor: 1e-3,
    };

    /// The largest difference allowed from `expected`.
    #[must_use]
    pub fn allowed(&self, expected: f64) -> f64 {
        self.relative * expected.abs().max(self.absolute_floor)
    }
}

/// Where `actual` differs from `expected`, one line per difference naming its JSON path
/// (`joints[1].rms_error_counts`). Objects must have the same keys; arrays the same length.
#[must_use]
pub fn mismatches(expected: &Value, actual: &Value, tolerance: Tolerance) -> Vec<String> {
    let mut found = Vec::new();
    compare("", expected, actual, tolerance, &mut found);
    found
}

fn compare(key: &str, expected: &Value, actual: &Value, tol: Tolerance, found: &mut Vec<String>) {
    let at = |k: &str| {
        if key.is_empty() {
            k.to_owned()
        } else {
            format!("{key}.{k}")
        }
    };
    match (expected, actual) {
        (Value::Object(e), Value::Object(a)) => {
            for (k, e) in e {
                match a.get(k) {
                    Some(a) => compare(&at(k), e, a, tol, found),
                    None => found.push(format!("{}: in the snapshot, no longer produced", at(k))),
                }
            }
            for k in a.keys().filter(|k| !e.contains_key(*k)) {
                found.push(format!("{}: produced, missing from the snapshot", at(k)));
            }
        }
        (Value::Array(e), Value::Array(a)) if e.len() == a.len() => {
            for (i, (e, a)) in e.iter().zip(a).enumerate() {
                compare(&format!("{key}[{i}]"), e, a, tol, found);
            }
        }
        (Value::Number(e), Value::Number(a)) if e.is_f64() || a.is_f64() => {
            let (e, a) = (
                e.as_f64().unwrap_or(f64::NAN),
                a.as_f64().unwrap_or(f64::NAN),
            );
            let allowed = tol.allowed(e);
            // A NaN on either side is never within.
            let within = (e - a).abs() <= allowed;
            if !within {
                found.push(format!(
                    "{key}: snapshot {e}, now {a} (allowed +/- {allowed:.3e})"
                ));
            }
        }
        (e, a) if e != a => found.push(format!("{key}: snapshot {e}, now {a}")),
        _ => {}
    }
}

/// One committed snapshot file.
#[derive(Debug, Clone)]
pub struct Snapshot {
    path: PathBuf,
}

impl Snapshot {
    /// The snapshot at `path` (usually under the crate's `tests/golden/`).
    #[must_use]
    pub fn at(path: impl Into<PathBuf>) -> Self {
        Self { path: path.into() }
    }

    /// Its file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Compares `now` with the snapshot to [`Tolerance::SNAPSHOT`]; with [`UPDATE_VAR`] set,
    /// writes `now` as the snapshot instead.
    ///
    /// # Panics
    /// On any mismatch, listing them all; when the snapshot cannot be read or written.
    pub fn check(&self, now: &Value) {
        let path = self.path.display();
        if std::env::var_os(UPDATE_VAR).is_some() {
            if let Some(parent) = self.path.parent() {
                std::fs::create_dir_all(parent).expect("the snapshot's folder");
            }
            let text = serde_json::to_string_pretty(now).expect("JSON") + "\n";
            std::fs::write(&self.path, text).unwrap_or_else(|e| panic!("writing {path}: {e}"));
            eprintln!("wrote {path}");
            return;
        }
        let text = std::fs::read_to_string(&self.path).unwrap_or_else(|e| {
            panic!("cannot read the snapshot {path} ({e}); make it with {UPDATE_VAR}=1")
        });
        let snapshot: Value =
            serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path} is not JSON: {e}"));
        let found = mismatches(&snapshot, now, Tolerance::SNAPSHOT);
        assert!(
            found.is_empty(),
            "the run no longer matches {path}:\n  {}\nIf the change is intended, write it anew \
             with {UPDATE_VAR}=1 and say in the commit why the figures moved.",
            found.join("\n  ")
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_real_figure_may_move_by_the_relative_tolerance_only() {
        let t = Tolerance::SNAPSHOT;
        let e = json!({"x": 100.0});
        assert!(mismatches(&e, &json!({"x": 100.00009}), t).is_empty());
        assert_eq!(mismatches(&e, &json!({"x": 100.00011}), t).len(), 1);
    }

    #[test]
    fn near_zero_the_floor_makes_it_absolute() {
        let t = Tolerance::SNAPSHOT;
        let e = json!([0.0]);
        assert!(mismatches(&e, &json!([9e-10]), t).is_empty());
        assert_eq!(
            mismatches(&e, &json!([1.1e-9]), t),
            ["[0]: snapshot 0, now 0.0000000011 (allowed +/- 1.000e-9)"]
        );
    }

    #[test]
    fn integers_strings_and_shapes_are_exact() {
        let t = Tolerance::SNAPSHOT;
        let e = json!({"n": 400, "stopped": "completed", "joints": [1, 2]});
        let a = json!({"n": 401, "stopped": "tripped", "joints": [1, 2, 3], "new": 1});
        let found = mismatches(&e, &a, t);
        assert_eq!(found.len(), 4, "{found:?}");
        assert!(found.iter().any(|m| m.starts_with("new: produced")));
        assert!(
            mismatches(&e, &json!({"n": 400, "stopped": "completed"}), t)
                .iter()
                .any(|m| m.starts_with("joints: in the snapshot"))
        );
    }

    #[test]
    fn nan_never_matches() {
        // serde_json writes a NaN as null: a figure that became NaN is a mismatch.
        let e = json!({"rms": 1.0});
        assert_eq!(
            mismatches(&e, &json!({"rms": f64::NAN}), Tolerance::SNAPSHOT).len(),
            1
        );
    }
}
