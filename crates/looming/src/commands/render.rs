//! `looming render`: a synthetic downward-camera sequence with ground truth.
//!
//! Renders a prescribed flight over a tiled ground texture with the
//! `looming_sim::camera` renderer: a vertical trajectory (constant
//! divergence, constant velocity or oscillation; see
//! `looming_sim::trajectory`), optionally with sideways drift and attitude
//! wobble (`Flight`), and writes a sequence directory (see
//! [`crate::io::sequence`]): `frame_NNNNN.png` and `frames.csv` with
//! `file,t,height,velocity,divergence,x,y,roll,pitch,yaw` (s, m, m/s, 1/s,
//! m, m, rad). Frames are at `t = k / fps`.
//!
//! With `--imu`, or whenever the attitude wobbles, `imu.csv` goes beside
//! `frames.csv`: a simulated IMU (`looming_sim::imu`) at `--imu-rate-hz`
//! from `--imu-offset-s`, columns `t,gyro_x,gyro_y,gyro_z,roll,pitch,accel`
//! (s, rad/s in camera axes, rad, m/s² up with gravity removed), covering
//! the frames' span. Axes: camera x to the image's right, y to its bottom,
//! z along the optical axis; `Ry(pitch)·Rx(roll)` takes camera axes into a
//! level frame whose z points down. The folder appears whole or not at all.

use std::path::{Path, PathBuf};
use std::str::FromStr as _;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use looming_sim::attitude::Attitude;
use looming_sim::camera::{
    BrightnessChange, DEFAULT_PROCEDURAL_SIZE_PX, DEFAULT_TEXTURE_WIDTH_M, PinholeCamera,
    RenderOptions, Renderer, Texture, TextureKind,
};
use looming_sim::imu::{DEFAULT_IMU_RATE_HZ, Imu, ImuConfig, ImuSample};
use looming_sim::trajectory::{Drift, Flight, FlightState, Trajectory, Wobble};

use crate::io::sequence::{SequenceWriter, TruthRow, decode_gray, frame_file_name};

/// Most frames one call renders (about 9 hours at 30 fps).
const MAX_FRAMES: usize = 1_000_000;

/// Most IMU samples one call writes.
const MAX_IMU_SAMPLES: f64 = 20_000_000.0;

/// Name of the IMU log beside `frames.csv`.
const IMU_CSV: &str = "imu.csv";

/// Header of `imu.csv` (the contract's columns).
const IMU_CSV_HEADER: &str = "t,gyro_x,gyro_y,gyro_z,roll,pitch,accel\n";

/// Arguments of `looming render`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  \
    looming render out/approach --trajectory constant-divergence --height0 2 --divergence -0.3 \
    --duration 2 --texture coarse --noise 2\n  \
    looming render out/wobble --trajectory constant-divergence --height0 3 --divergence -0.3 \
    --wobble-deg 5 --drift-mps 0.3 --accel-bias 0.05 --duration 4   (writes imu.csv too)\n  \
    looming render out/hover --trajectory oscillate --height0 2 --amplitude 0.25 --period 2 \
    --wobble-deg 5 --drift-mps 0.3 --imu\n\n\
    Axes: camera x to the image's right, y to its bottom, z along the optical axis. Ry(pitch)·Rx(roll) \
    takes camera axes into a level frame whose z points down: positive roll tilts the view towards \
    the image's top, positive pitch towards its right.")]
