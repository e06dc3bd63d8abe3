//! Integrating gyro samples over a frame interval into the rotation
//! between two frames, and propagating a logged attitude to a frame time.
//!
//! Model: the body rate ω (rad/s, camera axes) is linear between two
//! consecutive gyro samples, and the last sample's rate holds after it (up
//! to the frame: only samples up to the frame are needed, as on board);
//! the rotation over `[from_s, to_s]` is the time-ordered product
//! `R_prev_curr = ∏ exp([ω̄_i]× Δt_i)` over each sample interval's overlap
//! Δt_i with `[from_s, to_s]`, ω̄_i the mean rate over that overlap ([`looming_vision::Rotation3`]: `v_prev = R_prev_curr
//! v_curr`, since `dR/dt = R [ω]×`).
//!
//! [`mean_accel_mps2`] averages the accelerometer over the same pieces,
//! for an estimator fed the measured acceleration.
//!
//! This belongs next to [`looming_vision::FrameRotation`] (the CLI's
//! `imu.csv` reader needs the same): it lives here until it moves there.

use looming_vision::Rotation3;

use crate::imu::ImuSample;

/// `R_prev_curr` over `[from_s, to_s]` from `samples` (in time order; the
/// first should be at or before `from_s`). Time before the first sample is
/// not rotated.
///
/// # Examples
///
/// ```
/// use looming_sim::imu::ImuSample;
/// use looming_sim::sensor::integrate_gyro;
///
/// let sample = |t_s| ImuSample {
///     t_s, gyro_rad_per_s: [0.0, 0.0, 0.5], roll_rad: 0.0, pitch_rad: 0.0, accel_mps2: 0.0,
/// };
/// let samples: Vec<_> = (0..10).map(|k| sample(0.005 * k as f64 - 0.001)).collect();
/// let rotation = integrate_gyro(&samples, 0.0, 0.04);
/// // 0.5 rad/s about the optical axis for 40 ms: 20 mrad.
/// assert!((rotation.0[1][0] - 0.02f64.sin()).abs() < 1e-12);
/// ```
pub fn integrate_gyro(samples: &[ImuSample], from_s: f64, to_s: f64) -> Rotation3 {
    pieces(samples, from_s, to_s, |sample| sample.gyro_rad_per_s).fold(
        Rotation3::IDENTITY,
        |rotation, (overlap_s, mean_rate)| {
            let [x, y, z] = mean_rate.map(|value| value * overlap_s);
            rotation.mul(&Rotation3::from_rotation_vector([x, y, z]))
        },
    )
}

/// The mean vertical acceleration over `[from_s, to_s]` (m/s², up
/// positive) of the same piecewise-linear signal as the gyro's; `None` when
/// no sample covers any of it.
pub fn mean_accel_mps2(samples: &[ImuSample], from_s: f64, to_s: f64) -> Option<f64> {
    let (covered_s, integral) = pieces(samples, from_s, to_s, |sample| [sample.accel_mps2]).fold(
        (0.0, 0.0),
        |(covered_s, integral), (overlap_s, [mean])| {
            (covered_s + overlap_s, integral + mean * overlap_s)
        },
    );
    (covered_s > 0.0).then(|| integral / covered_s)
}

/// Each sample interval's overlap with `[from_s, to_s]` (s) and the mean
/// over it of `value`, linear between consecutive samples and held after
/// the last one, in time order.
fn pieces<const N: usize>(
    samples: &[ImuSample],
    from_s: f64,
    to_s: f64,
    value: impl Fn(&ImuSample) -> [f64; N],
) -> impl Iterator<Item = (f64, [f64; N])> {
    samples
        .iter()
        .enumerate()
        .filter_map(move |(index, sample)| {
            let next = samples.get(index + 1);
            let start_s = sample.t_s.max(from_s);
            let end_s = next.map_or(to_s, |next| next.t_s.min(to_s));
            let overlap_s = end_s - start_s;
            if overlap_s <= 0.0 {
                return None;
            }
            let mut mean = value(sample);
            // Mean of the linear signal over the overlap: its value at the middle.
            if let Some(next) = next.filter(|next| next.t_s > sample.t_s) {
                let weight = (0.5 * (start_s + end_s) - sample.t_s) / (next.t_s - sample.t_s);
                for (value, next_value) in mean.iter_mut().zip(value(next)) {
                    *value += weight * (next_value - *value);
                }
            }
            Some((overlap_s, mean))
        })
}

