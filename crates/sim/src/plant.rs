//! The physical NURSE: linkage, two drives, table contact and the patient's hand, stepped
//! together in fixed physics steps.

use std::time::Duration;

use nurse_kinematics::{Geometry, JointAngles, Point};

use crate::axis::Axis;
use crate::contact::ContactParams;
use crate::drive::{Drive, DriveParams, PwmCommand};
use crate::error::SimError;
use crate::linkage::{ClosureGap, Linkage, ProximalDrive, SolverParams, TablePoint};
use crate::patient::Patient;
use crate::structure::BarSection;

/// Everything that defines a plant.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantConfig {
    /// Link lengths (and the pantograph side used to assemble the initial pose).
    pub geometry: Geometry,
    /// The bar the links are made of.
    pub section: BarSection,
    /// The drives of M1 and M2.
    pub drives: [DriveParams; 2],
    /// Table contact and loads.
    pub contact: ContactParams,
    /// The patient's hand on F.
    pub patient: Patient,
    /// A device carried on F, kg (0 for none): a point mass at F in the linkage, so that it
    /// loads the motors as it is accelerated in the plane. Its weight is on the wheel under F,
    /// which [`ContactParams::normal_load_f_n`] must include. VARONE riding on NURSE is 0.858
    /// kg (`nurse_kinematics::varone::DEVICE_MASS_KG`).
    pub payload_at_f_kg: f64,
    /// Physics step. 1 ms by default; must be at most 1 ms.
    pub dt: Duration,
    /// Solver settings.
    pub solver: SolverParams,
    /// The seed the encoders' index phases are drawn from
    /// ([`crate::EncoderParams::index_phases`]): where on a motor turn each index pulse lies is
    /// a property of the physical robot, so one seed is one robot.
    pub encoder_index_seed: u64,
}

/// The index seed of the simulated prototype.
pub const PROTOTYPE_INDEX_SEED: u64 = 24;

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            geometry: Geometry::prototype(),
            section: BarSection::PROTOTYPE,
            drives: [DriveParams::PROTOTYPE; 2],
            contact: ContactParams::PROTOTYPE,
            patient: Patient::Absent,
            payload_at_f_kg: 0.0,
            dt: Duration::from_millis(1),
            solver: SolverParams::default(),
            encoder_index_seed: PROTOTYPE_INDEX_SEED,
        }
    }
}

/// The longest physics step accepted: the drive train's mechanical time constant is a few
/// milliseconds, and the explicit coupling of back-EMF and friction needs steps well below it.
pub const MAX_DT: Duration = Duration::from_millis(1);

/// `duration` in seconds as the physics has always taken it: whole nanoseconds times 1e-9.
///
/// Not `Duration::as_secs_f64`, which adds the whole seconds to the nanoseconds divided by
/// 1e9 and so differs in the last bit at many step times (9 ms, for one: 431 of the first
/// thousand); the patient's hand is a function of time, so that bit changes every later state,
/// and the golden runs are pinned to this rounding.
fn seconds(duration: Duration) -> f64 {
    duration.as_nanos() as f64 * 1e-9
}

/// Below this speed a wheel counts as resting on the table and sticks in every direction,
/// mm/s: the design paper's static friction velocity.
const STICK_SPEED_MM_S: f64 = 0.10;

/// One snapshot of what the plant's sensors and logs report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantReadout {
    /// Simulated time of the snapshot, since the plant was built.
    pub time: Duration,
    /// Measured proximal link angles (theta1 of L1, theta2 of L4), rad.
    pub angles: JointAngles,
    /// Proximal link rates, rad/s.
    pub rates_rad_s: [f64; 2],
    /// E from the physics, mm.
    pub e_mm: Point,
    /// F from the physics, mm.
    pub f_mm: Point,
    /// Velocity of F, mm/s.
    pub f_velocity_mm_s: Point,
    /// Drive torque at each gear output in the last step, N m.
    pub output_torque_nm: [f64; 2],
    /// Motor currents, A.
    pub current_a: [f64; 2],
    /// Encoder counts.
    pub counts: [i32; 2],
    /// Force of the patient's hand on F in the last step, N.
    pub patient_force_n: Point,
    /// Largest pivot gap.
    pub closure: ClosureGap,
}

