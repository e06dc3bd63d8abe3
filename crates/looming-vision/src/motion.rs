//! Camera rotations: what the pipeline needs to know of the camera's
//! attitude and of its rotation between two frames.
//!
//! **Axes.** Camera axes: `x` to the image's right, `y` to the image's
//! bottom, `z` along the optical axis (right-handed). The **level frame**
//! has its `z` pointing straight down and shares the camera's heading: a
//! level camera's axes are the level frame's.
//!
//! **Attitude** (the `imu.csv` contract): `R = Ry(pitch) · Rx(roll)` takes
//! a vector in camera axes into the level frame, `v_level = R v_cam`, with
//! `Rx(roll)` a rotation by `roll` about `x` and `Ry(pitch)` by `pitch`
//! about `y`, both right-handed (radians). So a positive roll turns the
//! optical axis towards `−y` of the level frame, a positive pitch towards
//! `+x`.
//!
//! **Rotation between frames.** `R_prev_curr` maps a vector in the current
//! frame's camera axes into the previous frame's: `v_prev = R_prev_curr
//! v_curr`. Gyro rates `ω` (rad/s, camera axes) integrate to it as the
//! product `∏ exp([ω]× dt)` over the interval, in time order
//! ([`Rotation3::from_rotation_vector`] of `ω dt`); from two attitudes it
//! is `R_prevᵀ · R_curr`.
//!
//! All rotations are plain row-major 3×3 matrices in `f64`: no heap, no
//! normalisation (products of a few dozen exact rotations stay orthonormal
//! to rounding).

/// A row-major 3×3 rotation matrix.
///
/// # Examples
///
/// ```
/// use looming_vision::Rotation3;
///
/// // A quarter turn about the optical axis takes the image's x to its y.
/// let r = Rotation3::from_rotation_vector([0.0, 0.0, core::f64::consts::FRAC_PI_2]);
/// let v = r.apply([1.0, 0.0, 0.0]);
/// assert!(v[0].abs() < 1e-15 && (v[1] - 1.0).abs() < 1e-15);
/// // Its transpose undoes it.
/// let back = r.transpose().apply(v);
/// assert!((back[0] - 1.0).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation3(pub [[f64; 3]; 3]);

/// Below this angle (rad) [`Rotation3::from_rotation_vector`] uses the
/// Taylor series of `sin θ / θ` and `(1 − cos θ) / θ²` (their truncation
/// error, θ⁴/120, is then below 1e-18).
const SMALL_ANGLE_RAD: f64 = 1e-4;

