//! The topics of a run log and their JSON schemas, generated from the message types so that
//! a schema can never drift from what is written. Subschemas are inlined: Foxglove does not
//! follow `$ref`.

use schemars::generate::SchemaSettings;
use serde_json::Value;

use super::messages::{
    BoardStatus, EndEffector, Force, FrameTransforms, Joints, ModeChange, SafetyEvent, VaroneGrip,
    VaroneImu, VaroneJoints,
};

/// A topic of the run log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Topic {
    /// Joint set-points sent to the boards ([`Joints`]).
    JointCommand,
    /// Joint positions read back ([`Joints`]).
    JointMeasured,
    /// F commanded and measured ([`EndEffector`]).
    EndEffector,
    /// Each board's status reply ([`BoardStatus`]).
    BoardStatus,
    /// Safety trips, stops and emergency stops ([`SafetyEvent`]).
    Safety,
    /// Operation-mode changes ([`ModeChange`]).
    Mode,
    /// The linkage for Foxglove's 3D panel ([`FrameTransforms`]).
    Linkage,
    /// VARONE's handgrip IMU ([`VaroneImu`]); only in VARONE logs.
    VaroneImu,
    /// VARONE's joints, prescription and torques ([`VaroneJoints`]); only in VARONE logs.
    VaroneJoints,
    /// The handgrip's pose in NURSE's frame ([`VaroneGrip`]); only in 5-DoF session logs.
    VaroneGrip,
    /// The patient's force at F, estimated ([`Force`]); only in assisted runs' logs.
    ForceHand,
    /// The robot's force on the patient at F ([`Force`]); only in assisted runs' logs.
    ForceAssist,
    /// The part of it that helps along the path ([`Force`]): the assistance the level gives;
    /// only in assisted runs' logs.
    ForceHelp,
    /// The simulated patient's true force on F, from the physics ([`Force`]); only in the
    /// logs of assisted runs on the simulated device, to judge the estimate against.
    SimHand,
}

impl Topic {
    /// Every topic, in channel order.
    pub const ALL: [Topic; 7] = [
        Topic::JointCommand,
        Topic::JointMeasured,
        Topic::EndEffector,
        Topic::BoardStatus,
        Topic::Safety,
        Topic::Mode,
        Topic::Linkage,
    ];

    /// The topics of a VARONE log (`nurse-ctl varone simulate`).
    pub const VARONE: [Topic; 2] = [Topic::VaroneImu, Topic::VaroneJoints];

    /// The topics a 5-DoF session (`exercise run ... --varone-levels`) adds to [`Topic::ALL`]:
    /// VARONE's, and the handgrip in NURSE's frame.
    pub const FIVE_DOF: [Topic; 3] = [Topic::VaroneImu, Topic::VaroneJoints, Topic::VaroneGrip];

    /// The topics an assisted exercise (`exercise run --assist LEVEL`, below 100) adds to
    /// [`Topic::ALL`].
    pub const ASSIST: [Topic; 3] = [Topic::ForceHand, Topic::ForceAssist, Topic::ForceHelp];

    /// [`Topic::ASSIST`] on the simulated device, with the patient's true force beside the
    /// estimate.
    pub const ASSIST_SIMULATED: [Topic; 4] = [
        Topic::ForceHand,
        Topic::ForceAssist,
        Topic::ForceHelp,
        Topic::SimHand,
    ];

    /// The channel's topic name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Topic::JointCommand => "/joints/command",
            Topic::JointMeasured => "/joints/measured",
            Topic::EndEffector => "/end_effector",
            Topic::BoardStatus => "/board/status",
            Topic::Safety => "/safety",
            Topic::Mode => "/mode",
            Topic::Linkage => "/tf",
            Topic::VaroneImu => "/varone/imu",
            Topic::VaroneJoints => "/varone/joints",
            Topic::VaroneGrip => "/varone/grip",
            Topic::ForceHand => "/force/hand",
            Topic::ForceAssist => "/force/assist",
            Topic::ForceHelp => "/force/help",
            Topic::SimHand => "/sim/hand",
        }
    }

    /// The schema's name; Foxglove's panels key on the `foxglove.*` ones.
    #[must_use]
    pub const fn schema_name(self) -> &'static str {
        match self {
            Topic::JointCommand | Topic::JointMeasured => "nurse.Joints",
            Topic::EndEffector => "nurse.EndEffector",
            Topic::BoardStatus => "nurse.BoardStatus",
            Topic::Safety => "nurse.SafetyEvent",
            Topic::Mode => "nurse.ModeChange",
            Topic::Linkage => "foxglove.FrameTransforms",
            Topic::VaroneImu => "nurse.VaroneImu",
            Topic::VaroneJoints => "nurse.VaroneJoints",
            Topic::VaroneGrip => "nurse.VaroneGrip",
            Topic::ForceHand | Topic::ForceAssist | Topic::ForceHelp | Topic::SimHand => {
                "nurse.Force"
            }
        }
    }

    /// The JSON schema of the topic's messages.
    #[must_use]
    pub fn schema(self) -> Value {
        let generator = SchemaSettings::draft07()
            .with(|s| s.inline_subschemas = true)
            .into_generator();
        let schema = match self {
            Topic::JointCommand | Topic::JointMeasured => {
                generator.into_root_schema_for::<Joints>()
            }
            Topic::EndEffector => generator.into_root_schema_for::<EndEffector>(),
            Topic::BoardStatus => generator.into_root_schema_for::<BoardStatus>(),
            Topic::Safety => generator.into_root_schema_for::<SafetyEvent>(),
            Topic::Mode => generator.into_root_schema_for::<ModeChange>(),
            Topic::Linkage => generator.into_root_schema_for::<FrameTransforms>(),
            Topic::VaroneImu => generator.into_root_schema_for::<VaroneImu>(),
            Topic::VaroneJoints => generator.into_root_schema_for::<VaroneJoints>(),
            Topic::VaroneGrip => generator.into_root_schema_for::<VaroneGrip>(),
            Topic::ForceHand | Topic::ForceAssist | Topic::ForceHelp | Topic::SimHand => {
                generator.into_root_schema_for::<Force>()
            }
        };
        schema.to_value()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_inline_and_name_their_unit_carrying_fields() {
        for topic in Topic::ALL
            .into_iter()
            .chain(Topic::FIVE_DOF)
            .chain(Topic::ASSIST_SIMULATED)
        {
            let text = topic.schema().to_string();
            assert!(!text.contains("$ref"), "{topic:?} has a $ref: {text}");
        }
        let joints = Topic::JointCommand.schema();
        assert!(joints["properties"]["theta1_deg"].is_object(), "{joints}");
        let imu = Topic::VaroneImu.schema();
        assert!(imu["properties"]["rate_x_rad_s"].is_object(), "{imu}");
        let tf = Topic::Linkage.schema();
        let transform = &tf["properties"]["transforms"]["items"]["properties"];
        assert!(
            transform["translation"]["properties"]["x"].is_object(),
            "{tf}"
        );
    }
}
