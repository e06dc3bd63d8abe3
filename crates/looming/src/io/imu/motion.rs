//! What the IMU log says about each frame interval `[t_prev, t_curr]`.
//!
//! The log's samples are joined by straight lines: rates, angles and
//! acceleration are linear in time between two rows (and interpolated so at
//! the interval's ends). For an interval this gives:
//!
//! - **attitude** at `t_curr`: roll and pitch interpolated (the shorter way
//!   round for an angle that wraps at ±π);
//! - **rotation** `R_prev_curr` from the gyro, which takes vectors in the
//!   current frame's camera axes into the previous frame's (a fixed
//!   direction seen along `f_curr` now was seen along `R_prev_curr · f_curr`
//!   before; see [`looming_vision::FrameRotation`]): `dR/dt = R·[ω]×` integrated piece
//!   by piece over the samples inside the interval, a piece of length h
//!   from rate `a` to rate `b` turning by the rotation vector
//!   `h(a + b)/2 + h²/12 (a × b)` — exact when the axis is fixed (a constant
//!   rate, a one-axis turn), with the third-order coning correction
//!   otherwise. Without gyro columns the vision pipeline takes the rotation
//!   from the two frames' attitudes (the yaw then taken as unchanged);
//! - **mean acceleration** `(1/Δt)∫ accel dt` over the interval (m/s², up
//!   positive): exact for the piecewise-linear signal.
//!
//! Every time asked about must lie within the log (its first to its last
//! row); otherwise the error says which times the log covers.

use anyhow::{Result, bail};
use looming_vision::{FrameRotation, Rotation3};

use super::{Attitude, ImuLog, ImuSample};

/// The IMU's account of one frame interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameMotion {
    /// The camera's attitude at the later frame, when the log has roll and
    /// pitch.
    pub attitude: Option<Attitude>,
    /// `R_prev_curr` from the gyro (see the module docs); `None` without
    /// gyro columns.
    pub rotation_prev_curr: Option<Rotation3>,
    /// Time-weighted mean vertical acceleration over the interval (m/s², up
    /// positive, gravity removed).
    pub mean_accel_mps2: f64,
}

impl ImuLog {
    /// Fails unless the log covers `t_s` (its first row ≤ t ≤ its last).
    pub fn check_covers(&self, t_s: f64) -> Result<()> {
        let (first_s, last_s) = self.span_s();
        if !(first_s <= t_s && t_s <= last_s) {
            bail!(
                "{} covers t = {first_s} s to {last_s} s, not this frame's t = {t_s} s",
                self.name
            );
        }
        Ok(())
    }

    /// The attitude at `t_s`, when the log has roll and pitch.
    pub fn attitude_at(&self, t_s: f64) -> Result<Option<Attitude>> {
        self.check_covers(t_s)?;
        Ok(self.has_attitude.then(|| self.interpolate(t_s).attitude))
    }

    /// The motion over the frame interval `[t_prev_s, t_curr_s]` (see the
    /// module docs).
    pub fn frame_motion(&self, t_prev_s: f64, t_curr_s: f64) -> Result<FrameMotion> {
        self.check_covers(t_prev_s)?;
        self.check_covers(t_curr_s)?;
        if t_curr_s <= t_prev_s {
            bail!("frame times {t_prev_s} s then {t_curr_s} s do not increase");
        }
        let start = self.interpolate(t_prev_s);
        let end = self.interpolate(t_curr_s);
        // The pieces: from t_prev through every row strictly inside the
        // interval to t_curr.
        let first_inside = self
            .samples
            .partition_point(|sample| sample.t_s <= t_prev_s);
        let inside = self.samples[first_inside..]
            .iter()
            .take_while(|sample| sample.t_s < t_curr_s);
        let mut rotation = Rotation3::IDENTITY;
        let mut accel_integral = 0.0;
        let mut piece_start = start;
        for piece_end in inside.chain(std::iter::once(&end)) {
            let duration_s = piece_end.t_s - piece_start.t_s;
            accel_integral += duration_s * (piece_start.accel_mps2 + piece_end.accel_mps2) / 2.0;
            if self.has_gyro {
                let turn = piece_rotation(piece_start.gyro_radps, piece_end.gyro_radps, duration_s);
                rotation = rotation.mul(&Rotation3::from_rotation_vector(turn));
            }
            piece_start = *piece_end;
        }
        Ok(FrameMotion {
            attitude: self.has_attitude.then_some(end.attitude),
            rotation_prev_curr: self.has_gyro.then_some(rotation),
            mean_accel_mps2: accel_integral / (t_curr_s - t_prev_s),
        })
    }

