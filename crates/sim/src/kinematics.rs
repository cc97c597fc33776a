//! Closed-form kinematics of one Cassie leg, for model-based controllers: where the foot is for
//! given hip roll, hip yaw, hip pitch and knee angles, and the inverse.
//!
//! The closed chain (achilles rod, heel and shin springs) is reduced to its unloaded geometry:
//! with undeflected springs the tarsus angle is a function of the knee, so the hip-pitch-to-foot
//! vector is a function of the knee alone, rotated by the hip pitch. That function is fitted to
//! the MJCF's own forward kinematics (polynomials below, knee in [-2.6, -0.75] rad; the test
//! checks them against MuJoCo to 2 mm). Frames: pelvis frame (x forward, y left, z up); foot =
//! the MJCF's `*-foot` site, relative to the hip-roll joint origin.

/// Hip-roll joint origins in the pelvis frame (m), left then right.
pub const HIP_ROLL_ORIGIN: [[f64; 3]; 2] = [[0.021, 0.135, 0.0], [0.021, -0.135, 0.0]];
/// Hip-pitch origin relative to the hip-roll origin at zero roll (m).
const HIP_PITCH_FROM_ROLL: [f64; 3] = [-0.07, 0.0, -0.09];
/// Lateral offset of the foot site from the hip-pitch plane (m), left then right.
const FOOT_LATERAL_OFFSET: [f64; 2] = [-0.0045, 0.0045];
/// Shortest and longest hip-pitch-to-foot distance the fits cover (m).
pub const LEG_LENGTH_RANGE: (f64, f64) = (0.55, 1.0);
/// Knee angle (rad) of a hip-pitch-to-foot distance (m); polynomial, highest power first.
const KNEE_OF_LENGTH: [f64; 5] = [
    5.573157855990654,
    -12.3827387114458,
    10.734923752857455,
    -2.063222153942812,
    -2.7204166373320184,
];
/// Hip-pitch-to-foot distance (m) of a knee angle (rad).
const LENGTH_OF_KNEE: [f64; 5] = [
    0.003193635612957123,
    0.003940392592028692,
    -0.12472354432380597,
    -0.006999683733638712,
    1.0868069125346522,
];
/// Angle (rad) of the hip-pitch-to-foot vector from straight down (forward positive) at zero
/// hip pitch, as a function of the knee angle.
const LEG_ANGLE_OF_KNEE: [f64; 5] = [
    0.03003398657426689,
    0.15798036773019197,
    0.3246685812955746,
    0.7498073785749061,
    0.19649426443805804,
];
/// Angle (rad, `atan2(z, x)` in the pelvis x-z plane) of the foot body's x-axis at zero hip
/// pitch and the standing foot angle ([`STANDING_FOOT_JOINT`]), as a function of the knee.
const FOOT_AXIS_OF_KNEE: [f64; 4] = [
    1.912421382881164e-15,
    0.0001815524852516912,
    0.010577883324268426,
    -2.932998386454904,
];
/// Foot joint angle of the standing keyframe (rad).
pub const STANDING_FOOT_JOINT: f64 = -1.5968;
/// Tarsus angle (rad) of a knee angle with undeflected springs.
pub const TARSUS_OF_KNEE: [f64; 3] = [1.81552485e-04, -9.89422117e-01, 2.34597555e-01];

fn polynomial(coefficients: &[f64], x: f64) -> f64 {
    coefficients.iter().fold(0.0, |acc, c| acc * x + c)
}

/// The four joints that place a foot (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegAngles {
    /// Hip roll.
    pub roll: f64,
    /// Hip yaw.
    pub yaw: f64,
    /// Hip pitch (positive swings the foot forward).
    pub pitch: f64,
    /// Knee (more negative bends the leg).
    pub knee: f64,
}

fn rotate_x(a: f64, v: [f64; 3]) -> [f64; 3] {
    let (s, c) = a.sin_cos();
    [v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]]
}

fn rotate_z(a: f64, v: [f64; 3]) -> [f64; 3] {
    let (s, c) = a.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
}

/// Foot position (m) relative to the hip-roll origin of leg `side` (0 left, 1 right), pelvis
/// frame.
pub fn foot_position(side: usize, angles: LegAngles) -> [f64; 3] {
    let length = polynomial(&LENGTH_OF_KNEE, angles.knee);
    let angle = angles.pitch + polynomial(&LEG_ANGLE_OF_KNEE, angles.knee);
    let in_pitch_plane = [
        length * angle.sin(),
        FOOT_LATERAL_OFFSET[side],
        -length * angle.cos(),
    ];
    let yawed = rotate_z(angles.yaw, in_pitch_plane);
    rotate_x(
        angles.roll,
        [
            HIP_PITCH_FROM_ROLL[0] + yawed[0],
            HIP_PITCH_FROM_ROLL[1] + yawed[1],
            HIP_PITCH_FROM_ROLL[2] + yawed[2],
        ],
    )
}