/// The simulated device. Drive it like the two PIC-SERVO boards do: set each axis's PWM,
/// advance time, read encoder counts and current.
///
/// ```
/// use std::time::Duration;
///
/// use nurse_kinematics::JointAngles;
/// use nurse_sim::{Axis, Plant, PlantConfig, PwmCommand};
///
/// let q0 = JointAngles::from_degrees(120.0, 60.0);
/// let mut plant = Plant::new(PlantConfig::default(), q0)?;
/// plant.set_pwm(Axis::M1, PwmCommand { magnitude: 40, reverse: false });
/// plant.advance(Duration::from_millis(20));
/// assert!(plant.encoder_counts(Axis::M1) > 94_666); // 120 degrees is 94,666.7 counts
/// assert!(plant.current_adc(Axis::M1) > 0);
/// # Ok::<(), nurse_sim::SimError>(())
/// ```
pub struct Plant {
    linkage: Linkage,
    drives: [Drive; 2],
    contact: ContactParams,
    patient: Patient,
    patient_force_n: Point,
    dt: Duration,
    dt_s: f64,
    /// Where each motor's index pulse lies, counts after the shaft's zero (M1, M2).
    index_phase_counts: [u32; 2],
    /// The moment the state is at: the end of the last physics step, since the plant was built.
    /// On the simulated device this is the bus's clock, run up to its last servo tick.
    now: Duration,
}

impl Plant {
    /// A plant at rest in the pose of motor angles `q0`, amplifiers enabled, PWM 0, encoder
    /// count 0 at angle 0 of each output (the mapping of `nurse_kinematics::Encoder::PROTOTYPE`,
    /// as after homing; [`Plant::reset_encoder`] moves it).
    ///
    /// # Errors
    /// A pose that cannot be assembled, or a parameter out of range.
    pub fn new(config: PlantConfig, q0: JointAngles) -> Result<Self, SimError> {
        for d in &config.drives {
            d.validate()?;
        }
        config.contact.validate()?;
        if config.dt.is_zero() || config.dt > MAX_DT {
            return Err(SimError::BadParameter {
                name: "dt",
                value: config.dt.as_secs_f64(),
                why: "must be positive and at most 1 ms",
            });
        }
        if !(config.payload_at_f_kg.is_finite() && config.payload_at_f_kg >= 0.0) {
            return Err(SimError::BadParameter {
                name: "payload_at_f_kg",
                value: config.payload_at_f_kg,
                why: "must be a non-negative mass",
            });
        }
        if config.solver.iterations == 0 {
            return Err(SimError::BadParameter {
                name: "solver.iterations",
                value: 0.0,
                why: "must be at least 1",
            });
        }
        let proximal = config.drives.map(|d| {
            let reflected_inertia_kg_m2 = d.reflected_inertia_kg_m2();
            if d.gearhead.backlash_rad > 0.0 {
                ProximalDrive::Backlash {
                    reflected_inertia_kg_m2,
                    backlash_rad: d.gearhead.backlash_rad,
                }
            } else {
                ProximalDrive::Rigid {
                    reflected_inertia_kg_m2,
                }
            }
        });
        let dt_s = seconds(config.dt);
        let linkage = Linkage::new(
            &config.geometry,
            &config.section,
            q0,
            proximal,
            config.payload_at_f_kg,
            dt_s,
            config.solver,
        )?;
        let index_phase_counts = [0, 1].map(|axis| {
            config.drives[axis]
                .encoder
                .index_phases::<2>(config.encoder_index_seed)[axis]
        });
        Ok(Self {
            linkage,
            index_phase_counts,
            drives: config.drives.map(|d| Drive::new(d, 0.0)),
            contact: config.contact,
            patient: config.patient,
            patient_force_n: Point::ORIGIN,
            dt: config.dt,
            dt_s,
            now: Duration::ZERO,
        })
    }

    /// Sets the PWM output of `axis` as a PIC-SERVO gives it; it holds until changed.
    pub fn set_pwm(&mut self, axis: Axis, pwm: PwmCommand) {
        self.drives[axis.index()].set_duty(pwm.duty());
    }

    /// Sets a signed duty in [-1, 1] for `axis` (positive: counts increase).
    ///
    /// # Errors
    /// [`SimError::BadDuty`] for a value outside [-1, 1] or not finite; the duty is unchanged.
    pub fn set_duty(&mut self, axis: Axis, duty: f64) -> Result<(), SimError> {
        if !(-1.0..=1.0).contains(&duty) {
            return Err(SimError::BadDuty { axis, duty });
        }
        self.drives[axis.index()].set_duty(duty);
        Ok(())
    }

    /// The signed duty in force on `axis`.
    #[must_use]
    pub fn duty(&self, axis: Axis) -> f64 {
        self.drives[axis.index()].duty()
    }

    /// Enables or disables the amplifier of `axis`. Disabled, the winding is open and the
    /// motor is free (learning mode); enabled at PWM 0, the bridge shorts it and it brakes.
    pub fn set_amplifier_enabled(&mut self, axis: Axis, enabled: bool) {
        self.drives[axis.index()].set_amplifier_enabled(enabled);
    }