    /// What the vision pipeline needs at the frame at `t_s` whose previous
    /// frame was at `previous_t_s` (`None` for the first frame: its
    /// attitude only).
    pub fn frame_rotation(&self, previous_t_s: Option<f64>, t_s: f64) -> Result<FrameRotation> {
        match previous_t_s {
            Some(previous_t_s) => Ok(self.frame_motion(previous_t_s, t_s)?.frame_rotation()),
            None => Ok(FrameRotation {
                attitude: self
                    .attitude_at(t_s)?
                    .map(|attitude| attitude.level_from_camera()),
                since_previous: None,
            }),
        }
    }

    /// The log at `t_s` (within it), linearly interpolated between rows.
    fn interpolate(&self, t_s: f64) -> ImuSample {
        // The row pair [i, i + 1] with t_i ≤ t ≤ t_(i+1); at least two rows.
        let after = self.samples.partition_point(|sample| sample.t_s <= t_s);
        let index = after.clamp(1, self.samples.len() - 1) - 1;
        let (a, b) = (&self.samples[index], &self.samples[index + 1]);
        let fraction = (t_s - a.t_s) / (b.t_s - a.t_s);
        let linear = |from: f64, to: f64| from + fraction * (to - from);
        let angle = |from: f64, to: f64| from + fraction * wrap_angle(to - from);
        ImuSample {
            t_s,
            gyro_radps: [0, 1, 2].map(|axis| linear(a.gyro_radps[axis], b.gyro_radps[axis])),
            attitude: Attitude {
                roll_rad: angle(a.attitude.roll_rad, b.attitude.roll_rad),
                pitch_rad: angle(a.attitude.pitch_rad, b.attitude.pitch_rad),
            },
            accel_mps2: linear(a.accel_mps2, b.accel_mps2),
        }
    }
}

impl FrameMotion {
    /// What the vision pipeline needs of this interval's later frame.
    pub fn frame_rotation(&self) -> FrameRotation {
        FrameRotation {
            attitude: self.attitude.map(|attitude| attitude.level_from_camera()),
            since_previous: self.rotation_prev_curr,
        }
    }
}

/// `a × b`.
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The rotation vector of a piece of `duration_s` over which the body rate
/// goes linearly from `from_radps` to `to_radps`: `h(a + b)/2 + h²/12 (a × b)`.
fn piece_rotation(from_radps: [f64; 3], to_radps: [f64; 3], duration_s: f64) -> [f64; 3] {
    let coning = cross(from_radps, to_radps);
    [0, 1, 2].map(|axis| {
        duration_s * (from_radps[axis] + to_radps[axis]) / 2.0
            + duration_s * duration_s / 12.0 * coning[axis]
    })
}

