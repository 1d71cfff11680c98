//! The 5-DoF session: VARONE riding on NURSE's F while NURSE plays an exercise and the
//! simulated patient's wrist works VARONE at its resistance levels (`exercise run NAME
//! --varone-levels P,D,F`).
//!
//! - NURSE's plant carries VARONE: its 0.858 kg as a point mass at F (it loads the motors as
//!   F accelerates) and its weight on the wheel under F. The hand's own weight is the arm load
//!   the plant has already. The hand's torques act about VARONE's axes, between the hand and
//!   the device: inside what F carries, they add no in-plane force at F but the handgrip's
//!   mass accelerated about the axes, and the grip is within 7.1 mm of the pronosupination
//!   axis (`docs/device.md`), so that force is left out.
//! - The wrist is stepped inside NURSE's loop, on its clock: every recorded cycle runs the
//!   wrist's 1 ms integration up to the cycle's run time and writes the IMU samples due by
//!   then (100 Hz) with their own time stamps, so both devices' channels are in one log on one
//!   clock. Each sample also gives the handgrip's pose in NURSE's frame, from the chain of the
//!   motor angles measured in that cycle and the wrist's angles.
//! - The wrist starts with the exercise (not the approach) and runs for its duration; a stop
//!   of NURSE (trip, fault, emergency stop) ends the wrist with it.
//! - With the real handgrip (`--imu-port`, [`RideHandle::on_handgrip`]) there is no simulated
//!   wrist: its stream is read and logged on the run's clock (`crate::handgrip::ride`), and the
//!   levels and motion say what the patient was prescribed, so the figures are computed
//!   against that motion.
//! - The figures of either ([`RideFigures`]) are the IMU's assessment ([`WristMotion`]): the
//!   range of motion of each joint and the exercised joint's SPARC; the RMS is the simulated
//!   wrist's true angle's, the real handgrip's filtered IMU angle's.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use nurse_controller::varone::{
    ImuSample, LevelScale, PatientResistance, PrescribedMotion, WristJoint,
};
use nurse_kinematics::varone::{DEVICE_MASS_KG, G_MM_S2, VaroneGeometry, WristAngles, quaternion};
use nurse_kinematics::{Geometry, JointAngles};
use nurse_sim::PlantConfig;
use nurse_sim::varone::{WristRecord, WristRun, WristRunConfig, WristStepper};
use serde::Serialize;

use super::CycleRecord;
use super::live::LiveWrist;
use super::player::Companion;
use super::wrist_figures::WristMotion;
use crate::failure::Refusal;
use crate::handgrip::ride::{HandgripRide, StreamReport};
use crate::runlog::messages::{Quaternion, VaroneGrip, VaroneJoints};
use crate::runlog::{RunLog, Topic};

/// VARONE on F for one exercise: which wrist motion the patient works, at which levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VaroneRide {
    /// The joint that follows the paper's prescription p = 30 cos(2 t) deg.
    pub motion: WristJoint,
    /// Resistance levels, `[pronosupination, deviation, flexion]`, 0..=10.
    pub levels: [u8; 3],
}

impl VaroneRide {
    /// NURSE's plant with VARONE on F: `plant` plus the device's mass at F and its weight on
    /// the wheel under F.
    #[must_use]
    pub fn carried_by(&self, mut plant: PlantConfig) -> PlantConfig {
        plant.payload_at_f_kg += DEVICE_MASS_KG;
        plant.contact.normal_load_f_n += DEVICE_MASS_KG * G_MM_S2 * 1e-3;
        plant
    }