    /// Whether the amplifier of `axis` is enabled.
    #[must_use]
    pub fn amplifier_enabled(&self, axis: Axis) -> bool {
        self.drives[axis.index()].amplifier_enabled()
    }

    /// Replaces the patient's hand model (for example, to let go).
    pub fn set_patient(&mut self, patient: Patient) {
        self.patient = patient;
    }

    /// The patient's hand, to show a [`crate::TryingPatient`] the target.
    pub fn patient_mut(&mut self) -> &mut Patient {
        &mut self.patient
    }

    /// The physics step.
    #[must_use]
    pub const fn dt(&self) -> Duration {
        self.dt
    }

    /// Simulated time: the end of the last physics step, since the plant was built.
    #[must_use]
    pub const fn now(&self) -> Duration {
        self.now
    }

    /// Simulated time in seconds, as the physics uses it: whole nanoseconds times 1e-9, the
    /// rounding the golden runs are pinned to (not `Duration::as_secs_f64`).
    #[must_use]
    pub fn now_s(&self) -> f64 {
        seconds(self.now)
    }

    /// Runs one physics step.
    pub fn step(&mut self) {
        self.linkage.reset_forces();
        for axis in Axis::BOTH {
            let rate = self.linkage.rotor_rate_rad_s(axis);
            let torque = self.drives[axis.index()].step(rate, self.dt_s);
            self.linkage.add_drive_torque(axis, torque);
        }
        self.apply_table_contact();
        let t_s = self.now_s();
        let f = self.linkage.position_mm(TablePoint::F);
        let v = self.linkage.velocity_mm_s(TablePoint::F);
        self.patient_force_n = self.patient.step_force_n(t_s, f, v);
        self.linkage.add_force(TablePoint::F, self.patient_force_n);
        self.linkage.step();
        self.now += self.dt;
    }

    /// Runs every physics step that ends by `time` (since the plant was built). The time is
    /// the caller's clock: a caller that comes back at shorter intervals than a step (the bus,
    /// every 0.512 ms servo tick) gets a step whenever one is due, and nothing carries over.
    pub fn run_until(&mut self, time: Duration) {
        while self.now + self.dt <= time {
            self.step();
        }
    }

    /// Runs the whole physics steps that fit in `duration` from now (rounded down: a span
    /// shorter than a step runs nothing; use [`Plant::run_until`] from a clock instead).
    pub fn advance(&mut self, duration: Duration) {
        self.run_until(self.now + duration);
    }

    fn apply_table_contact(&mut self) {
        for (at, load_n) in [
            (TablePoint::E, self.contact.normal_load_e_n),
            (TablePoint::F, self.contact.normal_load_f_n),
        ] {
            let v = self.linkage.velocity_mm_s(at);
            let speed = v.norm();
            let max_force_n = self.contact.friction.coefficient(speed) * load_n;
            // Sliding: friction only against the motion; at rest: in every direction.
            let sliding = (speed > STICK_SPEED_MM_S).then(|| v.angle_rad());
            self.linkage.set_friction(at, max_force_n, sliding);
        }
    }

    /// The encoder count of `axis`, as the board's position register holds it.
    #[must_use]
    pub fn encoder_counts(&self, axis: Axis) -> i32 {
        self.drives[axis.index()].counts(self.linkage.rotor_angle_rad(axis))
    }

    /// The level of the encoder index of `axis`: one pulse per motor turn, one count wide,
    /// at [`Plant::index_phase_counts`] after the shaft's zero. It follows the shaft, not the
    /// counter: neither [`Plant::reset_encoder`] nor a glitch ([`Plant::jump_encoder`]) moves it.
    #[must_use]
    pub fn encoder_index(&self, axis: Axis) -> bool {
        let drive = self.drives[axis.index()].params();
        let motor_rad = self.linkage.rotor_angle_rad(axis) * drive.gearhead.ratio;
        drive
            .encoder
            .index_level(motor_rad, self.index_phase_counts[axis.index()])
    }

    /// Where the index of `axis` lies, counts after the shaft's zero (the output angle 0 that
    /// counts 0 when the plant is built), modulo one motor turn.
    #[must_use]
    pub fn index_phase_counts(&self, axis: Axis) -> u32 {
        self.index_phase_counts[axis.index()]
    }

    /// Makes the present position of `axis` count 0 (the board's reset-position command).
    pub fn reset_encoder(&mut self, axis: Axis) {
        let at = self.linkage.rotor_angle_rad(axis);
        self.drives[axis.index()].reset_counts(at);
    }

