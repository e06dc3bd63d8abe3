//! `looming estimate`: the paper's EKF over a measurements log.
//!
//! Reads a measurements CSV (see [`crate::io::measurements`]) and writes one
//! row per input row: `t,height,velocity,innovation,var_height,
//! cov_height_velocity,var_velocity` (m, m/s, 1/s, m², m²/s, m²/s²); the
//! innovation is empty where there was no measurement. `--filter ekf` is
//! exactly the paper's EKF; `--filter ekf-bias` also estimates an
//! acceleration bias and adds an `accel_bias` column (m/s²).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use looming_core::estimation::{
    BiasConfig, EkfConfig, Estimator, EstimatorConfig, GateConfig, StateForm,
};
use looming_core::flight::{Autopilot, ExternalInput, FlightError, LoopConfig};

use crate::args::camera::CameraArgs;
use crate::args::vision::VisionArgs;
use crate::io::atomic::write_atomically;
use crate::io::csv_table::optional_cell;
use crate::io::measurements::read_measurements;
use crate::io::overwrite::refuse_overwriting_inputs;

use super::estimator_failure::explain;

/// Arguments of `looming estimate`.
#[derive(Debug, Args)]
pub struct EstimateArgs {
    /// A measurements CSV (columns t,divergence,accel), or a recorded
    /// flight — a sequence directory or a video file — with --imu.
    #[arg(value_name = "MEASUREMENTS_CSV|SEQUENCE_DIR_OR_VIDEO")]
    pub(super) input: PathBuf,
    /// Output CSV; `-` or absent writes to standard output.
    #[arg(short = 'o', long = "output", default_value = "-")]
    pub(super) output: PathBuf,
    /// IMU log of a recorded flight (t, gyro_x,gyro_y,gyro_z and/or
    /// roll,pitch, accel; see docs/formats.md): vision and the estimator
    /// run in one pass, the rotation removed from the divergence and the
    /// accelerometer's mean over each frame interval as the input. Needs
    /// --hfov-deg or --focal-px.
    #[arg(long, value_name = "IMU.csv")]
    imu: Option<PathBuf>,
    #[command(flatten)]
    pub(super) camera: CameraArgs,
    #[command(flatten)]
    pub(super) vision: VisionArgs,
    /// Estimator. Default: `ekf` on a measurements CSV (the paper's
    /// filter, which trusts the logged input); `ekf-bias` on a flight with
    /// --imu, whose measured acceleration is biased (on a rendered
    /// oscillating hover with a 0.05 m/s² accelerometer bias: 1.0 % height
    /// error against 1.9 % for `ekf`).
    #[arg(long, value_enum)]
    filter: Option<Filter>,
    /// Initial height estimate (m, > 0).
    #[arg(long, allow_negative_numbers = true, default_value_t = 2.0)]
    height0: f64,
    /// Initial velocity estimate (m/s, < 0 descending).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    velocity0: f64,
    /// Initial height variance (m²).
    #[arg(long, allow_negative_numbers = true, default_value_t = 4.0)]
    var_height0: f64,
    /// Initial velocity variance (m²/s²).
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    var_velocity0: f64,
    /// Acceleration noise variance q (m²/s⁴).
    #[arg(long, allow_negative_numbers = true, default_value_t = EkfConfig::default().accel_noise_var)]
    q: f64,
    /// Divergence noise variance r (1/s²).
    #[arg(long, allow_negative_numbers = true, default_value_t = EkfConfig::default().divergence_noise_var)]
    r: f64,
    /// Clamp the height estimate to at least this height (m, > 0, at most
    /// 10 m and below --height0) instead of stopping with an error when it
    /// reaches zero.
    #[arg(long)]
    height_floor: Option<f64>,
    /// Gauss–Newton iterations of each measurement update (1..=50). 1 is
    /// the paper's EKF; more, an iterated EKF whose variance stays honest
    /// when the initial guess is far off. Default: 1 on a measurements
    /// CSV, ITERATIONS_FLIGHT on a flight with --imu.
    #[arg(long)]
    update_iterations: Option<u32>,
    /// Reject measurements whose normalised innovation squared ν²/S exceeds
    /// NIS (default 9: 3 σ), at most 5 in a row; adds a `rejected` column
    /// (1 for a rejected row) and a count on standard error.
    #[arg(long, value_name = "NIS", num_args = 0..=1, default_missing_value = "9")]
    pub(super) gate: Option<f64>,
    /// `--filter ekf-bias`: initial bias variance (m²/s⁴).
    #[arg(long, default_value_t = BiasConfig::default().var_bias0)]
    var_bias0: f64,
    /// `--filter ekf-bias`: random-walk spectral density of the bias (m²/s⁵).
    #[arg(long, default_value_t = BiasConfig::default().bias_noise_density)]
    bias_noise: f64,
    /// On a flight (a sequence or video with --imu): add each frame's
    /// divergence variance as the vision estimates it from its tracks'
    /// agreement to r for that frame, so frames the vision finds poor
    /// weigh less. Needs the consistency check (on by default).
    #[arg(long)]
    pub(super) adaptive_noise: bool,
    /// A sequence's frames.csv may name images outside its folder (an
    /// absolute path or `..`), refused otherwise.
    #[arg(long)]
    pub(super) allow_outside: bool,
}