    /// The wrist's simulation for an exercise of `duration_s`: the prototype wrist, a
    /// healthy hand, a noiseless 100 Hz IMU (as `varone simulate`'s defaults).
    ///
    /// # Errors
    /// A [`Refusal`] for a level out of 0..=10.
    pub fn wrist(&self, duration_s: f64) -> Result<WristRunConfig, Refusal> {
        let commands = PatientResistance {
            scale: LevelScale::DEFAULT,
            levels: self.levels,
        }
        .commands()
        .map_err(|e| Refusal::new(format!("--varone-levels: {e}")))?;
        let config =
            WristRunConfig::prototype(PrescribedMotion::paper(self.motion), commands, duration_s);
        config
            .steps_per_sample()
            .map_err(|e| Refusal::new(format!("--varone-levels: {e}")))?;
        Ok(config)
    }

    /// The levels as `patient prescribe --varone-levels` and the store spell them, `P,D,F`.
    #[must_use]
    pub fn levels_text(&self) -> String {
        self.levels.map(|l| l.to_string()).join(",")
    }
}

/// VARONE's figures of a 5-DoF session, beside NURSE's in the result.
#[derive(Debug, Clone, Serialize)]
pub struct RideFigures {
    /// The exercised wrist joint.
    pub motion: &'static str,
    /// `[pronosupination, deviation, flexion]`.
    pub levels: [u8; 3],
    /// Where the wrist's samples came from: `simulated` (the simulated patient's wrist) or
    /// `handgrip` (the real handgrip's stream, `--imu-port`).
    pub source: &'static str,
    /// IMU samples taken over the exercise as played (100 Hz).
    pub samples: usize,
    /// RMS of the exercised joint's anatomical angle against the prescription, deg: the true
    /// angle of the simulated wrist, the IMU's filtered one of the real handgrip.
    pub rms_error_deg: f64,
    /// Max minus min of each anatomical angle over the exercise, `[pronosupination,
    /// deviation, flexion]`, deg (the IMU's, filtered).
    pub range_of_motion_deg: [f64; 3],
    /// SPARC of the exercised joint's angular speed (closer to 0 is smoother).
    pub sparc: f64,
    /// The largest |torque| of each brake, N mm (the simulated wrist only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_resistance_nmm: Option<[f64; 3]>,
    /// The largest |torque| the hand applied on each joint, N mm (the simulated wrist only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_hand_torque_nmm: Option<[f64; 3]>,
    /// Energy the hand put into the wrist, J (the simulated wrist only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hand_work_j: Option<f64>,
    /// The mass NURSE carried at F, kg.
    pub carried_kg: f64,
    /// How the real handgrip's stream went (the real handgrip only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stream: Option<StreamReport>,
}

impl RideFigures {
    /// The figures as lines for a person, below NURSE's.
    #[must_use]
    pub fn text(&self) -> String {
        let [p, d, f] = self.levels;
        let [rp, rd, rf] = self.range_of_motion_deg;
        let mut text = format!(
            "VARONE on F ({:.3} kg, {}): {} at levels {p},{d},{f}, {} samples, RMS {:.3} deg from the prescription, SPARC {:.3}; range of motion {rp:.1} deg pronosupination, {rd:.1} deg deviation, {rf:.1} deg flexion",
            self.carried_kg, self.source, self.motion, self.samples, self.rms_error_deg, self.sparc
        );
        if let Some(s) = &self.stream {
            text.push_str(&format!(
                "\n  handgrip on {}: {}{}",
                s.port,
                s.health.line(),
                s.reason
                    .as_ref()
                    .map_or(String::new(), |why| format!("; {why}"))
            ));
        }
        text
    }
}

/// The wrist while NURSE plays: the stepper, the samples so far, and the run time its
/// t = 0 is at (the first cycle of the exercise).
struct Riding {
    stepper: Option<WristStepper>,
    records: Vec<WristRecord>,
    start_s: Option<f64>,
    nurse: Geometry,
    varone: VaroneGeometry,
}

/// Where a 5-DoF session's wrist is.
#[derive(Clone)]
enum Wrist {
    /// Simulated inside NURSE's loop.
    Simulated(Arc<Mutex<Riding>>),
    /// The real handgrip, read on its port.
    Handgrip(HandgripRide),
}

