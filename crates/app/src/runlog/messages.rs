//! The messages of a run log, one type per topic. Every number carries its unit in its name.

use nurse_kinematics::Pose;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A Foxglove time: seconds and nanoseconds since the Unix epoch.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Stamp {
    /// Whole seconds.
    pub sec: u64,
    /// Nanoseconds within the second.
    pub nsec: u32,
}

impl Stamp {
    /// The stamp for `ns` nanoseconds since the epoch.
    #[must_use]
    pub const fn from_nanos(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// Both motors' angles: commanded (`/joints/command`) or measured (`/joints/measured`).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, JsonSchema)]
pub struct Joints {
    /// Run time, s.
    pub t_s: f64,
    /// Motor M1, degrees.
    pub theta1_deg: f64,
    /// Motor M2, degrees.
    pub theta2_deg: f64,
    /// Motor M1, encoder counts.
    pub theta1_counts: i32,
    /// Motor M2, encoder counts.
    pub theta2_counts: i32,
}

/// The end-effector F, commanded and measured (`/end_effector`).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, JsonSchema)]
pub struct EndEffector {
    /// Run time, s.
    pub t_s: f64,
    /// Commanded x, mm.
    pub commanded_x_mm: f64,
    /// Commanded y, mm.
    pub commanded_y_mm: f64,
    /// Measured x (forward kinematics of the encoders), mm.
    pub measured_x_mm: f64,
    /// Measured y, mm.
    pub measured_y_mm: f64,
    /// Distance between the two, mm.
    pub error_mm: f64,
}

/// One board's status reply (`/board/status`).
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct BoardStatus {
    /// Run time, s.
    pub t_s: f64,
    /// Axis index (0 = M1).
    pub axis: usize,
    /// Board address.
    pub address: u8,
    /// The status byte.
    pub status: u8,
    /// The auxiliary status byte, if defined.
    pub aux: Option<u8>,
    /// Encoder position, counts.
    pub position_counts: Option<i32>,
    /// Position error, counts.
    pub position_error_counts: Option<i16>,
    /// CUR_SENSE reading, 0..255.
    pub current_sense: Option<u8>,
    /// Motor current from the reading, A.
    pub current_a: Option<f64>,
}

/// A force at F in the device frame (`/force/hand`: the patient's, estimated from the motor
/// currents; `/force/assist`: the robot's on the patient; `/force/help`: the part of it that
/// helps along the path), in assist as needed.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Force {
    /// Run time, s.
    pub t_s: f64,
    /// Along X, N.
    pub x_n: f64,
    /// Along Y, N.
    pub y_n: f64,
}

/// A safety event (`/safety`): a trip, a stop, an emergency stop.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct SafetyEvent {
    /// Run time, s.
    pub t_s: f64,
    /// What happened (`joint_limit`, `following_error`, `estop`, ...).
    pub kind: String,
    /// The one-line description.
    pub message: String,
    /// What the device did about it (`smooth_stop`, `motor_off`).
    pub action: String,
}

/// A change of operation mode (`/mode`).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ModeChange {
    /// Run time, s.
    pub t_s: f64,
    /// The new mode.
    pub mode: String,
    /// Why (the command, an exercise's end, a fault).
    pub reason: String,
}

/// `foxglove.FrameTransforms`: the linkage's joint points as frames under `base`.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct FrameTransforms {
    /// One transform per joint point.
    pub transforms: Vec<FrameTransform>,
}

/// `foxglove.FrameTransform`.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct FrameTransform {
    /// Time stamp.
    pub timestamp: Stamp,
    /// Always `base`: the motor axis O, on the table.
    pub parent_frame_id: &'static str,
    /// The joint's name (`O`, `P1`, ... `F`).
    pub child_frame_id: &'static str,
    /// Position, metres (Foxglove's unit), z = 0.
    pub translation: Vector3,
    /// Identity: joint points carry no orientation.
    pub rotation: Quaternion,
}