/// Largest height the estimator is started at or floored to (m): far above
/// where a downward camera sees ground texture.
pub const MAX_HEIGHT_M: f64 = 10_000.0;

/// Largest speed the estimator is started at (m/s).
pub const MAX_SPEED_MPS: f64 = 100.0;

/// Largest height floor (m): the floor is a guard near the ground.
pub const MAX_HEIGHT_FLOOR_M: f64 = 10.0;

/// Largest noise variance (q, r, the bias's) accepted: a standard
/// deviation of 100 in the variable's unit.
pub const MAX_NOISE_VAR: f64 = 1e4;

/// The estimator's numeric settings, as `looming estimate`'s flags (and the
/// Python package's keywords) give them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorNumbers {
    /// Initial height (m).
    pub height0: f64,
    /// Initial velocity (m/s).
    pub velocity0: f64,
    /// Initial height variance (m²).
    pub var_height0: f64,
    /// Initial velocity variance (m²/s²).
    pub var_velocity0: f64,
    /// Acceleration noise variance q (m²/s⁴).
    pub q: f64,
    /// Divergence noise variance r (1/s²).
    pub r: f64,
    /// Initial bias variance (m²/s⁴).
    pub var_bias0: f64,
    /// Random-walk spectral density of the bias (m²/s⁵).
    pub bias_noise: f64,
    /// Height floor (m), if any.
    pub height_floor: Option<f64>,
}

/// Refuses physically absurd estimator settings, naming the setting and
/// the limit. `name` turns a flag's name without dashes (`var-height0`)
/// into the name the user typed (`--var-height0` on the command line).
///
/// ```
/// use looming::commands::estimate::{EstimatorNumbers, check_limits};
/// let numbers = EstimatorNumbers {
///     height0: 2.0, velocity0: 0.0, var_height0: 4.0, var_velocity0: 1.0,
///     q: -1.0, r: 1e-4, var_bias0: 1e-2, bias_noise: 1e-4, height_floor: None,
/// };
/// let error = check_limits(&numbers, &|flag| format!("--{flag}")).unwrap_err();
/// assert_eq!(error.to_string(), "--q -1: must be at least 0 and at most 10000 m²/s⁴");
/// ```
pub fn check_limits(numbers: &EstimatorNumbers, name: &dyn Fn(&str) -> String) -> Result<()> {
    let within = |flag: &str, value: f64, low: f64, low_open: bool, high: f64, unit: &str| {
        let above_low = if low_open { value > low } else { value >= low };
        if value.is_finite() && above_low && value <= high {
            Ok(())
        } else {
            let relation = if low_open { "above" } else { "at least" };
            Err(anyhow::anyhow!(
                "{} {}: must be {relation} {low} and at most {high} {unit}",
                name(flag),
                crate::args::number(value)
            ))
        }
    };
    within("height0", numbers.height0, 0.0, true, MAX_HEIGHT_M, "m")?;
    within(
        "velocity0",
        numbers.velocity0,
        -MAX_SPEED_MPS,
        false,
        MAX_SPEED_MPS,
        "m/s",
    )?;
    within(
        "var-height0",
        numbers.var_height0,
        0.0,
        true,
        MAX_HEIGHT_M * MAX_HEIGHT_M,
        "m²",
    )?;
    within(
        "var-velocity0",
        numbers.var_velocity0,
        0.0,
        true,
        MAX_SPEED_MPS * MAX_SPEED_MPS,
        "m²/s²",
    )?;
    within("q", numbers.q, 0.0, false, MAX_NOISE_VAR, "m²/s⁴")?;
    within("r", numbers.r, 0.0, true, MAX_NOISE_VAR, "1/s²")?;
    within(
        "var-bias0",
        numbers.var_bias0,
        0.0,
        true,
        MAX_NOISE_VAR,
        "m²/s⁴",
    )?;
    within(
        "bias-noise",
        numbers.bias_noise,
        0.0,
        false,
        MAX_NOISE_VAR,
        "m²/s⁵",
    )?;
    if let Some(floor_m) = numbers.height_floor {
        within("height-floor", floor_m, 0.0, true, MAX_HEIGHT_FLOOR_M, "m")?;
        if floor_m >= numbers.height0 {
            bail!(
                "{} {floor_m} m must be below the initial height ({} {} m)",
                name("height-floor"),
                name("height0"),
                numbers.height0
            );
        }
    }
    Ok(())
}