pub struct RenderArgs {
    /// Output sequence directory (must not exist, or be empty; see --force).
    out_dir: PathBuf,
    /// Height profile: Z = Z0·e^(D t), Z = Z0 + V t, or Z = Z0 + A sin(2π t / T).
    #[arg(long, value_enum, default_value_t = TrajectoryKind::ConstantDivergence)]
    trajectory: TrajectoryKind,
    /// Initial height Z0 (m, > 0); the mean height of an oscillation.
    #[arg(long, allow_negative_numbers = true, default_value_t = 2.0)]
    height0: f64,
    /// Divergence D of constant-divergence (1/s, < 0 approaching).
    #[arg(long, allow_negative_numbers = true, default_value_t = -0.3)]
    divergence: f64,
    /// Vertical velocity V of constant-velocity (m/s, < 0 descending).
    #[arg(long, allow_negative_numbers = true, default_value_t = -0.3)]
    velocity: f64,
    /// Amplitude A of an oscillation (m, < height0).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.5)]
    amplitude: f64,
    /// Period T of an oscillation (s).
    #[arg(long, allow_negative_numbers = true, default_value_t = 2.0)]
    period: f64,
    /// Horizontal drift speed along the level image's u axis (m/s).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    drift_x: f64,
    /// Horizontal drift speed along the level image's v axis (m/s).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    drift_y: f64,
    /// Sideways drift speed (m/s), along x (the level image's right) unless
    /// --drift-direction-deg turns it.
    #[arg(long, allow_negative_numbers = true, conflicts_with_all = ["drift_x", "drift_y"])]
    drift_mps: Option<f64>,
    /// Direction of --drift-mps (degrees from x towards y, the image's bottom).
    #[arg(
        long,
        allow_negative_numbers = true,
        default_value_t = 0.0,
        requires = "drift_mps"
    )]
    drift_direction_deg: f64,
    /// Attitude wobble amplitude (degrees, roll and pitch; 0 = level):
    /// roll = A sin(2π f_roll t), pitch = A sin(2π f_pitch t + 90°).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    wobble_deg: f64,
    /// Roll frequency of the wobble (Hz).
    #[arg(long, allow_negative_numbers = true, default_value_t = looming_sim::trajectory::DEFAULT_ROLL_FREQUENCY_HZ)]
    roll_hz: f64,
    /// Pitch frequency of the wobble (Hz).
    #[arg(long, allow_negative_numbers = true, default_value_t = looming_sim::trajectory::DEFAULT_PITCH_FREQUENCY_HZ)]
    pitch_hz: f64,
    /// Constant yaw rate (degrees per second) about the vertical.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    yaw_rate_dps: f64,
    /// Write imu.csv beside frames.csv (also written whenever the attitude moves).
    #[arg(long)]
    imu: bool,
    /// IMU sample rate (Hz); its samples are not aligned with the frames.
    #[arg(long, allow_negative_numbers = true, default_value_t = DEFAULT_IMU_RATE_HZ)]
    imu_rate_hz: f64,
    /// Time of IMU sample 0 (s): samples at offset + k / rate.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    imu_offset_s: f64,
    /// Gyro white noise per sample and axis (standard deviation, rad/s).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    gyro_noise: f64,
    /// Constant gyro bias in camera axes, "X,Y,Z" (rad/s).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_triple, default_value = "0,0,0")]
    gyro_bias: [f64; 3],
    /// Accelerometer white noise per sample (standard deviation, m/s²).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    accel_noise: f64,
    /// Constant accelerometer bias (m/s², added to the vertical acceleration).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    accel_bias: f64,
    /// Roll and pitch white noise per sample (standard deviation, degrees).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    attitude_noise_deg: f64,
    /// Frame rate (frames per second); frame k is at t = k / fps.
    #[arg(long, allow_negative_numbers = true, default_value_t = 30.0)]
    fps: f64,
    /// Number of frames [default: 60].
    #[arg(long, conflicts_with = "duration")]
    frames: Option<usize>,
    /// Duration (s): frames from t = 0 to t = duration.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    #[arg(long, default_value = "fine", help = crate::args::choices::render_texture_help())]
    texture: String,
    /// Width of one texture tile on the ground (m); it repeats in x and y.
    /// The view is 1.15·Z wide at 60°: far above a small tile the pattern
    /// repeats visibly; close to a coarse one its texels are magnified.
    #[arg(long, allow_negative_numbers = true, default_value_t = DEFAULT_TEXTURE_WIDTH_M)]
    texture_size_m: f64,
    /// Resolution of a procedural texture (texels per side, 16..=16384).
    #[arg(long, default_value_t = DEFAULT_PROCEDURAL_SIZE_PX)]
    texture_px: usize,
    /// Image width (pixels).
    #[arg(long, default_value_t = 320)]
    width: usize,
    /// Image height (pixels).
    #[arg(long, default_value_t = 240)]
    height_px: usize,
    /// Horizontal field of view (degrees).
    #[arg(long, allow_negative_numbers = true, default_value_t = 60.0)]
    fov_deg: f64,
    /// Samples per pixel side (1..=8): box integration over each pixel.
    #[arg(long, default_value_t = 1)]
    supersample: usize,
    /// Gaussian blur (standard deviation, pixels; 0 = none). About 1 px
    /// models a small camera's lens and demosaicing; 0 gives perfectly sharp
    /// (slightly aliased) frames.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    blur: f64,
    /// Additive Gaussian pixel noise (standard deviation, gray levels).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    noise: f64,
    /// Brightness gain change per second (0.1 = 10 % brighter each second).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    gain_rate: f64,
    /// Brightness offset drift (gray levels per second).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    offset_rate: f64,
    /// Relative amplitude of a sinusoidal brightness flicker (0 = none).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    flicker: f64,
    /// Period of the flicker (s).
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    flicker_period: f64,
    /// Seed of the procedural texture and of the pixel noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Replace OUT_DIR if it exists and is not empty (once the new one is
    /// complete) — only a folder a previous `looming render` wrote: one
    /// with its `.looming-render` manifest and nothing it does not list.
    #[arg(long)]
    force: bool,
}