/// `foxglove.Vector3`, metres.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Vector3 {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// z, m.
    pub z: f64,
}

/// `foxglove.Quaternion`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, JsonSchema)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl FrameTransforms {
    /// Every joint point of `pose` at `stamp`.
    #[must_use]
    pub fn of_pose(pose: &Pose, stamp: Stamp) -> Self {
        let identity = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        };
        Self {
            transforms: pose
                .points()
                .into_iter()
                .map(|(name, p)| FrameTransform {
                    timestamp: stamp,
                    parent_frame_id: "base",
                    child_frame_id: name,
                    translation: Vector3 {
                        x: p.x_mm / 1000.0,
                        y: p.y_mm / 1000.0,
                        z: 0.0,
                    },
                    rotation: identity,
                })
                .collect(),
        }
    }
}

/// One reading of the IMU in VARONE's handgrip (`/varone/imu`): the handgrip frame's
/// orientation in VARONE's base frame and the gyro's rate in the handgrip frame.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, JsonSchema)]
pub struct VaroneImu {
    /// Run time, s.
    pub t_s: f64,
    /// Orientation (unit quaternion, Foxglove's x, y, z, w).
    pub orientation: Quaternion,
    /// Angular rate about the handgrip's x axis, rad/s.
    pub rate_x_rad_s: f64,
    /// About y, rad/s.
    pub rate_y_rad_s: f64,
    /// About z, rad/s.
    pub rate_z_rad_s: f64,
}

/// VARONE's joints against the prescription (`/varone/joints`); the simulator knows them
/// exactly, so its logs carry them beside the IMU for plots (the paper's figures 17, 18). From
/// the real handgrip (`exercise run --imu-port`) they are the IMU's orientation through the
/// inverse kinematics, and the torques are left out: the handgrip measures none.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, JsonSchema)]
pub struct VaroneJoints {
    /// Run time, s.
    pub t_s: f64,
    /// The exercised joint's prescribed angle, deg (anatomical).
    pub prescribed_deg: f64,
    /// Pronosupination, deg (0 neutral).
    pub pronosupination_deg: f64,
    /// Ulnar/radial deviation, deg (0 neutral; DH theta3 - 90 deg).
    pub deviation_deg: f64,
    /// Flexion/extension, deg (0 neutral).
    pub flexion_deg: f64,
    /// The brakes' torques on pronosupination, deviation, flexion, N mm (the simulator's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resistance_nmm: Option<[f64; 3]>,
    /// The hand's torques on pronosupination, deviation, flexion, N mm (the simulator's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand_nmm: Option<[f64; 3]>,
}

impl VaroneJoints {
    /// The message of a simulated wrist's sample, stamped `t_s` (its own time in
    /// `varone simulate`, NURSE's run time in the 5-DoF session).
    #[must_use]
    pub fn of(record: &nurse_sim::varone::WristRecord, t_s: f64) -> Self {
        let [pronosupination_deg, deviation_deg, flexion_deg] = record.anatomical().to_degrees();
        Self {
            t_s,
            prescribed_deg: record.prescribed_deg,
            pronosupination_deg,
            deviation_deg,
            flexion_deg,
            resistance_nmm: Some(record.resistance_nmm),
            hand_nmm: Some(record.hand_nmm),
        }
    }
}

/// Where the handgrip is in NURSE's frame (`/varone/grip`, the 5-DoF session): the chain of
/// NURSE's two motors to F and VARONE's three wrist joints on it, mm and a unit quaternion.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, JsonSchema)]
pub struct VaroneGrip {
    /// Run time, s.
    pub t_s: f64,
    /// The handgrip centre along NURSE's X, mm.
    pub x_mm: f64,
    /// Along NURSE's Y, mm.
    pub y_mm: f64,
    /// Along NURSE's Z (up from the table plane at F), mm.
    pub z_mm: f64,
    /// The handgrip frame's orientation in NURSE's frame (Foxglove's x, y, z, w).
    pub orientation: Quaternion,
}