impl EstimateArgs {
    /// The numeric estimator settings of these flags.
    fn numbers(&self) -> EstimatorNumbers {
        EstimatorNumbers {
            height0: self.height0,
            velocity0: self.velocity0,
            var_height0: self.var_height0,
            var_velocity0: self.var_velocity0,
            q: self.q,
            r: self.r,
            var_bias0: self.var_bias0,
            bias_noise: self.bias_noise,
            height_floor: self.height_floor,
        }
    }
}

/// Available estimators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Filter {
    /// Exactly the paper's EKF (Eqs. 7–13).
    Ekf,
    /// The three-state EKF [Z, Vz, b] that also estimates an acceleration
    /// bias b (trim error, drag); adds an `accel_bias` column (m/s²).
    EkfBias,
    /// The EKF in inverse depth [D, 1/Z]: a linear update, unbiased and
    /// honest where the height is only weakly observable.
    InverseDepth,
    /// The inverse-depth EKF with the bias state [D, 1/Z, b]; adds an
    /// `accel_bias` column (m/s²).
    InverseDepthBias,
}

impl Filter {
    /// Whether the filter estimates an acceleration bias.
    fn has_bias(self) -> bool {
        matches!(self, Self::EkfBias | Self::InverseDepthBias)
    }
}

/// Runs `looming estimate`.
pub fn run(args: &EstimateArgs) -> Result<()> {
    check_limits(&args.numbers(), &|flag| format!("--{flag}"))?;
    // A measurements log is a CSV file (or, without --imu, any path that is
    // not a directory: its reader then says what is wrong with it).
    let extension = args
        .input
        .extension()
        .map(|extension| extension.to_string_lossy().to_ascii_lowercase());
    let is_video = extension
        .as_deref()
        .is_some_and(|extension| VIDEO_EXTENSIONS.contains(&extension));
    let is_log = !args.input.is_dir()
        && !is_video
        && (args.imu.is_none() || extension.as_deref() == Some("csv"));
    let filter = args
        .filter
        .unwrap_or(if is_log { Filter::Ekf } else { Filter::EkfBias });
    let config = estimator_config(args, filter, is_log);
    match (&args.imu, is_log) {
        (None, true) if args.vision.is_given() => bail!(
            "--corners, --window, --levels, --estimator and --min-tracks set the vision on a recorded flight, not on the measurements log {}",
            args.input.display()
        ),
        (None, true) => run_log(args, &config),
        (Some(imu), false) => super::estimate_flight::run(args, imu, &config),
        (Some(_), true) => bail!(
            "--imu goes with a recorded flight (a sequence directory or a video), not with the measurements log {}",
            args.input.display()
        ),
        (None, false) => bail!(
            "{}: a recorded flight (sequence directory or video) needs --imu IMU.csv and --hfov-deg or --focal-px (or run `looming divergence` on it)",
            args.input.display()
        ),
    }
}

/// A refused sample as the user reads it: the estimator's own error (the
/// loop's wrapping only adds the time, which the caller names by its row),
/// any other loop error as it is.
pub fn flight_error(error: FlightError) -> anyhow::Error {
    match error {
        FlightError::Estimator { source, .. } => anyhow::Error::new(source),
        other => anyhow::Error::new(other),
    }
}