/// Height profiles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum TrajectoryKind {
    /// Z = Z0·e^(D t), Vz = D·Z.
    ConstantDivergence,
    /// Z = Z0 + V t.
    ConstantVelocity,
    /// Z = Z0 + A sin(2π t / T) (also `oscillate`).
    #[value(alias = "oscillate")]
    Oscillation,
}

/// Runs `looming render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    let flight = flight(args)?;
    let frame_count = frame_count(args)?;
    // Ground truth of every frame first: refuse before writing anything.
    let states = (0..frame_count)
        .map(|index| {
            let t_s = index as f64 / args.fps;
            flight
                .state_at(t_s)
                .with_context(|| format!("frame {index} (t = {t_s} s)"))
        })
        .collect::<Result<Vec<_>>>()?;
    let imu_config = imu_config(args)?;
    let imu_csv = if args.imu || !flight.wobble.is_level() {
        let end_s = (frame_count - 1) as f64 / args.fps;
        Some(imu_log(imu_config, &flight, end_s)?)
    } else {
        None
    };

    let camera = PinholeCamera::new(args.width, args.height_px, args.fov_deg.to_radians())
        .context("invalid camera")?;
    let options = RenderOptions {
        supersampling: args.supersample,
        blur_sigma_px: args.blur,
        noise_std_gray: args.noise,
        brightness: BrightnessChange {
            gain_rate_per_s: args.gain_rate,
            offset_rate_gray_per_s: args.offset_rate,
            flicker_amplitude: args.flicker,
            flicker_period_s: args.flicker_period,
        },
        seed: args.seed,
    };
    let mut renderer = Renderer::new(camera, options).context("invalid render options")?;
    let mut writer = SequenceWriter::create(&args.out_dir, args.force)?;
    let texture = load_texture(args)?;

    let mut frame = vec![0u8; camera.pixel_count()];
    for (index, state) in states.iter().enumerate() {
        let t_s = index as f64 / args.fps;
        renderer
            .render(&texture, state.pose(), t_s, index as u64, &mut frame)
            .with_context(|| format!("frame {index} (t = {t_s} s)"))?;
        let file_name = frame_file_name(index, frame_count);
        let row = truth_row(t_s, state);
        writer.write_frame(&file_name, &frame, camera.width_px, camera.height_px, &row)?;
    }
    if let Some(csv) = &imu_csv {
        writer.write_file(IMU_CSV, csv.as_bytes())?;
    }
    writer.finish()?;
    eprintln!(
        "wrote {frame_count} frames ({}×{} px){} to {}",
        camera.width_px,
        camera.height_px,
        if imu_csv.is_some() {
            " and imu.csv"
        } else {
            ""
        },
        args.out_dir.display()
    );
    Ok(())
}