/// The wrist of one 5-DoF session, shared between the run loop (which steps or reads it and
/// logs it) and the caller (who reads its figures at the end).
#[derive(Clone)]
pub struct RideHandle {
    ride: VaroneRide,
    wrist: Wrist,
}

impl RideHandle {
    /// A simulated wrist at rest, for an exercise of `duration_s` on NURSE of `nurse`
    /// geometry.
    ///
    /// # Errors
    /// As [`VaroneRide::wrist`].
    pub fn new(ride: VaroneRide, nurse: Geometry, duration_s: f64) -> Result<Self, Refusal> {
        let config = ride.wrist(duration_s)?;
        let stepper = WristStepper::new(&config).map_err(|e| Refusal::new(e.to_string()))?;
        Ok(Self {
            ride,
            wrist: Wrist::Simulated(Arc::new(Mutex::new(Riding {
                stepper: Some(stepper),
                records: Vec::new(),
                start_s: None,
                nurse,
                varone: config.wrist.dynamics.geometry,
            }))),
        })
    }

    /// The real handgrip on `imu_port` (`crate::handgrip::ride`), its patient prescribed
    /// `ride`; with `required`, NURSE stops when its stream ends.
    ///
    /// # Errors
    /// A level out of 0..=10, or a port that is not there or cannot be opened.
    pub fn on_handgrip(
        ride: VaroneRide,
        nurse: Geometry,
        imu_port: &str,
        required: bool,
    ) -> Result<Self, Refusal> {
        PatientResistance {
            scale: LevelScale::DEFAULT,
            levels: ride.levels,
        }
        .commands()
        .map_err(|e| Refusal::new(format!("--varone-levels: {e}")))?;
        let motion = PrescribedMotion::paper(ride.motion);
        Ok(Self {
            ride,
            wrist: Wrist::Handgrip(HandgripRide::open(imu_port, motion, nurse, required)?),
        })
    }

    /// Whether the wrist is the real handgrip.
    #[must_use]
    pub fn is_handgrip(&self) -> bool {
        matches!(self.wrist, Wrist::Handgrip(_))
    }

    /// The run loop's writer: steps (or reads) the wrist up to each cycle and logs its
    /// samples.
    #[must_use]
    pub fn companion(&self) -> Companion {
        match &self.wrist {
            Wrist::Simulated(state) => {
                let state = Arc::clone(state);
                Box::new(move |rec: &CycleRecord, log: &mut RunLog| {
                    let mut riding = state.lock().unwrap_or_else(PoisonError::into_inner);
                    riding.cycle(rec, log)
                })
            }
            Wrist::Handgrip(handgrip) => handgrip.companion(),
        }
    }

    /// The wrist's latest sample, for a live view; none before the first.
    #[must_use]
    pub fn latest(&self) -> Option<LiveWrist> {
        match &self.wrist {
            Wrist::Simulated(state) => {
                let riding = state.lock().unwrap_or_else(PoisonError::into_inner);
                let start_s = riding.start_s?;
                riding.records.last().map(|r| LiveWrist {
                    t_s: start_s + r.imu.t_s,
                    joint: self.ride.motion.name(),
                    angles_deg: r.anatomical().to_degrees(),
                    prescribed_deg: r.prescribed_deg,
                })
            }
            Wrist::Handgrip(handgrip) => handgrip.latest(),
        }
    }