impl Rotation3 {
    /// The identity.
    pub const IDENTITY: Self = Self([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);

    /// The identity.
    pub fn identity() -> Self {
        Self::IDENTITY
    }

    /// The rotation by `|v|` radians about the axis `v / |v|` (Rodrigues):
    /// `exp([v]×) = I + (sin θ / θ) [v]× + ((1 − cos θ) / θ²) [v]×²`.
    pub fn from_rotation_vector(v: [f64; 3]) -> Self {
        let theta_sq = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        let theta = libm::sqrt(theta_sq);
        let (a, b) = if theta < SMALL_ANGLE_RAD {
            (1.0 - theta_sq / 6.0, 0.5 - theta_sq / 24.0)
        } else {
            (
                libm::sin(theta) / theta,
                (1.0 - libm::cos(theta)) / theta_sq,
            )
        };
        let [x, y, z] = v;
        // I + a K + b K², with K = [v]× and K² = v vᵀ − θ² I.
        Self([
            [
                1.0 + b * (x * x - theta_sq),
                -a * z + b * x * y,
                a * y + b * x * z,
            ],
            [
                a * z + b * x * y,
                1.0 + b * (y * y - theta_sq),
                -a * x + b * y * z,
            ],
            [
                -a * y + b * x * z,
                a * x + b * y * z,
                1.0 + b * (z * z - theta_sq),
            ],
        ])
    }

    /// The attitude `Ry(pitch) · Rx(roll)` (radians): takes camera axes
    /// into the level frame (see the module docs).
    pub fn from_roll_pitch(roll_rad: f64, pitch_rad: f64) -> Self {
        let (sr, cr) = (libm::sin(roll_rad), libm::cos(roll_rad));
        let (sp, cp) = (libm::sin(pitch_rad), libm::cos(pitch_rad));
        // Ry = [[cp, 0, sp], [0, 1, 0], [−sp, 0, cp]],
        // Rx = [[1, 0, 0], [0, cr, −sr], [0, sr, cr]].
        Self([
            [cp, sp * sr, sp * cr],
            [0.0, cr, -sr],
            [-sp, cp * sr, cp * cr],
        ])
    }

    /// The product `self · other` (apply `other` first).
    pub fn mul(&self, other: &Self) -> Self {
        let (a, b) = (&self.0, &other.0);
        let entry = |i: usize, j: usize| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        Self([
            [entry(0, 0), entry(0, 1), entry(0, 2)],
            [entry(1, 0), entry(1, 1), entry(1, 2)],
            [entry(2, 0), entry(2, 1), entry(2, 2)],
        ])
    }

    /// The transpose, which for a rotation is its inverse.
    pub fn transpose(&self) -> Self {
        let m = &self.0;
        Self([
            [m[0][0], m[1][0], m[2][0]],
            [m[0][1], m[1][1], m[2][1]],
            [m[0][2], m[1][2], m[2][2]],
        ])
    }

    /// The rotated vector `self · v`.
    pub fn apply(&self, v: [f64; 3]) -> [f64; 3] {
        let m = &self.0;
        [
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        ]
    }
}

impl Default for Rotation3 {
    /// The identity.
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// What is known of the camera's rotation at one frame, for
/// [`crate::Pipeline::process_rotated`].
///
/// # Examples
///
/// ```
/// use looming_vision::{FrameRotation, Rotation3};
///
/// // From the IMU's roll and pitch (rad) at the frame time: tilt
/// // correction, with the rotation between frames from the attitudes.
/// let rotation = FrameRotation {
///     attitude: Some(Rotation3::from_roll_pitch(0.05, -0.02)),
///     since_previous: None,
/// };
/// assert!(rotation.attitude.is_some());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameRotation {
    /// Attitude at this frame: takes camera axes into the level frame
    /// whose `z` points straight down (`R = Ry(pitch) · Rx(roll)`, the
    /// `imu.csv` contract). `None`: no absolute tilt correction.
    pub attitude: Option<Rotation3>,
    /// `R_prev_curr`: maps a vector in THIS frame's camera axes into the
    /// PREVIOUS frame's camera axes (the gyro integrated over the interval,
    /// `∏ exp([ω]× dt)`). `None`: taken from the attitude difference
    /// `R_prevᵀ · R_curr` when both frames have an attitude, else no
    /// rotation.
    pub since_previous: Option<Rotation3>,
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn assert_close(a: &Rotation3, b: &Rotation3, tolerance: f64) {
        for (row_a, row_b) in a.0.iter().zip(&b.0) {
            for (x, y) in row_a.iter().zip(row_b) {
                assert!((x - y).abs() <= tolerance, "{a:?}\n{b:?}");
            }
        }
    }

    #[test]
    fn roll_and_pitch_match_hand_computed_matrices() {
        let (c, s) = (libm::cos(0.3), libm::sin(0.3));
        // Roll alone: Rx.
        let rx = Rotation3([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]);
        assert_close(&Rotation3::from_roll_pitch(0.3, 0.0), &rx, 0.0);
        // Pitch alone: Ry.
        let ry = Rotation3([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]);
        assert_close(&Rotation3::from_roll_pitch(0.0, 0.3), &ry, 0.0);
        // Both: Ry(pitch) · Rx(roll), written out for roll = 0.3,
        // pitch = −0.2.
        let (cp, sp) = (libm::cos(-0.2), libm::sin(-0.2));
        let both = Rotation3([[cp, sp * s, sp * c], [0.0, c, -s], [-sp, cp * s, cp * c]]);
        assert_close(&Rotation3::from_roll_pitch(0.3, -0.2), &both, 1e-16);
        let ry_m = Rotation3([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]]);
        assert_close(&ry_m.mul(&rx), &both, 1e-16);
        // A positive pitch turns the optical axis towards the level +x.
        let axis = Rotation3::from_roll_pitch(0.0, 0.1).apply([0.0, 0.0, 1.0]);
        assert!(axis[0] > 0.0 && axis[2] > 0.0);
        // A positive roll turns it towards the level −y.
        let axis = Rotation3::from_roll_pitch(0.1, 0.0).apply([0.0, 0.0, 1.0]);
        assert!(axis[1] < 0.0);
    }

