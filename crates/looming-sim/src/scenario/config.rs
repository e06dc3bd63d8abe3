//! The scenario's fields, as read from TOML.

use serde::{Deserialize, Serialize};

pub use super::convention::DivergenceConvention;
pub use crate::imu::ImuConfig;
pub use crate::timing::TimingConfig;
pub use crate::vehicle::{AttitudeDynamicsConfig, GustConfig, VehicleConfig};
pub use looming_core::control::HeightGains;
pub use looming_core::estimation::{BiasConfig, EstimatorConfig};
pub use looming_core::landing::{DitherConfig, TouchdownConfig};
pub use looming_core::oscillation::{CovarianceMethod, OnsetCalibration, OscillationConfig};

/// One simulation: vehicle, sensor, estimator and strategy, and optionally
/// several runs that vary them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used for output folders and run names.
    pub name: String,
    /// What the scenario reproduces.
    #[serde(default)]
    pub description: String,
    /// Simulated duration (s), unless the vehicle touches down first.
    pub duration_s: f64,
    /// Rate of the sensor (camera frames), estimator and controller (Hz).
    pub sample_rate_hz: f64,
    /// Rate of the physics integration (Hz), at least the sample rate.
    pub physics_rate_hz: f64,
    /// The sample clock's jitter (`[timing]`; none: evenly spaced samples).
    #[serde(default)]
    pub timing: TimingConfig,
    /// The convention the divergence-valued settings are written in
    /// (`"vz-over-z"`, looming's, by default; `"two-vz-over-z"` for
    /// parameters imported from gym-quad): see
    /// [`DivergenceConvention`].
    #[serde(default)]
    pub divergence_convention: DivergenceConvention,
    /// The vehicle: initial state and dynamics.
    pub vehicle: VehicleConfig,
    /// The divergence sensor.
    pub sensor: SensorConfig,
    /// The estimator's tuning and initial guess (the core's type: the
    /// paper's EKF, or with `[estimator.accel_bias]` the three-state one).
    pub estimator: EstimatorConfig,
    /// What the estimator's prediction integrates: the commanded μ (the
    /// efference copy, the paper's) or the IMU's measured vertical
    /// acceleration (needs `[sensor.imu]`).
    #[serde(default)]
    pub estimator_input: EstimatorInput,
    /// How the vehicle is flown.
    pub strategy: Strategy,
    /// Touchdown handling near the ground (none: fly the strategy to the
    /// end).
    #[serde(default)]
    pub touchdown: Option<TouchdownConfig>,
    /// A persistent excitation added to the constant-divergence and
    /// profile phases' commands (`[dither]`: `divergence_amplitude_per_s`,
    /// `frequency_hz`; none: the strategy's commands as they are).
    #[serde(default)]
    pub dither: Option<DitherConfig>,
    /// Several runs of the same scenario, each changing a few settings
    /// (e.g. Fig. 7's six landings). None: one run named after the
    /// scenario.
    #[serde(default)]
    pub runs: Vec<RunOverride>,
    /// The distributions a Monte Carlo sweep draws each run's settings
    /// from (`[sweep]`, read by `looming sweep`, see [`crate::sweep`]);
    /// `looming simulate` flies the scenario as written and ignores it.
    #[serde(default, skip_serializing)]
    pub sweep: Option<toml::Table>,
}

/// What the estimator's prediction integrates over each interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorInput {
    /// The commanded acceleration held over the interval (the efference
    /// copy).
    #[default]
    Command,
    /// The IMU's mean vertical acceleration over the interval (bias and
    /// noise included), known at its end.
    Imu,
}

/// The divergence sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SensorConfig {
    /// `D = Vz/Z` plus white Gaussian noise (the paper's Section 4), and
    /// optionally noise proportional to |D| (gym-quad's).
    Ideal {
        /// Noise standard deviation (1/s, ≥ 0).
        noise_std_per_s: f64,
        /// Standard deviation of the proportional noise, as a fraction of
        /// |D| (≥ 0; 0.1: 10 % of the true divergence).
        #[serde(default)]
        noise_proportional: f64,
        /// Seed of the noise.
        #[serde(default)]
        seed: u64,
        /// Processing delay: each reading reaches the loop this many
        /// samples after it was taken (0..=30; the first ones deliver no
        /// measurement).
        #[serde(default)]
        delay_samples: usize,
    },
    /// A downward camera rendering the textured ground, through the vision
    /// pipeline (the camera in the loop).
    Camera(CameraSensorConfig),
}

