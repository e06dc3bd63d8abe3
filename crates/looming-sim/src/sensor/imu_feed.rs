//! The simulated IMU in the loop: sampled at its own rate while the
//! vehicle flies, and turned into each frame's rotation for the vision
//! pipeline.
//!
//! The flight loop records a sample at every IMU tick `offset + k / rate`
//! (s; not aligned with the frames) from the vehicle's true state
//! ([`crate::vehicle::Vehicle::imu_truth`]), with the IMU's noise and
//! bias ([`crate::imu`]). At each frame the camera asks for the frame's
//! [`FrameRotation`]: the gyro integrated since the previous frame
//! (`R_prev_curr`, [`integrate_gyro`]) and the logged attitude propagated
//! to the frame ([`attitude_at`]) — only samples up to the frame, as on
//! board. Samples no longer needed are dropped: the buffer stops growing
//! once warm.

use looming_vision::FrameRotation;

use super::gyro::{attitude_at, integrate_gyro, mean_accel_mps2};
use crate::imu::{Imu, ImuConfig, ImuError, ImuSample, ImuTruth};

/// An IMU sampled in the loop, and what it has logged since the last
/// frame.
#[derive(Debug, Clone)]
pub struct ImuFeed {
    imu: Imu,
    samples: Vec<ImuSample>,
    next_tick: f64,
    previous_frame_s: Option<f64>,
}

impl ImuFeed {
    /// A feed whose first tick is the last one at or before t = 0.
    pub fn new(config: ImuConfig) -> Result<Self, ImuError> {
        let imu = Imu::new(config)?;
        let mut next_tick = (-config.time_offset_s * config.rate_hz).floor();
        while config.time_offset_s + next_tick / config.rate_hz > 0.0 {
            next_tick -= 1.0;
        }
        Ok(Self {
            imu,
            samples: Vec::with_capacity(64),
            next_tick,
            previous_frame_s: None,
        })
    }

    /// Time of the next tick to record (s).
    pub fn next_time_s(&self) -> f64 {
        let config = self.imu.config();
        config.time_offset_s + self.next_tick / config.rate_hz
    }

    /// Records the tick at [`ImuFeed::next_time_s`] of an IMU sensing
    /// `truth` (the vehicle's state at that time).
    pub fn record(&mut self, truth: &ImuTruth) {
        let t_s = self.next_time_s();
        let sample = self.imu.sample(t_s, truth);
        self.samples.push(sample);
        self.next_tick += 1.0;
    }

    /// The mean measured vertical acceleration over `[from_s, to_s]`
    /// (m/s², up positive, with the accelerometer's bias and noise), after
    /// every tick up to `to_s` was recorded and with `from_s` no earlier
    /// than the last frame asked for ([`ImuFeed::frame_rotation`]); `None`
    /// when no sample covers it.
    pub fn mean_accel_mps2(&self, from_s: f64, to_s: f64) -> Option<f64> {
        mean_accel_mps2(&self.samples, from_s, to_s)
    }

    /// The rotation of the frame at `t_s` (after every tick up to `t_s` was
    /// recorded): gyro integrated since the previous frame asked, attitude
    /// propagated to `t_s`. Forgets the samples it no longer needs.
    pub fn frame_rotation(&mut self, t_s: f64) -> FrameRotation {
        let rotation = FrameRotation {
            attitude: attitude_at(&self.samples, t_s),
            since_previous: self
                .previous_frame_s
                .map(|from_s| integrate_gyro(&self.samples, from_s, t_s)),
        };
        // Keep the last sample at or before t_s: it holds into the next
        // interval.
        let keep_from = self
            .samples
            .iter()
            .rposition(|sample| sample.t_s <= t_s)
            .unwrap_or(0);
        self.samples.drain(..keep_from);
        self.previous_frame_s = Some(t_s);
        rotation
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::attitude::Attitude;

    /// Ticks keep their own clock across frames, and the buffer holds only
    /// what the next frame needs.
    #[test]
    fn ticks_at_their_rate_and_forgets_old_samples() {
        let mut feed = ImuFeed::new(ImuConfig {
            time_offset_s: 0.0013,
            ..ImuConfig::default()
        })
        .unwrap();
        assert!(feed.next_time_s() <= 0.0 && feed.next_time_s() > -0.005);
        let truth = ImuTruth {
            attitude: Attitude::LEVEL,
            body_rate_rad_per_s: [0.0, 0.0, 0.3],
            vertical_acceleration_mps2: 0.0,
        };
        let mut times = Vec::new();
        for frame in 0..30 {
            let t_s = frame as f64 / 30.0;
            while feed.next_time_s() <= t_s {
                times.push(feed.next_time_s());
                feed.record(&truth);
            }
            let rotation = feed.frame_rotation(t_s);
            assert!(rotation.attitude.is_some());
            assert_eq!(rotation.since_previous.is_some(), frame > 0);
            if let Some(since) = rotation.since_previous {
                // 0.3 rad/s about z for one frame interval.
                assert!((since.0[1][0] - (0.3f64 / 30.0).sin()).abs() < 1e-12);
            }
            assert!(feed.samples.len() <= 2, "{}", feed.samples.len());
        }
        for pair in times.windows(2) {
            assert!((pair[1] - pair[0] - 0.005).abs() < 1e-12);
        }
    }
}
