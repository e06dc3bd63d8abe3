//! The camera's attitude: roll, pitch and yaw, the rotation they make, and
//! the body rates of a changing attitude.
//!
//! Axes (the `imu.csv` contract): camera axes x to the image's right, y to
//! the image's bottom, z along the optical axis (right-handed). The world
//! frame is level with z pointing straight down; at zero attitude it
//! coincides with the camera axes (x along the image's right, y along its
//! bottom, z down).
//!
//! ```text
//!  the image (camera axes)                 side view, y out of the page
//!  ┌───────────────▶ x                     camera ●───────▶ x (world, level)
//!  │                                              │╲
//!  │       ⊙ principal point                      │θ╲  optical axis R·(0, 0, 1):
//!  │         z: the optical axis,                 │  ╲ pitch θ > 0 leans it
//!  ▼ y       into the scene                       ▼   ╲ towards +x
//!                                         world z (down)╲
//!                                       ═════════════════●═══ ground
//! ```
//!
//! The rotation `R` takes camera axes into the world frame:
//!
//! ```text
//! R = Rz(yaw) · Ry(pitch) · Rx(roll)
//! ```
//!
//! with the right-handed elementary rotations `Rx`, `Ry`, `Rz` about the
//! camera's x, y, z axes. Yaw, a heading about the vertical, is applied
//! last (on the left), so `Ry(pitch) · Rx(roll)` alone — the `imu.csv`
//! contract's attitude — takes camera axes into a level frame whose z
//! points straight down (the world frame turned by the yaw). A positive
//! roll turns the optical axis towards −y (the image's top), a positive
//! pitch towards +x (the image's right). Angles in radians.
//!
//! Body rates ω (rad/s, in camera axes) are those of a gyro strapped to
//! the camera: `[ω]× = Rᵀ · dR/dt`. For Euler-angle rates (φ̇, θ̇, ψ̇) of
//! roll φ, pitch θ and yaw ψ:
//!
//! ```text
//! ω_x = φ̇ − ψ̇ sin θ
//! ω_y = θ̇ cos φ + ψ̇ sin φ cos θ
//! ω_z = −θ̇ sin φ + ψ̇ cos φ cos θ
//! ```

/// A row-major 3×3 matrix.
pub type Matrix3 = [[f64; 3]; 3];

/// The 3×3 identity.
pub const IDENTITY: Matrix3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Roll, pitch and yaw of the camera, radians (see the module docs).
///
/// # Examples
///
/// ```
/// use looming_sim::attitude::{Attitude, apply};
///
/// // Pitched by 10°: the optical axis leans towards the image's right (+x).
/// let attitude = Attitude { pitch_rad: 10f64.to_radians(), ..Attitude::LEVEL };
/// let axis = apply(&attitude.camera_to_world(), [0.0, 0.0, 1.0]);
/// assert!((axis[0] - 10f64.to_radians().sin()).abs() < 1e-15);
/// assert!((axis[2] - 10f64.to_radians().cos()).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Attitude {
    /// Roll φ about the camera's x axis, rad.
    pub roll_rad: f64,
    /// Pitch θ about the y axis, rad.
    pub pitch_rad: f64,
    /// Yaw ψ about the vertical, rad (applied last, see the module docs).
    pub yaw_rad: f64,
}

/// Rates of change of roll, pitch and yaw, rad/s (not body rates).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AttitudeRates {
    /// dφ/dt, rad/s.
    pub roll_rad_per_s: f64,
    /// dθ/dt, rad/s.
    pub pitch_rad_per_s: f64,
    /// dψ/dt, rad/s.
    pub yaw_rad_per_s: f64,
}

impl Attitude {
    /// Camera axes aligned with the world: looking straight down.
    pub const LEVEL: Self = Self {
        roll_rad: 0.0,
        pitch_rad: 0.0,
        yaw_rad: 0.0,
    };

    /// Whether all three angles are exactly zero.
    pub fn is_level(&self) -> bool {
        self.roll_rad == 0.0 && self.pitch_rad == 0.0 && self.yaw_rad == 0.0
    }

    /// Whether all three angles are finite.
    pub fn is_finite(&self) -> bool {
        self.roll_rad.is_finite() && self.pitch_rad.is_finite() && self.yaw_rad.is_finite()
    }

    /// `R = Rz(yaw) · Ry(pitch) · Rx(roll)`: camera axes into the world frame.
    pub fn camera_to_world(&self) -> Matrix3 {
        mul(&rotation_z(self.yaw_rad), &self.tilt())
    }