/// The flight the flags describe: trajectory, drift, wobble.
fn flight(args: &RenderArgs) -> Result<Flight> {
    let vertical = match args.trajectory {
        TrajectoryKind::ConstantDivergence => Trajectory::ConstantDivergence {
            height0_m: args.height0,
            divergence_per_s: args.divergence,
        },
        TrajectoryKind::ConstantVelocity => Trajectory::ConstantVelocity {
            height0_m: args.height0,
            velocity_mps: args.velocity,
        },
        TrajectoryKind::Oscillation => Trajectory::Oscillation {
            mean_height_m: args.height0,
            amplitude_m: args.amplitude,
            period_s: args.period,
        },
    };
    vertical.validate().context("invalid trajectory")?;
    let mut finite = vec![
        ("--drift-x", args.drift_x),
        ("--drift-y", args.drift_y),
        ("--drift-direction-deg", args.drift_direction_deg),
        ("--yaw-rate-dps", args.yaw_rate_dps),
    ];
    finite.extend(args.drift_mps.map(|speed| ("--drift-mps", speed)));
    for (name, value) in finite {
        if !value.is_finite() {
            bail!("{name} {value} must be finite");
        }
    }
    if !(args.wobble_deg.is_finite() && (0.0..90.0).contains(&args.wobble_deg)) {
        bail!("--wobble-deg {} must be >= 0 and < 90", args.wobble_deg);
    }
    for (name, value) in [("--roll-hz", args.roll_hz), ("--pitch-hz", args.pitch_hz)] {
        if !(value.is_finite() && value > 0.0) {
            bail!("{name} {value} must be a finite number > 0");
        }
    }
    let drift = match args.drift_mps {
        Some(speed_mps) => Drift::from_speed(speed_mps, args.drift_direction_deg.to_radians()),
        None => Drift {
            velocity_x_mps: args.drift_x,
            velocity_y_mps: args.drift_y,
        },
    };
    let wobble = Wobble {
        roll_frequency_hz: args.roll_hz,
        pitch_frequency_hz: args.pitch_hz,
        yaw_rate_rad_per_s: args.yaw_rate_dps.to_radians(),
        ..Wobble::with_amplitude(args.wobble_deg.to_radians())
    };
    let flight = Flight {
        vertical,
        drift,
        wobble,
    };
    flight.validate().context("invalid flight")?;
    Ok(flight)
}

/// One `frames.csv` row.
fn truth_row(t_s: f64, state: &FlightState) -> TruthRow {
    let Attitude {
        roll_rad,
        pitch_rad,
        yaw_rad,
    } = state.attitude;
    TruthRow {
        t_s,
        height_m: state.vertical.height_m,
        velocity_mps: state.vertical.velocity_mps,
        divergence_per_s: state.vertical.divergence_per_s,
        x_m: state.x_m,
        y_m: state.y_m,
        roll_rad,
        pitch_rad,
        yaw_rad,
    }
}

/// The IMU the flags describe, checked.
fn imu_config(args: &RenderArgs) -> Result<ImuConfig> {
    let settings = [
        (
            "--imu-rate-hz",
            args.imu_rate_hz,
            args.imu_rate_hz > 0.0,
            "> 0",
        ),
        ("--imu-offset-s", args.imu_offset_s, true, "finite"),
        (
            "--gyro-noise",
            args.gyro_noise,
            args.gyro_noise >= 0.0,
            ">= 0",
        ),
        (
            "--accel-noise",
            args.accel_noise,
            args.accel_noise >= 0.0,
            ">= 0",
        ),
        ("--accel-bias", args.accel_bias, true, "finite"),
        (
            "--attitude-noise-deg",
            args.attitude_noise_deg,
            args.attitude_noise_deg >= 0.0,
            ">= 0",
        ),
    ];
    for (name, value, ok, requirement) in settings {
        if !(value.is_finite() && ok) {
            bail!("{name} {value} must be {requirement} and finite");
        }
    }
    let config = ImuConfig {
        rate_hz: args.imu_rate_hz,
        time_offset_s: args.imu_offset_s,
        gyro_noise_std_rad_per_s: args.gyro_noise,
        gyro_bias_rad_per_s: args.gyro_bias,
        accel_noise_std_mps2: args.accel_noise,
        accel_bias_mps2: args.accel_bias,
        attitude_noise_std_rad: args.attitude_noise_deg.to_radians(),
        // Not the pixel noise's sequence.
        seed: args.seed ^ 0x1A5E_ED00_0000_0001,
    };
    Imu::new(config).context("invalid IMU settings")?;
    Ok(config)
}