/// Hip roll, hip pitch and knee (rad) that put the foot of leg `side` at `foot` (m, relative to
/// its hip-roll origin, pelvis frame) with the given hip `yaw`. The leg length is clamped to
/// [`LEG_LENGTH_RANGE`], so an unreachable target gives the nearest reachable one.
pub fn leg_angles(side: usize, foot: [f64; 3], yaw: f64) -> LegAngles {
    let distance = foot[1].hypot(foot[2]);
    let below_pitch = |roll: f64| {
        let q = rotate_x(-roll, foot);
        rotate_z(
            -yaw,
            [
                q[0] - HIP_PITCH_FROM_ROLL[0],
                q[1] - HIP_PITCH_FROM_ROLL[1],
                q[2] - HIP_PITCH_FROM_ROLL[2],
            ],
        )
    };
    let mut roll = 0.0;
    for _ in 0..3 {
        let w = below_pitch(roll);
        let lateral = rotate_z(yaw, [w[0], FOOT_LATERAL_OFFSET[side], 0.0])[1];
        roll = foot[1].atan2(-foot[2]) - (lateral / distance).clamp(-1.0, 1.0).asin();
    }
    let w = below_pitch(roll);
    let length = w[0]
        .hypot(w[2])
        .clamp(LEG_LENGTH_RANGE.0, LEG_LENGTH_RANGE.1);
    let knee = polynomial(&KNEE_OF_LENGTH, length);
    LegAngles {
        roll,
        yaw,
        pitch: w[0].atan2(-w[2]) - polynomial(&LEG_ANGLE_OF_KNEE, knee),
        knee,
    }
}

/// Knee angle (rad) of a hip-pitch-to-foot distance (m), clamped to [`LEG_LENGTH_RANGE`].
pub fn knee_of_length(length: f64) -> f64 {
    polynomial(
        &KNEE_OF_LENGTH,
        length.clamp(LEG_LENGTH_RANGE.0, LEG_LENGTH_RANGE.1),
    )
}

/// Angle (rad) of the foot body's x-axis in the pelvis x-z plane (`atan2(z, x)`), for hip
/// pitch, knee and foot joint angles. A foot turned by the pelvis pitch `p` (nose down
/// positive) lies at this angle minus `p` in the world.
pub fn foot_axis_angle(pitch: f64, knee: f64, foot: f64) -> f64 {
    pitch + polynomial(&FOOT_AXIS_OF_KNEE, knee) + (foot - STANDING_FOOT_JOINT)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::CassieModel;
    use mujoco_rs::prelude::{MjData, MjtObjBase};

    #[test]
    fn fits_match_mujoco_forward_kinematics_and_invert() {
        let model = CassieModel::embedded().unwrap();
        let m = model.mujoco();
        let mut data = MjData::new(Box::new(m.clone()));
        let id = |kind, name: &str| crate::id_of(m, kind, "object", name).unwrap();
        let joint_qpos = |name: &str| m.jnt_qposadr()[id(MjtObjBase::mjOBJ_JOINT, name)] as usize;
        let cases = [
            [0.1, 0.0, 0.5, -1.2],
            [-0.1, 0.2, 0.2, -1.6],
            [0.2, -0.2, 0.8, -1.0],
            [0.0, 0.1, -0.3, -1.9],
        ];
        for (side, prefix) in ["left-", "right-"].iter().enumerate() {
            let site = id(MjtObjBase::mjOBJ_SITE, &format!("{prefix}foot"));
            for [roll, yaw, pitch, knee] in cases {
                {
                    let qpos = data.qpos_mut();
                    qpos[0..7].copy_from_slice(&[0.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0]);
                    for (joint, value) in [
                        ("hip-roll", roll),
                        ("hip-yaw", yaw),
                        ("hip-pitch", pitch),
                        ("knee", knee),
                        ("tarsus", polynomial(&TARSUS_OF_KNEE, knee)),
                        ("shin", 0.0),
                        ("heel-spring", 0.0),
                        ("foot", STANDING_FOOT_JOINT),
                    ] {
                        qpos[joint_qpos(&format!("{prefix}{joint}"))] = value;
                    }
                }
                data.kinematics();
                let site_world = data.site_xpos()[site];
                let origin = HIP_ROLL_ORIGIN[side];
                let measured = [
                    site_world[0] - origin[0],
                    site_world[1] - origin[1],
                    site_world[2] - 2.0 - origin[2],
                ];
                let angles = LegAngles {
                    roll,
                    yaw,
                    pitch,
                    knee,
                };
                let fitted = foot_position(side, angles);
                for k in 0..3 {
                    assert!(
                        (fitted[k] - measured[k]).abs() < 2e-3,
                        "{prefix} {angles:?}: fitted {fitted:?} vs MuJoCo {measured:?}"
                    );
                }
                let back = leg_angles(side, measured, yaw);
                for (a, b) in [(back.roll, roll), (back.pitch, pitch), (back.knee, knee)] {
                    assert!(
                        (a - b).abs() < 1e-2,
                        "{prefix} inverse {back:?} vs {angles:?}"
                    );
                }
            }
        }
    }
}