impl SensorConfig {
    /// Time constant of the flight loop's low-pass filter on this sensor's
    /// divergence (s): the camera's when it delivers the filtered value,
    /// else 0 (raw).
    pub fn low_pass_time_constant_s(&self) -> f64 {
        match self {
            Self::Ideal { .. } => 0.0,
            Self::Camera(camera) if camera.use_filtered => camera.low_pass_time_constant_s,
            Self::Camera(_) => 0.0,
        }
    }

    /// The processing delay (samples) between a reading and the loop.
    pub fn delay_samples(&self) -> usize {
        match self {
            Self::Ideal { delay_samples, .. } => *delay_samples,
            Self::Camera(camera) => camera.delay_samples,
        }
    }
}

/// The camera in the loop. Frames are rendered at `sample_rate_hz`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSensorConfig {
    /// Image width (pixels).
    #[serde(default = "default_width_px")]
    pub width_px: usize,
    /// Image height (pixels).
    #[serde(default = "default_height_px")]
    pub height_px: usize,
    /// Horizontal field of view (degrees, 0 < fov < 180).
    #[serde(default = "default_fov_deg")]
    pub horizontal_fov_deg: f64,
    /// Built-in ground texture: `fine`, `coarse`, `low-contrast`, `checker`.
    pub texture: String,
    /// Width of one texture tile on the ground (m, > 0).
    #[serde(default = "default_texture_width_m")]
    pub texture_width_m: f64,
    /// Texels per tile side.
    #[serde(default = "default_texture_size_px")]
    pub texture_size_px: usize,
    /// Seed of the procedural texture.
    #[serde(default)]
    pub texture_seed: u64,
    /// Pixel noise standard deviation (gray levels, ≥ 0).
    #[serde(default)]
    pub noise_std_gray: f64,
    /// Gaussian blur (pixels, ≥ 0).
    #[serde(default)]
    pub blur_sigma_px: f64,
    /// Samples per pixel side (1..=8).
    #[serde(default = "default_supersampling")]
    pub supersampling: usize,
    /// Seed of the pixel noise.
    #[serde(default)]
    pub seed: u64,
    /// Time constant of the low-pass filter on the divergence the pilot
    /// flies on, in the flight loop (s, ≥ 0); the estimator takes the raw
    /// divergence.
    #[serde(default = "default_low_pass_s")]
    pub low_pass_time_constant_s: f64,
    /// The pilot flies on the low-passed divergence (the paper) rather
    /// than the raw.
    #[serde(default = "default_true")]
    pub use_filtered: bool,
    /// Fewer tracked corners than this: no measurement for the frame.
    #[serde(default = "default_min_tracks")]
    pub min_tracks: usize,
    /// A simulated IMU in the loop (`[sensor.imu]`), sampled at its own
    /// rate; none: no IMU, frames processed as level.
    #[serde(default)]
    pub imu: Option<ImuConfig>,
    /// With an IMU, derotate and tilt-correct every frame with its
    /// measured rotation (false: the IMU is ignored by the vision, to show
    /// what derotation removes).
    #[serde(default = "default_true")]
    pub derotate: bool,
    /// Processing delay: each frame's divergence reaches the loop this
    /// many frames after its frame pair (0..=30; the first ones deliver
    /// no measurement).
    #[serde(default)]
    pub delay_samples: usize,
}

/// A frame pair's divergence from a handful of tracks is dominated by the
/// bad ones. With an earlier LK eigenvalue bound, checkerboard frames below
/// 0.25 m with 7–17 tracks gave D = +0.2…+2.2 1/s while descending at
/// D ≈ −0.5 1/s, and the EKF's velocity followed (fig6 touchdown at
/// 0.48 m/s instead of 0.20). A floor of 12 keeps such frames out and
/// still measures ≥ 90 % of the frames above 0.3 m on every built-in
/// texture; 20 measured only 154 of 172 on the checkerboard (fig6).
fn default_min_tracks() -> usize {
    12
}