/// File extensions taken for a video, not a measurements log.
const VIDEO_EXTENSIONS: [&str; 7] = ["mp4", "mkv", "avi", "mov", "webm", "m4v", "h264"];

/// The estimator the options describe.
fn estimator_config(args: &EstimateArgs, filter: Filter, is_log: bool) -> EstimatorConfig {
    EstimatorConfig {
        height_m: args.height0,
        velocity_mps: args.velocity0,
        var_height: args.var_height0,
        var_velocity: args.var_velocity0,
        accel_noise_var: args.q,
        divergence_noise_var: args.r,
        height_floor_m: args.height_floor,
        accel_bias: filter.has_bias().then_some(BiasConfig {
            bias0_mps2: 0.0,
            var_bias0: args.var_bias0,
            bias_noise_density: args.bias_noise,
        }),
        update_iterations: args.update_iterations.unwrap_or(if is_log {
            1
        } else {
            FLIGHT_UPDATE_ITERATIONS
        }),
        gate: args.gate.map(|nis_threshold| GateConfig {
            nis_threshold,
            ..GateConfig::default()
        }),
        state_form: match filter {
            Filter::Ekf | Filter::EkfBias => StateForm::HeightVelocity,
            Filter::InverseDepth | Filter::InverseDepthBias => StateForm::InverseDepth,
        },
        adaptive_noise: args.adaptive_noise,
    }
}

/// Update iterations on a flight with --imu: see `--update-iterations`.
const FLIGHT_UPDATE_ITERATIONS: u32 = 5;

/// The estimator over a measurements log.
fn run_log(args: &EstimateArgs, config: &EstimatorConfig) -> Result<()> {
    if args.adaptive_noise {
        bail!(
            "--adaptive-noise needs the vision's per-frame uncertainty: give a sequence or video with --imu, not a measurements log"
        );
    }
    refuse_overwriting_inputs(&args.output, std::slice::from_ref(&args.input))?;
    let rows = read_measurements(&args.input)?;
    let estimator = Estimator::new(config).context("invalid filter settings")?;
    // The log's acceleration is the input: the loop only estimates, with
    // the divergence as logged (no low-pass).
    let mut flight = Autopilot::new(estimator, ExternalInput::default(), LoopConfig::default())
        .context("invalid filter settings")?;

    let mut csv = String::with_capacity(rows.len() * 112);
    csv.push_str("t,height,velocity,innovation,var_height,cov_height_velocity,var_velocity");
    if config.accel_bias.is_some() {
        csv.push_str(",accel_bias");
    }
    csv.push_str(if config.gate.is_some() {
        ",rejected\n"
    } else {
        "\n"
    });
    let name = args.input.display();
    for row in &rows {
        // Row k: predicted with accel(k−1) held, updated with D(k); then
        // accel(k) is held until row k+1.
        flight.pilot_mut().set(row.accel_mps2);
        let before = flight.estimator().state();
        let step = flight
            .on_sample(row.t_s, row.divergence_per_s)
            .map_err(|error| explain(error, &before, config))
            .with_context(|| format!("{name} line {}", row.line))?;
        let out = step.estimate;
        let state = out.state;
        let innovation = optional_cell(out.innovation_per_s);
        // Writing to a String cannot fail.
        let _ = write!(
            csv,
            "{},{},{},{},{},{},{}",
            row.t_s,
            state.height_m,
            state.velocity_mps,
            innovation,
            state.covariance.var_height,
            state.covariance.cov_height_velocity,
            state.covariance.var_velocity
        );
        if let Some((bias, _)) = step.accel_bias {
            let _ = write!(csv, ",{bias}");
        }
        if let Some(gate) = flight.estimator().gate() {
            let rejected = row.divergence_per_s.is_some() && gate.last_rejected();
            let _ = write!(csv, ",{}", u8::from(rejected));
        }
        csv.push('\n');
    }
    write_atomically(&args.output, csv.as_bytes())?;
    if let Some(gate) = flight.estimator().gate() {
        let measured = rows
            .iter()
            .filter(|row| row.divergence_per_s.is_some())
            .count();
        eprintln!(
            "gate: rejected {} of {measured} measurements (ν²/S > {})",
            gate.rejected(),
            gate.config().nis_threshold
        );
    }
    Ok(())
}
