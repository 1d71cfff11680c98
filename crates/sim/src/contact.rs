//! The ball wheels under E and F on the table, and the load they carry.

use crate::error::SimError;

/// Which law resists the wheels' motion on the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TableFriction {
    /// No resistance: the free linkage, for tests of the drive alone.
    None,
    /// Rolling resistance of the ball wheels: a force of `coefficient` x normal load against
    /// the motion, also the force needed to start rolling. The default: the wheels are
    /// balls that roll (`docs/device.md`).
    Rolling {
        /// Rolling-resistance coefficient, dimensionless.
        coefficient: f64,
    },
    /// The design paper's sliding stick-slip law (table 3), the worst case: balls that skid.
    StickSlip(StickSlip),
}

impl TableFriction {
    /// Default rolling-resistance coefficient: 0.01. Ball transfer units on a hard, smooth
    /// table are quoted from about 0.005 to 0.02 (the spread is the surface and the load);
    /// 0.01 sits in the middle. It puts 0.37 N against the motion of F under the 37 N arm.
    pub const DEFAULT_ROLLING_COEFFICIENT: f64 = 0.01;

    /// Rolling resistance with the default coefficient.
    pub const ROLLING: TableFriction = TableFriction::Rolling {
        coefficient: Self::DEFAULT_ROLLING_COEFFICIENT,
    };

    /// The friction coefficient at sliding speed `speed_mm_s`.
    #[must_use]
    pub fn coefficient(&self, speed_mm_s: f64) -> f64 {
        match self {
            TableFriction::None => 0.0,
            TableFriction::Rolling { coefficient } => *coefficient,
            TableFriction::StickSlip(s) => s.coefficient(speed_mm_s),
        }
    }
}

impl Default for TableFriction {
    fn default() -> Self {
        Self::ROLLING
    }
}

/// The stick-slip law of the design paper's simulation (table 3): the static coefficient up
/// to the static velocity, the dynamic one from the dynamic velocity on, and a smooth cubic
/// step between them (the blend the paper's solver uses between its two thresholds).
///
/// At or below the static velocity the contact sticks: the solver holds it with any force up
/// to mu_s times the load, which is what the paper's stiction band approximates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StickSlip {
    /// Static coefficient mu_s (0.25).
    pub static_coefficient: f64,
    /// Dynamic coefficient mu_k (0.20).
    pub dynamic_coefficient: f64,
    /// Static velocity v_s, mm/s (0.10).
    pub static_velocity_mm_s: f64,
    /// Dynamic velocity v_k, mm/s (10.16).
    pub dynamic_velocity_mm_s: f64,
}

impl StickSlip {
    /// The design paper's values.
    pub const PAPER: StickSlip = StickSlip {
        static_coefficient: 0.25,
        dynamic_coefficient: 0.20,
        static_velocity_mm_s: 0.10,
        dynamic_velocity_mm_s: 10.16,
    };

    /// mu at sliding speed `speed_mm_s` (its magnitude is used).
    #[must_use]
    pub fn coefficient(&self, speed_mm_s: f64) -> f64 {
        let v = speed_mm_s.abs();
        let (vs, vk) = (self.static_velocity_mm_s, self.dynamic_velocity_mm_s);
        if v <= vs {
            self.static_coefficient
        } else if v >= vk {
            self.dynamic_coefficient
        } else {
            let x = (v - vs) / (vk - vs);
            let smooth = x * x * (3.0 - 2.0 * x);
            self.static_coefficient + (self.dynamic_coefficient - self.static_coefficient) * smooth
        }
    }
}

impl Default for StickSlip {
    fn default() -> Self {
        Self::PAPER
    }
}

/// The table contact: the friction law and the loads on the two wheels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactParams {
    /// The friction law.
    pub friction: TableFriction,
    /// Load on the wheel under F, N: the patient's arm, 37 N in the design paper.
    pub normal_load_f_n: f64,
    /// Load on the wheel under E, N. Default 9.5 N: half the weight of the moving links
    /// (1.94 kg, see `BarSection`), the other half taken by the bearings at O and A. An
    /// assumption of this project; the papers do not split the weight.
    pub normal_load_e_n: f64,
}

impl ContactParams {
    /// Rolling resistance with the 37 N arm load.
    pub const PROTOTYPE: ContactParams = ContactParams {
        friction: TableFriction::ROLLING,
        normal_load_f_n: 37.0,
        normal_load_e_n: 9.5,
    };

    /// No friction and no load (for the drive alone).
    pub const FRICTIONLESS: ContactParams = ContactParams {
        friction: TableFriction::None,
        normal_load_f_n: 0.0,
        normal_load_e_n: 0.0,
    };

    /// Checks loads and coefficients.
    ///
    /// # Errors
    /// The first value out of range.
    pub fn validate(&self) -> Result<(), SimError> {
        let mut values = vec![
            ("contact.normal_load_f_n", self.normal_load_f_n),
            ("contact.normal_load_e_n", self.normal_load_e_n),
        ];
        match self.friction {
            TableFriction::None => {}
            TableFriction::Rolling { coefficient } => {
                values.push(("contact.friction.coefficient", coefficient));
            }
            TableFriction::StickSlip(s) => {
                values.push(("contact.friction.static_coefficient", s.static_coefficient));
                values.push((
                    "contact.friction.dynamic_coefficient",
                    s.dynamic_coefficient,
                ));
                values.push((
                    "contact.friction.static_velocity_mm_s",
                    s.static_velocity_mm_s,
                ));
                if s.dynamic_velocity_mm_s <= s.static_velocity_mm_s {
                    return Err(SimError::BadParameter {
                        name: "contact.friction.dynamic_velocity_mm_s",
                        value: s.dynamic_velocity_mm_s,
                        why: "must exceed the static velocity",
                    });
                }
            }
        }
        for (name, value) in values {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimError::BadParameter {
                    name,
                    value,
                    why: "must be zero or positive and finite",
                });
            }
        }
        Ok(())
    }
}

impl Default for ContactParams {
    fn default() -> Self {
        Self::PROTOTYPE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stick_slip_law_matches_the_papers_table() {
        let s = StickSlip::PAPER;
        assert_eq!(s.coefficient(0.0), 0.25);
        assert_eq!(s.coefficient(-0.05), 0.25);
        assert_eq!(s.coefficient(0.10), 0.25);
        assert_eq!(s.coefficient(10.16), 0.20);
        assert_eq!(s.coefficient(500.0), 0.20);
        let mid = s.coefficient((0.10 + 10.16) / 2.0);
        assert!((mid - 0.225).abs() < 1e-12);
        // Monotonic between the thresholds.
        let mut last = 0.25;
        for i in 1..100 {
            let mu = s.coefficient(0.1 + f64::from(i) * 0.1);
            assert!(mu <= last + 1e-15);
            last = mu;
        }
    }

    #[test]
    fn rolling_is_the_default_and_validation_refuses_bad_values() {
        assert_eq!(ContactParams::default().friction, TableFriction::ROLLING);
        assert!(ContactParams::PROTOTYPE.validate().is_ok());
        let bad = ContactParams {
            normal_load_f_n: -1.0,
            ..ContactParams::PROTOTYPE
        };
        assert!(bad.validate().is_err());
    }
}
