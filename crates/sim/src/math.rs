//! Small rotation helpers. Quaternions are `[w, x, y, z]` (MuJoCo's order), unit length.

/// Hamilton product `a * b`.
pub fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// Rotation about the world z-axis by `angle` (rad).
pub fn quat_from_yaw(angle: f64) -> [f64; 4] {
    let half = 0.5 * angle;
    [half.cos(), 0.0, 0.0, half.sin()]
}

/// Quaternion of a rotation vector (axis times angle, rad).
pub fn quat_from_rotation_vector(v: [f64; 3]) -> [f64; 4] {
    let angle = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if angle < 1e-12 {
        return [1.0, 0.5 * v[0], 0.5 * v[1], 0.5 * v[2]];
    }
    let s = (0.5 * angle).sin() / angle;
    [(0.5 * angle).cos(), v[0] * s, v[1] * s, v[2] * s]
}

/// Normalises a quaternion to unit length.
pub fn quat_normalize(q: [f64; 4]) -> [f64; 4] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

/// Heading (yaw, rad in (-pi, pi]) of the body x-axis projected on the ground plane.
pub fn yaw_of(q: [f64; 4]) -> f64 {
    let [w, x, y, z] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// Rotates a world-frame vector into the heading frame (rotation by `-yaw` about z).
pub fn world_to_heading(v: [f64; 3], yaw: f64) -> [f64; 3] {
    let (s, c) = yaw.sin_cos();
    [c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]]
}

/// Cosine of the angle between the body z-axis and the world z-axis.
pub fn up_alignment(q: [f64; 4]) -> f64 {
    let [_, x, y, _] = q;
    1.0 - 2.0 * (x * x + y * y)
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let wrapped = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if wrapped <= -std::f64::consts::PI {
        wrapped + two_pi
    } else {
        wrapped
    }
}

/// Rotation matrix (row-major `m[row][col]`) of a unit quaternion: `world = m * body`.
pub fn quat_to_matrix(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [w, x, y, z] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// `m * v`.
pub fn mat_vec(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

/// `mᵀ * v` (the inverse rotation).
pub fn mat_t_vec(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|c| m[0][c] * v[0] + m[1][c] * v[1] + m[2][c] * v[2])
}

/// Roll and pitch (rad, intrinsic z-y-x convention: `q = yaw * pitch * roll`) of a quaternion.
pub fn roll_pitch_of(q: [f64; 4]) -> (f64, f64) {
    let m = quat_to_matrix(q);
    (m[2][1].atan2(m[2][2]), (-m[2][0]).clamp(-1.0, 1.0).asin())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_is_removed_from_a_yawed_quaternion() {
        let yaw = 1.2;
        let tilt = quat_from_rotation_vector([0.1, -0.05, 0.0]);
        let q = quat_mul(quat_from_yaw(yaw), tilt);
        assert!((yaw_of(q) - yaw).abs() < 0.02);
        let without = quat_mul(quat_from_yaw(-yaw_of(q)), q);
        assert!(yaw_of(without).abs() < 1e-9);
    }

    #[test]
    fn world_velocity_along_heading_is_forward() {
        let yaw: f64 = 0.7;
        let v = [yaw.cos() * 2.0, yaw.sin() * 2.0, 0.0];
        let h = world_to_heading(v, yaw);
        assert!((h[0] - 2.0).abs() < 1e-12 && h[1].abs() < 1e-12);
    }

    #[test]
    fn wrap_angle_stays_in_range() {
        for a in [-10.0, -3.2, 0.0, 3.2, 10.0] {
            let w = wrap_angle(a);
            assert!(w > -std::f64::consts::PI && w <= std::f64::consts::PI);
            assert!(
                ((w - a) / std::f64::consts::TAU).fract().abs() < 1e-9
                    || ((w - a) / std::f64::consts::TAU).fract().abs() > 1.0 - 1e-9
            );
        }
    }
}