fn default_width_px() -> usize {
    crate::camera::DEFAULT_WIDTH_PX
}
fn default_height_px() -> usize {
    crate::camera::DEFAULT_HEIGHT_PX
}
fn default_fov_deg() -> f64 {
    crate::camera::DEFAULT_HORIZONTAL_FOV_RAD.to_degrees()
}
fn default_texture_width_m() -> f64 {
    crate::camera::DEFAULT_TEXTURE_WIDTH_M
}
fn default_texture_size_px() -> usize {
    crate::camera::DEFAULT_PROCEDURAL_SIZE_PX
}
fn default_supersampling() -> usize {
    1
}
/// The project's one default, [`looming_core::filter::DIVERGENCE_LOW_PASS_S`]
/// (its docs give the evidence).
fn default_low_pass_s() -> f64 {
    looming_core::filter::DIVERGENCE_LOW_PASS_S
}
fn default_true() -> bool {
    true
}
/// The step from hover to D* and its overshoot take about two loop time
/// constants; 3 s covers them for every gain and height of the built-in
/// scenarios (Paparazzi waits 2.5 s).
fn default_arm_after_s() -> f64 {
    3.0
}

/// How the vehicle is flown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Strategy {
    /// A known input, no feedback: `μ(t) = Σ amplitude·cos(2π t / period + phase)`
    /// (the paper's Section 4.1). A cosine input keeps the velocity
    /// bounded: each term moves the vehicle between its start height and
    /// `2·amplitude·(period/2π)²` away from it.
    OpenLoop {
        /// The cosine terms.
        inputs: Vec<CosineInput>,
    },
    /// Constant-divergence landing, `μ = kp(D* − D) + ki∫(D* − D)dt` on the
    /// measured divergence (Eq. 2 and Section 5.1).
    ConstantDivergence {
        /// Divergence set-point D* (1/s, < 0).
        setpoint_per_s: f64,
        /// Proportional gain (m/s).
        kp: f64,
        /// Integral gain (m); 0 for the paper's P controller.
        #[serde(default)]
        ki: f64,
        /// Command limit |μ| (m/s², > 0).
        accel_limit_mps2: f64,
    },
    /// A block input, then the height controller (Eq. 15) on the EKF
    /// estimates tracking a ramp from the estimated height (Fig. 8).
    ExcitationStart {
        /// Acceleration of the block (m/s²).
        block_accel_mps2: f64,
        /// Duration of the block (s, > 0).
        block_duration_s: f64,
        /// Reverse the block for its second half (a doublet).
        #[serde(default)]
        doublet: bool,
        /// Ramp velocity (m/s, < 0).
        ramp_velocity_mps: f64,
        /// Height controller gains.
        height_gains: HeightGains,
        /// Command limit |μ| (m/s², > 0).
        accel_limit_mps2: f64,
    },
    /// Constant divergence for a while, then the height controller tracking
    /// a profile made from the estimates at the switch (Fig. 9).
    DivergenceStart {
        /// Divergence set-point of the first phase (1/s, < 0).
        setpoint_per_s: f64,
        /// Proportional gain on the divergence (m/s).
        kp: f64,
        /// Integral gain on the divergence (m).
        #[serde(default)]
        ki: f64,
        /// Duration of the constant-divergence phase (s, > 0).
        duration_s: f64,
        /// Height controller gains.
        height_gains: HeightGains,
        /// Command limit |μ| (m/s², > 0).
        accel_limit_mps2: f64,
    },
    /// Constant divergence with a fixed gain; the oscillation onset gives
    /// the estimator the height and starts the final landing
    /// ([`looming_core::landing::FixedGainConfig`]).
    FixedGain {
        /// Divergence set-point D* (1/s, < 0).
        setpoint_per_s: f64,
        /// Gain K (m/s, > 0).
        gain: f64,
        /// Integral gain (m, ≥ 0).
        #[serde(default)]
        ki: f64,
        /// The onset detector (none: the loop's default).
        #[serde(default)]
        detector: Option<OscillationConfig>,
        /// Height from the onset gain (none: the loop model's).
        #[serde(default)]
        calibration: Option<OnsetCalibration>,
        /// Onsets are ignored for this long after the start (s, ≥ 0).
        #[serde(default = "default_arm_after_s")]
        arm_after_s: f64,
        /// Command limit |μ| (m/s², > 0).
        accel_limit_mps2: f64,
    },
    /// Constant divergence with the gain adapted to a covariance
    /// set-point ([`looming_core::landing::AdaptiveGainConfig`]).
    AdaptiveGain {
        /// Divergence set-point D* (1/s, < 0).
        setpoint_per_s: f64,
        /// Gain at the start (m/s, > 0).
        initial_gain: f64,
        /// Integral gain (m, ≥ 0).
        #[serde(default)]
        ki: f64,
        /// Covariance set-point (< 0).
        covariance_setpoint: f64,
        /// Adaptation rate (1/s, > 0).
        adaptation_rate_per_s: f64,
        /// Proportional part of the adaptation (0 ≤ p < 1).
        #[serde(default)]
        proportional: f64,
        /// Lowest gain (m/s, > 0).
        min_gain: f64,
        /// Highest gain (m/s).
        max_gain: f64,
        /// Interval between heights handed to the estimator (s, > 0).
        observe_every_s: f64,
        /// The covariance detector (none: the loop's default).
        #[serde(default)]
        detector: Option<OscillationConfig>,
        /// Height from the adapted gain (none: the loop model's).
        #[serde(default)]
        calibration: Option<OnsetCalibration>,
        /// Command limit |μ| (m/s², > 0).
        accel_limit_mps2: f64,
    },
    /// Gain ramp at hover to the onset, hover, descent with an
    /// exponentially decreasing gain
    /// ([`looming_core::landing::ExponentialGainConfig`]).
    ExponentialGain {
        /// Divergence set-point of the descent (1/s, < 0).
        setpoint_per_s: f64,
        /// Gain at the start of the ramp (m/s, > 0).
        initial_gain: f64,
        /// Growth rate of the ramp (1/s, > 0).
        ramp_rate_per_s: f64,
        /// Gain after the onset as a fraction of the onset's (0..1).
        reduction: f64,
        /// Hover after the onset (s, ≥ 0).
        hover_s: f64,
        /// Integral gain (m, ≥ 0).
        #[serde(default)]
        ki: f64,
        /// The onset detector (none: the loop's default).
        #[serde(default)]
        detector: Option<OscillationConfig>,
        /// Height from the onset gain (none: the loop model's).
        #[serde(default)]
        calibration: Option<OnsetCalibration>,
        /// Command limit |μ| (m/s², > 0).
        accel_limit_mps2: f64,
    },
    /// Constant divergence with the gain scheduled from the estimated
    /// height, `K = gain_per_m · Ẑ`
    /// ([`looming_core::landing::ScheduledGainConfig`]).
    ScheduledGain {
        /// Divergence set-point D* (1/s, < 0).
        setpoint_per_s: f64,
        /// Gain per metre of estimated height (1/s, > 0).
        gain_per_m: f64,
        /// Integral gain (m, ≥ 0).
        #[serde(default)]
        ki: f64,
        /// Lowest gain (m/s, > 0).
        min_gain: f64,
        /// Highest gain (m/s).
        max_gain: f64,
        /// Command limit |μ| (m/s², > 0).
        accel_limit_mps2: f64,
    },
}

/// One run of a multi-run scenario: a name and the settings it changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunOverride {
    /// Run name.
    pub name: String,
    /// True initial height (m).
    #[serde(default)]
    pub vehicle_height_m: Option<f64>,
    /// Divergence set-point (1/s), for the strategies that have one.
    #[serde(default)]
    pub setpoint_per_s: Option<f64>,
    /// Seed for the sensor noise and gusts.
    #[serde(default)]
    pub seed: Option<u64>,
}

/// One cosine term of an open-loop input.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CosineInput {
    /// Amplitude (m/s²).
    pub amplitude_mps2: f64,
    /// Period (s, > 0).
    pub period_s: f64,
    /// Phase (rad).
    #[serde(default)]
    pub phase_rad: f64,
}