/// The attitude `Ry(pitch) · Rx(roll)` at `t_s` from the last sample at or
/// before it: its logged roll and pitch, turned on by its gyro rate over
/// the time since. `None` without such a sample.
pub fn attitude_at(samples: &[ImuSample], t_s: f64) -> Option<Rotation3> {
    let last = samples.iter().rev().find(|sample| sample.t_s <= t_s)?;
    let since_s = t_s - last.t_s;
    let [x, y, z] = last.gyro_rad_per_s;
    let turn = Rotation3::from_rotation_vector([x * since_s, y * since_s, z * since_s]);
    Some(Rotation3::from_roll_pitch(last.roll_rad, last.pitch_rad).mul(&turn))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::imu::{Imu, ImuConfig};
    use crate::trajectory::{Flight, Trajectory, Wobble};

    fn max_difference(a: &Rotation3, b: &Rotation3) -> f64 {
        (0..9)
            .map(|index| (a.0[index / 3][index % 3] - b.0[index / 3][index % 3]).abs())
            .fold(0.0, f64::max)
    }

    /// Over a ±5° wobble at 1.3/0.9 Hz, an ideal 200 Hz gyro not aligned
    /// with the frames integrates to `R_prevᵀ R_curr` of the true attitudes
    /// within the zero-order hold's error, and the propagated attitude is
    /// the true one within the same order.
    #[test]
    fn integrated_gyro_matches_the_attitude_change() {
        let flight = Flight {
            wobble: Wobble::with_amplitude(5f64.to_radians()),
            ..Flight::vertical(Trajectory::ConstantDivergence {
                height0_m: 3.0,
                divergence_per_s: -0.3,
            })
        };
        let mut imu = Imu::new(ImuConfig {
            time_offset_s: 0.0013,
            ..ImuConfig::default()
        })
        .unwrap();
        let samples: Vec<ImuSample> = imu
            .sample_times(0.0, 2.0)
            .unwrap()
            .map(|t_s| imu.sample(t_s, &flight.state_at(t_s).unwrap().imu_truth()))
            .collect();
        let attitude = |t_s: f64| {
            let a = flight.state_at(t_s).unwrap().attitude;
            Rotation3::from_roll_pitch(a.roll_rad, a.pitch_rad)
        };
        let mut worst: f64 = 0.0;
        let mut worst_attitude: f64 = 0.0;
        for frame in 0..59 {
            let (from_s, to_s) = (frame as f64 / 30.0, (frame + 1) as f64 / 30.0);
            // Only the samples up to the frame, as in the loop.
            let causal = &samples[..samples.partition_point(|sample| sample.t_s <= to_s)];
            let integrated = integrate_gyro(causal, from_s, to_s);
            let truth = attitude(from_s).transpose().mul(&attitude(to_s));
            worst = worst.max(max_difference(&integrated, &truth));
            let propagated = attitude_at(causal, to_s).unwrap();
            worst_attitude = worst_attitude.max(max_difference(&propagated, &attitude(to_s)));
        }
        eprintln!("integration error {worst}, attitude error {worst_attitude}");
        // Peak rate 0.71 rad/s, peak angular acceleration 5.8 rad/s²: the
        // last sample's hold (< 5 ms) is off by at most ~½·5.8·0.005²
        // = 7e-5 rad, linear interpolation between samples far less
        // (3e-6 with the sample after the frame too).
        assert!(worst < 1e-4, "integration error {worst}");
        assert!(worst_attitude < 1e-4, "attitude error {worst_attitude}");
        // And it is not trivially small: the rotation per frame is ~20 mrad.
        let one = integrate_gyro(&samples, 0.0, 1.0 / 30.0);
        assert!(max_difference(&one, &Rotation3::IDENTITY) > 5e-3);
    }

    /// The mean of a piecewise-linear accelerometer signal over an
    /// interval that starts and ends between samples, and the last sample
    /// held after it.
    #[test]
    fn mean_accel_is_that_of_the_linear_signal() {
        let sample = |t_s: f64, accel_mps2: f64| ImuSample {
            t_s,
            gyro_rad_per_s: [0.0; 3],
            roll_rad: 0.0,
            pitch_rad: 0.0,
            accel_mps2,
        };
        // accel = 10 t on [0, 0.02], then held at 0.2.
        let samples = [sample(0.0, 0.0), sample(0.01, 0.1), sample(0.02, 0.2)];
        let mean = mean_accel_mps2(&samples, 0.005, 0.015).unwrap();
        assert!((mean - 0.1).abs() < 1e-12, "{mean}");
        // [0.01, 0.03]: 0.15 on the first half, 0.2 held on the second.
        let mean = mean_accel_mps2(&samples, 0.01, 0.03).unwrap();
        assert!((mean - 0.175).abs() < 1e-12, "{mean}");
        assert_eq!(mean_accel_mps2(&samples[..0], 0.0, 0.01), None);
    }

    proptest::proptest! {
        /// About one fixed axis (rotations that commute), integrating over
        /// [a, b] then [b, c] is integrating over [a, c], wherever b falls
        /// between the samples, and the angle is the rate's integral.
        #[test]
        fn integration_composes_over_consecutive_intervals(
            speeds in proptest::collection::vec(-2.0f64..2.0, 12),
            axis in proptest::array::uniform3(-1.0f64..1.0),
            split in 0.0f64..1.0,
        ) {
            let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
            proptest::prop_assume!(norm > 0.1);
            let axis = axis.map(|value| value / norm);
            let rates: Vec<[f64; 3]> = speeds.iter().map(|speed| axis.map(|a| a * speed)).collect();
            let samples: Vec<ImuSample> = rates
                .iter()
                .enumerate()
                .map(|(k, rate)| ImuSample {
                    t_s: 0.005 * k as f64 - 0.002,
                    gyro_rad_per_s: *rate,
                    roll_rad: 0.0,
                    pitch_rad: 0.0,
                    accel_mps2: 0.0,
                })
                .collect();
            let (from_s, to_s) = (0.0, 0.05);
            let middle_s = from_s + split * (to_s - from_s);
            let whole = integrate_gyro(&samples, from_s, to_s);
            let parts = integrate_gyro(&samples, from_s, middle_s)
                .mul(&integrate_gyro(&samples, middle_s, to_s));
            proptest::prop_assert!(max_difference(&whole, &parts) < 1e-12);
            // The angle: the trapezoid integral of the speeds over [0, 0.05].
            let speed_at = |t_s: f64| {
                let position = (t_s + 0.002) / 0.005;
                let index = position.floor() as usize;
                speeds[index] + (position - index as f64) * (speeds[index + 1] - speeds[index])
            };
            let knots = [0.0, 0.003, 0.008, 0.013, 0.018, 0.023, 0.028, 0.033, 0.038, 0.043, 0.048, 0.05];
            let angle: f64 = knots
                .windows(2)
                .map(|pair| 0.5 * (speed_at(pair[0]) + speed_at(pair[1])) * (pair[1] - pair[0]))
                .sum();
            let expected = Rotation3::from_rotation_vector(axis.map(|a| a * angle));
            proptest::prop_assert!(max_difference(&whole, &expected) < 1e-12);
        }
    }
}
