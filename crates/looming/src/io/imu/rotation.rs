//! Plain 3×3 rotation matrices (`[[f64; 3]; 3]`, row-major) for the IMU
//! integration: products, the exponential map (Rodrigues' formula) and the
//! elementary rotations of the attitude convention.
//!
//! A matrix `R_a_b` takes vectors in axes `b` into axes `a`: `v_a = R_a_b · v_b`.
//! Angles are in radians.

/// A 3×3 matrix, row-major.
pub type Matrix3 = [[f64; 3]; 3];

/// The identity.
pub const IDENTITY: Matrix3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Below this angle (rad) the exponential map uses its Taylor series.
const SMALL_ANGLE_RAD: f64 = 1e-4;

/// The product `a · b`.
pub fn multiply(a: &Matrix3, b: &Matrix3) -> Matrix3 {
    let mut product = [[0.0; 3]; 3];
    for (row, a_row) in product.iter_mut().zip(a) {
        for (column, cell) in row.iter_mut().enumerate() {
            *cell = a_row[0] * b[0][column] + a_row[1] * b[1][column] + a_row[2] * b[2][column];
        }
    }
    product
}

/// The transpose (the inverse of a rotation).
pub fn transpose(a: &Matrix3) -> Matrix3 {
    let mut transposed = [[0.0; 3]; 3];
    for (row_index, row) in a.iter().enumerate() {
        for (column_index, &value) in row.iter().enumerate() {
            transposed[column_index][row_index] = value;
        }
    }
    transposed
}

/// The cross product `a × b`.
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The rotation by the rotation vector `phi_rad` (axis × angle):
/// `exp([φ]×) = I + sin θ/θ [φ]× + (1 − cos θ)/θ² [φ]×²`, θ = |φ|.
pub fn exp_rotation(phi_rad: [f64; 3]) -> Matrix3 {
    let [x, y, z] = phi_rad;
    let angle_squared = x * x + y * y + z * z;
    let angle_rad = angle_squared.sqrt();
    let (sin_term, cos_term) = if angle_rad < SMALL_ANGLE_RAD {
        (1.0 - angle_squared / 6.0, 0.5 - angle_squared / 24.0)
    } else {
        (
            angle_rad.sin() / angle_rad,
            (1.0 - angle_rad.cos()) / angle_squared,
        )
    };
    let skew = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]];
    let skew_squared = multiply(&skew, &skew);
    let mut rotation = IDENTITY;
    for (row_index, row) in rotation.iter_mut().enumerate() {
        for (column_index, cell) in row.iter_mut().enumerate() {
            *cell += sin_term * skew[row_index][column_index]
                + cos_term * skew_squared[row_index][column_index];
        }
    }
    rotation
}

/// The rotation about x by `angle_rad` (right-handed).
pub fn rotation_x(angle_rad: f64) -> Matrix3 {
    let (sin, cos) = angle_rad.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, cos, -sin], [0.0, sin, cos]]
}

/// The rotation about y by `angle_rad` (right-handed).
pub fn rotation_y(angle_rad: f64) -> Matrix3 {
    let (sin, cos) = angle_rad.sin_cos();
    [[cos, 0.0, sin], [0.0, 1.0, 0.0], [-sin, 0.0, cos]]
}

/// The angle of a rotation (rad, 0..=π), from its trace.
pub fn angle_rad(rotation: &Matrix3) -> f64 {
    let trace = rotation[0][0] + rotation[1][1] + rotation[2][2];
    ((trace - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn max_difference(a: &Matrix3, b: &Matrix3) -> f64 {
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn exp_of_axis_vectors_is_the_elementary_rotation() {
        for angle in [0.0, 1e-6, 1e-3, 0.4, -2.5] {
            assert!(max_difference(&exp_rotation([angle, 0.0, 0.0]), &rotation_x(angle)) < 1e-15);
            assert!(max_difference(&exp_rotation([0.0, angle, 0.0]), &rotation_y(angle)) < 1e-15);
        }
    }

    #[test]
    fn exp_is_orthonormal_with_the_vector_length_as_angle() {
        for phi in [[0.3, -0.2, 0.5], [1e-5, 2e-5, -1e-5], [0.0, 0.0, 3.0]] {
            let rotation = exp_rotation(phi);
            let gram = multiply(&transpose(&rotation), &rotation);
            assert!(max_difference(&gram, &IDENTITY) < 1e-15);
            let length = phi.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!((angle_rad(&rotation) - length).abs() < 1e-8, "{phi:?}");
            // The axis is unchanged.
            let axis = rotation
                .iter()
                .map(|row| row[0] * phi[0] + row[1] * phi[1] + row[2] * phi[2])
                .collect::<Vec<_>>();
            for (rotated, original) in axis.iter().zip(phi) {
                assert!((rotated - original).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn cross_follows_the_right_hand() {
        assert_eq!(cross([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]);
        assert_eq!(cross([0.0, 1.0, 0.0], [1.0, 0.0, 0.0]), [0.0, 0.0, -1.0]);
    }
}
