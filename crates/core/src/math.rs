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

/// The derivatives of [`world_from_body`] with respect to roll, pitch and
/// yaw, in that order.
pub fn world_from_body_derivatives(rotation: &Vec3) -> [Mat3; 3] {
    let (sf, cf) = rotation.x.sin_cos();
    let (st, ct) = rotation.y.sin_cos();
    let (sp, cp) = rotation.z.sin_cos();
    let rx = Mat3::new(1.0, 0.0, 0.0, 0.0, cf, -sf, 0.0, sf, cf);
    let ry = Mat3::new(ct, 0.0, st, 0.0, 1.0, 0.0, -st, 0.0, ct);
    let rz = Mat3::new(cp, -sp, 0.0, sp, cp, 0.0, 0.0, 0.0, 1.0);
    let drx = Mat3::new(0.0, 0.0, 0.0, 0.0, -sf, -cf, 0.0, cf, -sf);
    let dry = Mat3::new(-st, 0.0, ct, 0.0, 0.0, 0.0, -ct, 0.0, -st);
    let drz = Mat3::new(-sp, -cp, 0.0, cp, -sp, 0.0, 0.0, 0.0, 0.0);
    [rz * ry * drx, rz * dry * rx, drz * ry * rx]
}

/// The larger of `a` and `b`, NaN when either is NaN (`f64::max` returns
/// the other number and so hides a NaN). For gaps and violations, where a
/// NaN must never look like 0 or pass a tolerance.
pub fn max_or_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// Converts to the vector type of parry3d.
pub fn to_parry(v: &Vec3) -> parry3d_f64::math::Vector {
    parry3d_f64::math::Vector::new(v.x, v.y, v.z)
}

/// Converts from the vector type of parry3d.
pub fn from_parry(v: parry3d_f64::math::Vector) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// A pseudo-random stream of numbers in [0, 1) from `seed` (a 64-bit
/// LCG, Knuth's MMIX constants), for tests that want many reproducible
/// cases without a dependency.
#[cfg(test)]
pub(crate) fn test_unit_stream(seed: u64) -> impl FnMut() -> f64 {
    let mut x = seed;
    move || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_derivatives_match_finite_differences() {
        let e = Vec3::new(0.3, -0.4, 1.1);
        let d = world_from_body_derivatives(&e);
        for k in 0..3 {
            let mut a = e;
            let mut b = e;
            a[k] += 1e-6;
            b[k] -= 1e-6;
            let fd = (world_from_body(&a) - world_from_body(&b)) / 2e-6;
            assert!((fd - d[k]).amax() < 1e-8, "{k}: {fd} vs {}", d[k]);
        }
    }

    #[test]
    fn yaw_quarter_turn_maps_body_forward_to_north() {
        let r = world_from_body(&Vec3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        let forward = r * Vec3::x();
        assert!((forward - Vec3::y()).norm() < 1e-12);
    }

    #[test]
    fn max_or_nan_propagates_nan_from_either_side() {
        assert!(max_or_nan(f64::NAN, 1.0).is_nan());
        assert!(max_or_nan(1.0, f64::NAN).is_nan());
        assert_eq!(max_or_nan(1.0, 2.0), 2.0);
        assert_eq!(max_or_nan(-0.5, f64::NEG_INFINITY), -0.5);
    }

    #[test]
    fn rotation_is_orthonormal() {
        let r = world_from_body(&Vec3::new(0.3, -0.7, 2.1));
        assert!((r.transpose() * r - Mat3::identity()).norm() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
    }
}
