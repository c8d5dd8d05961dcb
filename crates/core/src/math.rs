//! Math type aliases, in one place.

/// A 3-vector of `f64` (positions, velocities, Euler angles).
pub type Vec3 = nalgebra::Vector3<f64>;
/// A 3×3 matrix of `f64`.
pub type Mat3 = nalgebra::Matrix3<f64>;

/// `world_from_body` for Euler angles `(roll, pitch, yaw)`:
/// `Rz(yaw)·Ry(pitch)·Rx(roll)`.
pub fn world_from_body(rotation: &Vec3) -> Mat3 {
    let (sf, cf) = rotation.x.sin_cos();
    let (st, ct) = rotation.y.sin_cos();
    let (sp, cp) = rotation.z.sin_cos();
    Mat3::new(
        cp * ct,
        cp * st * sf - sp * cf,
        cp * st * cf + sp * sf,
        sp * ct,
        sp * st * sf + cp * cf,
        sp * st * cf - cp * sf,
        -st,
        ct * sf,
        ct * cf,
    )
}

/// Converts to the vector type of parry3d.
pub fn to_parry(v: &Vec3) -> parry3d_f64::math::Vector {
    parry3d_f64::math::Vector::new(v.x, v.y, v.z)
}

/// Converts from the vector type of parry3d.
pub fn from_parry(v: parry3d_f64::math::Vector) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_quarter_turn_maps_body_forward_to_north() {
        let r = world_from_body(&Vec3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        let forward = r * Vec3::x();
        assert!((forward - Vec3::y()).norm() < 1e-12);
    }

    #[test]
    fn rotation_is_orthonormal() {
        let r = world_from_body(&Vec3::new(0.3, -0.7, 2.1));
        assert!((r.transpose() * r - Mat3::identity()).norm() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
    }
}