    /// `Ry(pitch) · Rx(roll)`: camera axes into the level frame turned with
    /// the yaw (the `imu.csv` attitude).
    pub fn tilt(&self) -> Matrix3 {
        mul(&rotation_y(self.pitch_rad), &rotation_x(self.roll_rad))
    }

    /// The angles of a rotation `R` (camera axes into the world frame):
    /// the inverse of [`Self::camera_to_world`], pitch in [−π/2, π/2],
    /// roll and yaw in (−π, π]. At pitch ±π/2 (optical axis horizontal)
    /// roll and yaw are not separable; all of it goes to roll.
    pub fn from_camera_to_world(rotation: &Matrix3) -> Self {
        let pitch_rad = (-rotation[2][0]).clamp(-1.0, 1.0).asin();
        let (roll_rad, yaw_rad) = if rotation[2][0].abs() < 1.0 - 1e-12 {
            (
                rotation[2][1].atan2(rotation[2][2]),
                rotation[1][0].atan2(rotation[0][0]),
            )
        } else {
            ((-rotation[1][2]).atan2(rotation[1][1]), 0.0)
        };
        Self {
            roll_rad,
            pitch_rad,
            yaw_rad,
        }
    }

    /// Body rates in camera axes (rad/s) while the angles change at `rates`.
    pub fn body_rates(&self, rates: &AttitudeRates) -> [f64; 3] {
        let (sin_roll, cos_roll) = self.roll_rad.sin_cos();
        let (sin_pitch, cos_pitch) = self.pitch_rad.sin_cos();
        [
            rates.roll_rad_per_s - rates.yaw_rad_per_s * sin_pitch,
            rates.pitch_rad_per_s * cos_roll + rates.yaw_rad_per_s * sin_roll * cos_pitch,
            -rates.pitch_rad_per_s * sin_roll + rates.yaw_rad_per_s * cos_roll * cos_pitch,
        ]
    }
}

