//! Cassie names in the MJCF (`assets/cassie/cassie.xml`), in the order every vector of this crate
//! uses. Ids are resolved once, when a [`crate::CassieModel`] is built.

/// Number of actuated joints (5 per leg).
pub const NUM_MOTORS: usize = 10;
/// Number of passive compliant joints observed by encoders (shin and tarsus per leg).
pub const NUM_PASSIVE: usize = 4;

/// Actuated joints, left leg then right leg: hip roll, hip yaw, hip pitch, knee, foot.
/// The actuator of each has the same name.
pub const MOTOR_JOINTS: [&str; NUM_MOTORS] = [
    "left-hip-roll",
    "left-hip-yaw",
    "left-hip-pitch",
    "left-knee",
    "left-foot",
    "right-hip-roll",
    "right-hip-yaw",
    "right-hip-pitch",
    "right-knee",
    "right-foot",
];

/// Passive joints with encoders: left shin, left tarsus, right shin, right tarsus.
pub const PASSIVE_JOINTS: [&str; NUM_PASSIVE] =
    ["left-shin", "left-tarsus", "right-shin", "right-tarsus"];

/// The free joint of the pelvis (floating base).
pub const PELVIS_JOINT: &str = "pelvis";

/// The ground plane geom.
pub const FLOOR_GEOM: &str = "floor";
/// Foot collision geoms, left then right.
pub const FOOT_GEOMS: [&str; 2] = ["left-foot", "right-foot"];
/// The standing keyframe.
pub const STAND_KEYFRAME: &str = "stand";
/// The tracking camera used for recordings.
pub const TRACK_CAMERA: &str = "track";