/// The simulated IMU's log over the frames' span `[0, end_s]`, as `imu.csv`.
fn imu_log(config: ImuConfig, flight: &Flight, end_s: f64) -> Result<String> {
    if end_s * config.rate_hz > MAX_IMU_SAMPLES {
        bail!(
            "--imu-rate-hz {} over {end_s} s is more than {MAX_IMU_SAMPLES} IMU samples",
            config.rate_hz
        );
    }
    let mut imu = Imu::new(config).context("invalid IMU settings")?;
    let mut csv = String::from(IMU_CSV_HEADER);
    for t_s in imu.sample_times(0.0, end_s).context("IMU span")? {
        let state = flight
            .state_at(t_s)
            .with_context(|| format!("IMU sample at t = {t_s} s"))?;
        let ImuSample {
            t_s,
            gyro_rad_per_s: [gyro_x, gyro_y, gyro_z],
            roll_rad,
            pitch_rad,
            accel_mps2,
        } = imu.sample(t_s, &state.imu_truth());
        csv.push_str(&format!(
            "{t_s},{gyro_x},{gyro_y},{gyro_z},{roll_rad},{pitch_rad},{accel_mps2}\n"
        ));
    }
    Ok(csv)
}

/// Parses "X,Y,Z" into three numbers.
fn parse_triple(text: &str) -> Result<[f64; 3], String> {
    let values: Vec<f64> = text
        .split(',')
        .map(|part| part.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|error| format!("expected X,Y,Z numbers: {error}"))?;
    let triple: [f64; 3] = values
        .try_into()
        .map_err(|values: Vec<f64>| format!("expected 3 numbers X,Y,Z, got {}", values.len()))?;
    if triple.iter().all(|value| value.is_finite()) {
        Ok(triple)
    } else {
        Err(String::from("expected 3 finite numbers X,Y,Z"))
    }
}

/// Number of frames from `--frames` or `--duration` (default 60).
fn frame_count(args: &RenderArgs) -> Result<usize> {
    if !(args.fps.is_finite() && args.fps > 0.0) {
        bail!("--fps {} must be a finite number > 0", args.fps);
    }
    let count = match (args.frames, args.duration) {
        (Some(frames), _) => frames,
        (None, Some(duration_s)) => {
            if !(duration_s.is_finite() && duration_s >= 0.0) {
                bail!("--duration {duration_s} must be a finite number >= 0");
            }
            let frames = (duration_s * args.fps).round() + 1.0;
            if frames > MAX_FRAMES as f64 {
                bail!(
                    "--duration {duration_s} s at {} fps is more than {MAX_FRAMES} frames",
                    args.fps
                );
            }
            frames as usize
        }
        (None, None) => 60,
    };
    if count == 0 || count > MAX_FRAMES {
        bail!("the number of frames must be between 1 and {MAX_FRAMES}, not {count}");
    }
    Ok(count)
}

/// The built-in texture named by `--texture`, or the image file it names.
fn load_texture(args: &RenderArgs) -> Result<Texture> {
    if let Ok(kind) = TextureKind::from_str(&args.texture) {
        return Texture::procedural(kind, args.texture_px, args.texture_size_m, args.seed)
            .with_context(|| format!("cannot make the {} texture", kind.name()));
    }
    let path = Path::new(&args.texture);
    let name = path.display();
    if !path.is_file() {
        let kinds: Vec<&str> = TextureKind::ALL.iter().map(|kind| kind.name()).collect();
        bail!(
            "--texture {name}: not one of {}, and not an image file",
            kinds.join(", ")
        );
    }
    let image = decode_gray(path).with_context(|| format!("--texture {name}"))?;
    let (width, height) = (image.width() as usize, image.height() as usize);
    Texture::from_gray(image.as_raw(), width, height, args.texture_size_m)
        .with_context(|| format!("texture image {name}"))
}
