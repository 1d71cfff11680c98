//! The assist law's parameters, with the reason for each default (`docs/assist.md` derives
//! them).

use core::fmt;

/// The assist law's parameters. Forces in N, lengths in mm, times in s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssistParams {
    /// The host's cycle, s: the law is stepped once per cycle and its set-point streamed.
    pub cycle_s: f64,
    /// Virtual mass of the arm the patient moves, kg: with the damping, what keeps the loop
    /// through the bus stable against a stiff arm (the margin in `docs/assist.md`).
    pub virtual_mass_kg: f64,
    /// Virtual damping, N s/mm: the drag the patient feels at speed, and the loop's damping.
    pub virtual_damping_n_s_per_mm: f64,
    /// The largest force the robot may put on the patient, N (`[limits] assist_force_n`).
    pub assist_force_n: f64,
    /// How far behind the target, in seconds of the prescribed pace, help starts.
    pub help_from_s: f64,
    /// How far behind the target help reaches the level's share of `assist_force_n`, s.
    pub help_full_s: f64,
    /// How far ahead of the patient the target may run, s of pace: then it waits for them.
    pub target_lead_s: f64,
    /// Half-width of the channel in which the patient moves freely, mm.
    pub channel_free_mm: f64,
    /// Distance from the path at which the patient has left the channel, mm: the repetition
    /// stops.
    pub channel_edge_mm: f64,
    /// Stiffness of the channel's walls, N/mm, beyond `channel_free_mm`.
    pub wall_stiffness_n_per_mm: f64,
    /// Damping across the path inside the walls, N s/mm.
    pub wall_damping_n_s_per_mm: f64,
    /// Speed along the path at which resistance reaches its level, mm/s.
    pub resist_speed_mm_s: f64,
    /// Largest speed of the set-point, mm/s.
    pub max_speed_mm_s: f64,
    /// Largest acceleration of the set-point, mm/s^2.
    pub max_accel_mm_s2: f64,
    /// Deceleration of the set-point in a smooth stop, mm/s^2.
    pub stop_decel_mm_s2: f64,
    /// A spasm-like pull: the patient's force rising faster than this, N/s ...
    pub spasm_rate_n_per_s: f64,
    /// ... above this force, N ...
    pub spasm_force_n: f64,
    /// ... measured over this many cycles (a rise faster than `spasm_rate_n_per_s` on
    /// average over them).
    pub spasm_cycles: u32,
    /// The longest a repetition may take, in prescribed durations: then it has stalled.
    pub time_allowance: f64,
    /// No progress: while the help can grow no more (the level's whole share, or what it is
    /// once the target waits at the path's end), the measured arm must
    /// advance along the path by at least this much, mm, ...
    pub no_progress_mm: f64,
    /// ... within this long, s, else it is held or caught and the repetition stops (a patient
    /// slower than `no_progress_mm / no_progress_s` with all the help the level gives).
    pub no_progress_s: f64,
    /// How near the path's end F must come, once the virtual point has reached it, for the
    /// repetition to be complete, mm: the virtual arm coasts past the end (3 kg at 150 mm/s
    /// against 10 N s/m runs 45 mm), and the walls bring it back to about 10 mm.
    pub end_tolerance_mm: f64,
}

impl AssistParams {
    /// The prototype's defaults (`docs/assist.md`, "Parameters").
    pub const PROTOTYPE: Self = Self {
        cycle_s: 0.02,
        virtual_mass_kg: 3.0,
        virtual_damping_n_s_per_mm: 0.010,
        assist_force_n: 2.3,
        help_from_s: 0.3,
        help_full_s: 1.0,
        target_lead_s: 1.5,
        channel_free_mm: 10.0,
        channel_edge_mm: 30.0,
        wall_stiffness_n_per_mm: 0.12,
        wall_damping_n_s_per_mm: 0.010,
        resist_speed_mm_s: 50.0,
        max_speed_mm_s: 400.0,
        max_accel_mm_s2: 2000.0,
        stop_decel_mm_s2: 500.0,
        spasm_rate_n_per_s: 80.0,
        spasm_force_n: 6.0,
        spasm_cycles: 5,
        time_allowance: 2.0,
        no_progress_mm: 5.0,
        no_progress_s: 2.0,
        end_tolerance_mm: 15.0,
    };

    /// Checks that every value is usable.
    ///
    /// # Errors
    /// The first parameter out of range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = [
            ("cycle_s", self.cycle_s),
            ("virtual_mass_kg", self.virtual_mass_kg),
            ("assist_force_n", self.assist_force_n),
            ("help_full_s", self.help_full_s),
            ("target_lead_s", self.target_lead_s),
            ("channel_edge_mm", self.channel_edge_mm),
            ("resist_speed_mm_s", self.resist_speed_mm_s),
            ("max_speed_mm_s", self.max_speed_mm_s),
            ("max_accel_mm_s2", self.max_accel_mm_s2),
            ("stop_decel_mm_s2", self.stop_decel_mm_s2),
            ("spasm_rate_n_per_s", self.spasm_rate_n_per_s),
            ("spasm_force_n", self.spasm_force_n),
            ("time_allowance", self.time_allowance),
            ("no_progress_mm", self.no_progress_mm),
            ("no_progress_s", self.no_progress_s),
            ("end_tolerance_mm", self.end_tolerance_mm),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParamError {
                    name,
                    value,
                    why: "must be positive",
                });
            }
        }
        let non_negative = [
            (
                "virtual_damping_n_s_per_mm",
                self.virtual_damping_n_s_per_mm,
            ),
            ("help_from_s", self.help_from_s),
            ("channel_free_mm", self.channel_free_mm),
            ("wall_stiffness_n_per_mm", self.wall_stiffness_n_per_mm),
            ("wall_damping_n_s_per_mm", self.wall_damping_n_s_per_mm),
        ];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParamError {
                    name,
                    value,
                    why: "must be zero or positive",
                });
            }
        }
        if !(1..=super::law::FORCE_HISTORY as u32).contains(&self.spasm_cycles) {
            return Err(ParamError {
                name: "spasm_cycles",
                value: f64::from(self.spasm_cycles),
                why: "must be from 1 to 8",
            });
        }
        if self.help_from_s >= self.help_full_s {
            return Err(ParamError {
                name: "help_from_s",
                value: self.help_from_s,
                why: "must be below help_full_s",
            });
        }
        if self.channel_free_mm >= self.channel_edge_mm {
            return Err(ParamError {
                name: "channel_free_mm",
                value: self.channel_free_mm,
                why: "must be below channel_edge_mm",
            });
        }
        Ok(())
    }
}

impl Default for AssistParams {
    fn default() -> Self {
        Self::PROTOTYPE
    }
}

/// A parameter out of range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamError {
    /// Its name.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must be.
    pub why: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "assist parameter {} = {} {}",
            self.name, self.value, self.why
        )
    }
}

impl core::error::Error for ParamError {}