/// Right-handed rotation by `angle_rad` about x.
pub fn rotation_x(angle_rad: f64) -> Matrix3 {
    let (s, c) = angle_rad.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

/// Right-handed rotation by `angle_rad` about y.
pub fn rotation_y(angle_rad: f64) -> Matrix3 {
    let (s, c) = angle_rad.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

/// Right-handed rotation by `angle_rad` about z.
pub fn rotation_z(angle_rad: f64) -> Matrix3 {
    let (s, c) = angle_rad.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// Matrix product `a · b`.
pub fn mul(a: &Matrix3, b: &Matrix3) -> Matrix3 {
    let mut product = [[0.0; 3]; 3];
    for (row, out_row) in product.iter_mut().enumerate() {
        for (column, out) in out_row.iter_mut().enumerate() {
            *out = (0..3).map(|k| a[row][k] * b[k][column]).sum();
        }
    }
    product
}

/// Transpose (the inverse of a rotation).
pub fn transpose(a: &Matrix3) -> Matrix3 {
    let mut result = [[0.0; 3]; 3];
    for (row, values) in a.iter().enumerate() {
        for (column, value) in values.iter().enumerate() {
            result[column][row] = *value;
        }
    }
    result
}

/// `a · vector`.
pub fn apply(a: &Matrix3, vector: [f64; 3]) -> [f64; 3] {
    a.map(|row| row[0] * vector[0] + row[1] * vector[1] + row[2] * vector[2])
}

/// The rotation `exp([θ]×)` by the rotation vector `theta_rad` (axis times
/// angle, radians): Rodrigues' formula, a series near zero.
pub fn rotation_from_vector(theta_rad: [f64; 3]) -> Matrix3 {
    let [x, y, z] = theta_rad;
    let angle_sq = x * x + y * y + z * z;
    let angle = angle_sq.sqrt();
    // sin(a)/a and (1 − cos a)/a², with their series below 1e-4 rad.
    let (a, b) = if angle < 1e-4 {
        (1.0 - angle_sq / 6.0, 0.5 - angle_sq / 24.0)
    } else {
        (angle.sin() / angle, (1.0 - angle.cos()) / angle_sq)
    };
    let skew = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]];
    let skew_sq = mul(&skew, &skew);
    let mut result = IDENTITY;
    for row in 0..3 {
        for column in 0..3 {
            result[row][column] += a * skew[row][column] + b * skew_sq[row][column];
        }
    }
    result
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Largest absolute difference between two matrices' entries.
    pub(crate) fn max_difference(a: &Matrix3, b: &Matrix3) -> f64 {
        (0..9)
            .map(|index| (a[index / 3][index % 3] - b[index / 3][index % 3]).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn yaw_is_applied_after_the_tilt() {
        let attitude = Attitude {
            roll_rad: 0.1,
            pitch_rad: -0.2,
            yaw_rad: 0.7,
        };
        let expected = mul(&rotation_z(0.7), &mul(&rotation_y(-0.2), &rotation_x(0.1)));
        assert!(max_difference(&attitude.camera_to_world(), &expected) < 1e-15);
        // Roll leans the optical axis towards −y, i.e. the image's top.
        let rolled = Attitude {
            roll_rad: 0.1,
            ..Attitude::LEVEL
        };
        let axis = apply(&rolled.camera_to_world(), [0.0, 0.0, 1.0]);
        assert!(axis[1] < 0.0 && axis[0] == 0.0, "{axis:?}");
        assert!(Attitude::LEVEL.is_level() && !rolled.is_level());
    }

    /// `Rᵀ · dR/dt` (central differences) is the skew matrix of the body
    /// rates, over angles and rates in every combination of signs.
    #[test]
    fn body_rates_are_those_of_the_rotation() {
        let h = 1e-6;
        for (roll, pitch, yaw) in [(0.1, -0.2, 0.3), (-0.5, 0.4, -1.0), (0.0, 1.2, 2.0)] {
            let rates = AttitudeRates {
                roll_rad_per_s: 0.7,
                pitch_rad_per_s: -1.1,
                yaw_rad_per_s: 0.4,
            };
            let at = |dt: f64| {
                Attitude {
                    roll_rad: roll + rates.roll_rad_per_s * dt,
                    pitch_rad: pitch + rates.pitch_rad_per_s * dt,
                    yaw_rad: yaw + rates.yaw_rad_per_s * dt,
                }
                .camera_to_world()
            };
            let (up, down) = (at(h), at(-h));
            let mut derivative = [[0.0; 3]; 3];
            for row in 0..3 {
                for column in 0..3 {
                    derivative[row][column] = (up[row][column] - down[row][column]) / (2.0 * h);
                }
            }
            let skew = mul(&transpose(&at(0.0)), &derivative);
            let attitude = Attitude {
                roll_rad: roll,
                pitch_rad: pitch,
                yaw_rad: yaw,
            };
            let [x, y, z] = attitude.body_rates(&rates);
            let expected = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]];
            assert!(max_difference(&skew, &expected) < 1e-8, "{skew:?}");
        }
    }

    #[test]
    fn angles_come_back_from_the_rotation() {
        for (roll, pitch, yaw) in [
            (0.1, -0.2, 0.3),
            (-2.5, 1.2, -3.0),
            (0.0, 0.0, 0.0),
            (3.0, -0.05, 1.5),
        ] {
            let attitude = Attitude {
                roll_rad: roll,
                pitch_rad: pitch,
                yaw_rad: yaw,
            };
            let back = Attitude::from_camera_to_world(&attitude.camera_to_world());
            assert!((back.roll_rad - roll).abs() < 1e-12, "{back:?}");
            assert!((back.pitch_rad - pitch).abs() < 1e-12, "{back:?}");
            assert!((back.yaw_rad - yaw).abs() < 1e-12, "{back:?}");
        }
        // Gimbal lock: the rotation is still reproduced.
        let locked = Attitude {
            roll_rad: 0.4,
            pitch_rad: core::f64::consts::FRAC_PI_2,
            yaw_rad: 0.0,
        };
        let back = Attitude::from_camera_to_world(&locked.camera_to_world());
        assert!(max_difference(&back.camera_to_world(), &locked.camera_to_world()) < 1e-9);
    }

    #[test]
    fn rodrigues_matches_the_elementary_rotations_and_its_series() {
        for angle in [0.3, -1.2, 2.5] {
            assert!(
                max_difference(&rotation_from_vector([angle, 0.0, 0.0]), &rotation_x(angle))
                    < 1e-15
            );
            assert!(
                max_difference(&rotation_from_vector([0.0, angle, 0.0]), &rotation_y(angle))
                    < 1e-15
            );
            assert!(
                max_difference(&rotation_from_vector([0.0, 0.0, angle]), &rotation_z(angle))
                    < 1e-15
            );
        }
        // Either side of the series' threshold.
        let small = rotation_from_vector([0.99e-4, 0.0, 0.0]);
        assert!(max_difference(&small, &rotation_x(0.99e-4)) < 1e-16);
        let rotation = rotation_from_vector([0.2, -0.3, 0.5]);
        assert!(max_difference(&mul(&rotation, &transpose(&rotation)), &IDENTITY) < 1e-15);
    }
}