    /// The wrist's figures once NURSE has stopped (the real handgrip's reading stops here),
    /// and for the real handgrip the `stream_health` metadata record of the log.
    #[must_use]
    pub fn figures(&self) -> (RideFigures, Option<BTreeMap<String, String>>) {
        let motion = PrescribedMotion::paper(self.ride.motion);
        let mut figures = RideFigures {
            motion: self.ride.motion.name(),
            levels: self.ride.levels,
            source: "simulated",
            samples: 0,
            rms_error_deg: f64::NAN,
            range_of_motion_deg: [f64::NAN; 3],
            sparc: f64::NAN,
            peak_resistance_nmm: None,
            peak_hand_torque_nmm: None,
            hand_work_j: None,
            carried_kg: DEVICE_MASS_KG,
            stream: None,
        };
        match &self.wrist {
            Wrist::Simulated(state) => {
                let mut riding = state.lock().unwrap_or_else(PoisonError::into_inner);
                let records = std::mem::take(&mut riding.records);
                let run: Option<WristRun> = riding.stepper.take().map(|s| s.finish(records));
                let run = run.filter(|r| !r.records.is_empty());
                if let Some(run) = run {
                    let samples: Vec<ImuSample> = run.records.iter().map(|r| r.imu).collect();
                    let assessed = WristMotion::of(&samples, &motion);
                    figures.samples = run.records.len();
                    figures.rms_error_deg = run.rms_error_deg();
                    figures.range_of_motion_deg = assessed.range_of_motion_deg;
                    figures.sparc = assessed.sparc;
                    figures.peak_resistance_nmm = Some(run.peak_resistance_nmm());
                    figures.peak_hand_torque_nmm = Some(run.peak_hand_nmm());
                    figures.hand_work_j = Some(run.hand_work_j);
                } else {
                    figures.peak_resistance_nmm = Some([0.0; 3]);
                    figures.peak_hand_torque_nmm = Some([0.0; 3]);
                    figures.hand_work_j = Some(0.0);
                }
                (figures, None)
            }
            Wrist::Handgrip(handgrip) => {
                let (samples, report, end) = handgrip.finish();
                let assessed = WristMotion::of(&samples, &motion);
                let metadata = report.log_metadata(&end);
                figures.source = "handgrip";
                figures.samples = samples.len();
                figures.rms_error_deg = assessed.rms_error_deg;
                figures.range_of_motion_deg = assessed.range_of_motion_deg;
                figures.sparc = assessed.sparc;
                figures.stream = Some(report);
                (figures, Some(metadata))
            }
        }
    }
}

impl Riding {
    fn cycle(&mut self, rec: &CycleRecord, log: &mut RunLog) -> anyhow::Result<()> {
        let start_s = *self.start_s.get_or_insert(rec.t_s);
        let Some(stepper) = self.stepper.as_mut() else {
            return Ok(());
        };
        let due = stepper.advance_to(rec.t_s - start_s);
        let motors = rec.readout.measured.angles;
        for r in due {
            let t_s = start_s + r.imu.t_s;
            let t = Duration::from_secs_f64(t_s);
            let mut imu = crate::varone_stream::to_message(&r.imu);
            imu.t_s = t_s;
            log.write(Topic::VaroneImu, t, &imu)?;
            log.write(Topic::VaroneJoints, t, &VaroneJoints::of(&r, t_s))?;
            // Encoders that give no pose of F leave the grip out for that sample; the
            // supervisor judges such a cycle on its own.
            if let Some(grip) = grip_pose(&self.varone, &self.nurse, motors, r.angles, t_s) {
                log.write(Topic::VaroneGrip, t, &grip)?;
            }
            self.records.push(r);
        }
        Ok(())
    }
}

/// The handgrip's pose in NURSE's frame at `t_s`, from the chain of NURSE's measured `motors`
/// and the wrist's `angles` (the simulated wrist's and the real handgrip's `/varone/grip`);
/// none where the motor angles give no pose of F.
pub(crate) fn grip_pose(
    varone: &VaroneGeometry,
    nurse: &Geometry,
    motors: JointAngles,
    angles: WristAngles,
    t_s: f64,
) -> Option<VaroneGrip> {
    let grip = varone.forward_on_nurse(nurse, motors, angles).ok()?;
    let [w, x, y, z] = quaternion::wxyz(&quaternion::from_rotation(&grip.rotation));
    Some(VaroneGrip {
        t_s,
        x_mm: grip.translation.x,
        y_mm: grip.translation.y,
        z_mm: grip.translation.z,
        orientation: Quaternion { x, y, z, w },
    })
}