/// `angle_rad` wrapped into (−π, π].
fn wrap_angle(angle_rad: f64) -> f64 {
    let wrapped = angle_rad.rem_euclid(std::f64::consts::TAU);
    if wrapped > std::f64::consts::PI {
        wrapped - std::f64::consts::TAU
    } else {
        wrapped
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A log sampled at `rate_hz` from `start_s` for `duration_s`, the
    /// columns given by `gyro`, `attitude` and `accel` as functions of t.
    fn log(
        rate_hz: f64,
        start_s: f64,
        duration_s: f64,
        gyro: Option<&dyn Fn(f64) -> [f64; 3]>,
        attitude: Option<&dyn Fn(f64) -> Attitude>,
        accel: &dyn Fn(f64) -> f64,
    ) -> ImuLog {
        let count = (duration_s * rate_hz).ceil() as usize + 1;
        let samples = (0..count)
            .map(|index| {
                let t_s = start_s + index as f64 / rate_hz;
                ImuSample {
                    t_s,
                    gyro_radps: gyro.map_or([0.0; 3], |gyro| gyro(t_s)),
                    attitude: attitude.map_or(
                        Attitude {
                            roll_rad: 0.0,
                            pitch_rad: 0.0,
                        },
                        |attitude| attitude(t_s),
                    ),
                    accel_mps2: accel(t_s),
                }
            })
            .collect();
        ImuLog {
            name: String::from("imu.csv"),
            samples,
            has_gyro: gyro.is_some(),
            has_attitude: attitude.is_some(),
        }
    }

    fn max_difference(a: &Rotation3, b: &Rotation3) -> f64 {
        a.0.iter()
            .flatten()
            .zip(b.0.iter().flatten())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    /// Reference: `dR/dt = R·[ω(t)]×` by 20 000 midpoint steps per frame
    /// interval, ω linear between the log's rows.
    fn reference_rotation(log: &ImuLog, t_prev_s: f64, t_curr_s: f64) -> Rotation3 {
        let steps = 20_000;
        let step_s = (t_curr_s - t_prev_s) / steps as f64;
        let mut rotation = Rotation3::IDENTITY;
        for step in 0..steps {
            let rate = log
                .interpolate(t_prev_s + (step as f64 + 0.5) * step_s)
                .gyro_radps;
            rotation = rotation.mul(&Rotation3::from_rotation_vector(rate.map(|r| r * step_s)));
        }
        rotation
    }

    #[test]
    fn constant_rate_turns_by_rate_times_interval() {
        // 200 Hz IMU starting 1.3 ms off the frames' grid, 30 fps frames.
        let rate = [0.3, -0.2, 0.5];
        let log = log(200.0, -0.0013, 1.0, Some(&|_| rate), None, &|_| 0.0);
        let (t_prev_s, t_curr_s) = (0.1, 0.1 + 1.0 / 30.0);
        let motion = log.frame_motion(t_prev_s, t_curr_s).unwrap();
        let dt_s = t_curr_s - t_prev_s;
        let expected = Rotation3::from_rotation_vector(rate.map(|r| r * dt_s));
        let rotation = motion.rotation_prev_curr.unwrap();
        assert!(max_difference(&rotation, &expected) < 1e-14);
        // The angle from the trace: 1 + 2 cos θ.
        let trace = rotation.0[0][0] + rotation.0[1][1] + rotation.0[2][2];
        let angle_rad = ((trace - 1.0) / 2.0).acos();
        let speed = rate.iter().map(|r| r * r).sum::<f64>().sqrt();
        assert!((angle_rad - speed * dt_s).abs() < 1e-9);
        assert_eq!(motion.attitude, None);
        assert_eq!(
            motion.frame_rotation(),
            FrameRotation {
                attitude: None,
                since_previous: Some(rotation)
            }
        );
    }

    #[test]
    fn varying_rates_match_a_fine_integration() {
        // Non-commuting, fast-changing rates (coning): 250 Hz IMU. Measured
        // error 6e-13 and 8e-13; without the coning term h²/12 (a × b) it is
        // 1.3e-7.
        let gyro = |t: f64| {
            [
                0.8 * (9.0 * t).sin(),
                0.6 * (7.0 * t).cos(),
                0.3 + 0.4 * (5.0 * t).sin(),
            ]
        };
        let log = log(250.0, 0.0007, 2.0, Some(&gyro), None, &|_| 0.0);
        for (t_prev_s, t_curr_s) in [(0.2, 0.2 + 1.0 / 30.0), (1.0013, 1.0513)] {
            let rotation = log
                .frame_motion(t_prev_s, t_curr_s)
                .unwrap()
                .rotation_prev_curr
                .unwrap();
            let reference = reference_rotation(&log, t_prev_s, t_curr_s);
            let error = max_difference(&rotation, &reference);
            assert!(error < 1e-11, "error {error:e}");
        }
    }

    #[test]
    fn linear_accel_has_the_midpoint_mean() {
        let log = log(333.0, 0.0021, 1.0, None, None, &|t| 0.4 - 1.5 * t);
        for (t_prev_s, t_curr_s) in [(0.1, 0.1 + 1.0 / 30.0), (0.5, 0.5004), (0.01, 0.99)] {
            let motion = log.frame_motion(t_prev_s, t_curr_s).unwrap();
            let expected = 0.4 - 1.5 * (t_prev_s + t_curr_s) / 2.0;
            assert!((motion.mean_accel_mps2 - expected).abs() < 1e-12);
            assert_eq!(motion.rotation_prev_curr, None);
        }
    }

    #[test]
    fn attitude_alone_gives_the_attitude_and_no_gyro_rotation() {
        // Roll only, at 0.6 rad/s: the camera turns about its x axis.
        let log = log(
            100.0,
            0.0,
            1.0,
            None,
            Some(&|t| Attitude {
                roll_rad: 0.6 * t - 0.1,
                pitch_rad: 0.0,
            }),
            &|_| 0.0,
        );
        let motion = log.frame_motion(0.2, 0.25).unwrap();
        assert_eq!(motion.rotation_prev_curr, None);
        let attitude = motion.attitude.unwrap();
        assert!((attitude.roll_rad - (0.6 * 0.25 - 0.1)).abs() < 1e-14);
        assert_eq!(log.attitude_at(0.25).unwrap(), Some(attitude));
        let expected = Rotation3::from_roll_pitch(attitude.roll_rad, 0.0);
        assert_eq!(motion.frame_rotation().attitude, Some(expected));
    }

    #[test]
    fn roll_interpolates_the_short_way_across_pi() {
        let mut log = log(
            1.0,
            0.0,
            1.0,
            None,
            Some(&|_| Attitude {
                roll_rad: 0.0,
                pitch_rad: 0.0,
            }),
            &|_| 0.0,
        );
        log.samples[0].attitude.roll_rad = 3.1;
        log.samples[1].attitude.roll_rad = -3.1;
        let roll = log.attitude_at(0.5).unwrap().unwrap().roll_rad;
        let expected = 3.1 + (std::f64::consts::TAU - 6.2) / 2.0;
        assert!((roll - expected).abs() < 1e-12, "{roll}");
    }

    #[test]
    fn times_outside_the_log_are_refused() {
        let log = log(100.0, 0.5, 1.0, None, None, &|_| 0.0);
        let error = format!("{:#}", log.frame_motion(1.45, 1.6).unwrap_err());
        assert!(
            error.contains("imu.csv covers t = 0.5 s to 1.5 s") && error.contains("t = 1.6 s"),
            "{error}"
        );
        assert!(log.attitude_at(0.49).is_err());
        assert!(log.frame_motion(0.5, 1.5).is_ok(), "the ends are covered");
    }

    proptest! {
        /// IMU faster than the frames and not aligned with them: a constant
        /// rate turns by exactly rate × Δt, a linear acceleration has its
        /// midpoint value as mean, linear angles interpolate exactly.
        #[test]
        fn exact_on_constant_rates_and_linear_signals(
            imu_rate_hz in 60.0..1000.0_f64,
            imu_offset_s in 0.0..0.02_f64,
            frame_rate_hz in 10.0..120.0_f64,
            frame_index in 1..20_usize,
            rate in proptest::array::uniform3(-3.0..3.0_f64),
            accel in proptest::array::uniform2(-5.0..5.0_f64),
            attitude in proptest::array::uniform4(-0.5..0.5_f64),
        ) {
            let accel_of = move |t: f64| accel[0] + accel[1] * t;
            let attitude_of = move |t: f64| Attitude {
                roll_rad: attitude[0] + attitude[1] * t,
                pitch_rad: attitude[2] + attitude[3] * t,
            };
            let log = log(
                imu_rate_hz,
                -imu_offset_s,
                2.0,
                Some(&move |_| rate),
                Some(&attitude_of),
                &accel_of,
            );
            let t_prev_s = frame_index as f64 / frame_rate_hz;
            let t_curr_s = (frame_index + 1) as f64 / frame_rate_hz;
            let motion = log.frame_motion(t_prev_s, t_curr_s).unwrap();
            let dt_s = t_curr_s - t_prev_s;
            let expected = Rotation3::from_rotation_vector(rate.map(|r| r * dt_s));
            prop_assert!(max_difference(&motion.rotation_prev_curr.unwrap(), &expected) < 1e-12);
            let mean = accel_of((t_prev_s + t_curr_s) / 2.0);
            prop_assert!((motion.mean_accel_mps2 - mean).abs() < 1e-11);
            let at = motion.attitude.unwrap();
            let want = attitude_of(t_curr_s);
            prop_assert!((at.roll_rad - want.roll_rad).abs() < 1e-12);
            prop_assert!((at.pitch_rad - want.pitch_rad).abs() < 1e-12);
        }
    }
}