    /// Makes the encoder of `axis` jump by `counts` while nothing moves (electrical noise
    /// counted as edges): a fault for the reliability campaign.
    pub fn jump_encoder(&mut self, axis: Axis, counts: i32) {
        self.drives[axis.index()].slip_counts(counts);
    }

    /// Motor current of `axis`, A (signed: positive drives towards increasing counts).
    #[must_use]
    pub fn current_a(&self, axis: Axis) -> f64 {
        self.drives[axis.index()].current_a()
    }

    /// The board's 8-bit current-sense A/D reading for `axis` (see
    /// [`crate::CurrentSenseParams`] for the scale).
    #[must_use]
    pub fn current_adc(&self, axis: Axis) -> u8 {
        self.drives[axis.index()].current_reading()
    }

    /// Drive torque at the gear output of `axis` in the last step, N m.
    #[must_use]
    pub fn output_torque_nm(&self, axis: Axis) -> f64 {
        self.drives[axis.index()].output_torque_nm()
    }

    /// Measured proximal angles (unwrapped), rad.
    #[must_use]
    pub fn joint_angles(&self) -> JointAngles {
        JointAngles::new(
            self.linkage.proximal_angle_rad(Axis::M1),
            self.linkage.proximal_angle_rad(Axis::M2),
        )
    }

    /// Proximal link rates, rad/s.
    #[must_use]
    pub fn joint_rates_rad_s(&self) -> [f64; 2] {
        Axis::BOTH.map(|a| self.linkage.proximal_rate_rad_s(a))
    }

    /// Output-side rotor angle of `axis`, rad: the motor angle divided by the ratio. Equal to
    /// the link angle without backlash; within the play of it with.
    #[must_use]
    pub fn rotor_angle_rad(&self, axis: Axis) -> f64 {
        self.linkage.rotor_angle_rad(axis)
    }

    /// F from the physics, mm.
    #[must_use]
    pub fn f_mm(&self) -> Point {
        self.linkage.position_mm(TablePoint::F)
    }

    /// Velocity of F, mm/s.
    #[must_use]
    pub fn f_velocity_mm_s(&self) -> Point {
        self.linkage.velocity_mm_s(TablePoint::F)
    }

    /// E from the physics, mm.
    #[must_use]
    pub fn e_mm(&self) -> Point {
        self.linkage.position_mm(TablePoint::E)
    }

    /// Force of the table on the wheel under F in the last step, N.
    #[must_use]
    pub fn table_force_f_n(&self) -> Point {
        self.linkage.friction_force(TablePoint::F, self.dt_s)
    }

    /// Force of the table on the wheel under E in the last step, N.
    #[must_use]
    pub fn table_force_e_n(&self) -> Point {
        self.linkage.friction_force(TablePoint::E, self.dt_s)
    }

    /// Force of the patient's hand on F in the last step, N.
    #[must_use]
    pub fn patient_force_n(&self) -> Point {
        self.patient_force_n
    }

    /// The largest pivot gap now.
    #[must_use]
    pub fn closure_gap(&self) -> ClosureGap {
        self.linkage.closure_gap()
    }

    /// Everything at once, for logging.
    #[must_use]
    pub fn readout(&self) -> PlantReadout {
        PlantReadout {
            time: self.now(),
            angles: self.joint_angles(),
            rates_rad_s: self.joint_rates_rad_s(),
            e_mm: self.e_mm(),
            f_mm: self.f_mm(),
            f_velocity_mm_s: self.f_velocity_mm_s(),
            output_torque_nm: Axis::BOTH.map(|a| self.output_torque_nm(a)),
            current_a: Axis::BOTH.map(|a| self.current_a(a)),
            counts: Axis::BOTH.map(|a| self.encoder_counts(a)),
            patient_force_n: self.patient_force_n,
            closure: self.closure_gap(),
        }
    }

    /// The raw bits of every body's position and velocity and of the drive states: equal
    /// fingerprints mean bit-identical runs.
    #[must_use]
    pub fn state_fingerprint(&self) -> Vec<u64> {
        let mut out: Vec<u64> = self
            .linkage
            .state_bits()
            .into_iter()
            .map(u64::from)
            .collect();
        for d in &self.drives {
            out.push(d.current_a().to_bits());
            out.push(d.output_torque_nm().to_bits());
        }
        out.push(u64::try_from(self.now.as_nanos()).unwrap_or(u64::MAX));
        out
    }

    /// The drive parameters of `axis`.
    #[must_use]
    pub fn drive_params(&self, axis: Axis) -> &DriveParams {
        self.drives[axis.index()].params()
    }
}