    #[test]
    fn rodrigues_matches_the_axis_rotations_and_the_small_angle_form() {
        let angle = 0.7;
        let (c, s) = (libm::cos(angle), libm::sin(angle));
        let rx = Rotation3::from_rotation_vector([angle, 0.0, 0.0]);
        assert_close(&rx, &Rotation3::from_roll_pitch(angle, 0.0), 1e-15);
        let rz = Rotation3::from_rotation_vector([0.0, 0.0, angle]);
        let expected = Rotation3([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]);
        assert_close(&rz, &expected, 1e-15);
        // Small angles: I + [v]× to first order, on both sides of the
        // series switch.
        for scale in [1e-6, 0.99e-4, 1.01e-4, 1e-3] {
            let v = [0.3 * scale, -0.5 * scale, 0.8 * scale];
            let r = Rotation3::from_rotation_vector(v);
            let first_order =
                Rotation3([[1.0, -v[2], v[1]], [v[2], 1.0, -v[0]], [-v[1], v[0], 1.0]]);
            // The second-order term is θ²/2 at most.
            assert_close(&r, &first_order, 0.6 * scale * scale);
        }
        assert_eq!(
            Rotation3::from_rotation_vector([0.0; 3]),
            Rotation3::identity()
        );
    }

    /// Below the series switch the series is the exact Rodrigues formula
    /// to rounding (its error is of order θ⁵).
    #[test]
    fn the_small_angle_series_is_rodrigues_to_rounding() {
        let theta = 0.99 * SMALL_ANGLE_RAD;
        let axis = [0.48, -0.6, 0.64];
        let v = axis.map(|c| theta * c);
        let (a, b) = (
            libm::sin(theta) / theta,
            (1.0 - libm::cos(theta)) / (theta * theta),
        );
        let k = [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]];
        let mut exact = Rotation3::IDENTITY;
        for i in 0..3 {
            for j in 0..3 {
                let k_squared: f64 = (0..3).map(|m| k[i][m] * k[m][j]).sum();
                exact.0[i][j] += a * k[i][j] + b * k_squared;
            }
        }
        assert_close(&Rotation3::from_rotation_vector(v), &exact, 1e-15);
    }

    proptest! {
        /// Rodrigues gives orthonormal matrices that rotate about their
        /// axis, continuous across the small-angle switch.
        #[test]
        fn rodrigues_is_a_rotation_about_its_axis(
            x in -2.0f64..2.0, y in -2.0f64..2.0, z in -2.0f64..2.0,
        ) {
            let r = Rotation3::from_rotation_vector([x, y, z]);
            let product = r.mul(&r.transpose());
            for (i, row) in product.0.iter().enumerate() {
                for (j, value) in row.iter().enumerate() {
                    let expected = if i == j { 1.0 } else { 0.0 };
                    prop_assert!((value - expected).abs() < 1e-14);
                }
            }
            let axis = r.apply([x, y, z]);
            prop_assert!((axis[0] - x).abs() < 1e-14 && (axis[1] - y).abs() < 1e-14);
            prop_assert!((axis[2] - z).abs() < 1e-14);
            // exp(v) · exp(−v) = I.
            let back = r.mul(&Rotation3::from_rotation_vector([-x, -y, -z]));
            for (i, row) in back.0.iter().enumerate() {
                for (j, value) in row.iter().enumerate() {
                    let expected = if i == j { 1.0 } else { 0.0 };
                    prop_assert!((value - expected).abs() < 1e-14);
                }
            }
        }
    }
}
