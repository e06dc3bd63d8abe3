//! `looming render`: a synthetic downward-camera sequence with ground truth.
//!
//! Renders a prescribed vertical trajectory (constant divergence, constant
//! velocity or oscillation; see `looming_sim::trajectory`) over a tiled
//! ground texture with the `looming_sim::camera` renderer, and writes a
//! sequence directory (see [`crate::io::sequence`]): `frame_NNNNN.png` and
//! `frames.csv` with `file,t,height,velocity,divergence,x,y` (s, m, m/s,
//! 1/s, m). Frames are at `t = k / fps`. The folder appears whole or not
//! at all.

use std::path::{Path, PathBuf};
use std::str::FromStr as _;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use looming_sim::camera::{
    BrightnessChange, CameraPose, DEFAULT_PROCEDURAL_SIZE_PX, DEFAULT_TEXTURE_WIDTH_M,
    PinholeCamera, RenderOptions, Renderer, Texture, TextureKind,
};
use looming_sim::trajectory::Trajectory;

use crate::io::sequence::{SequenceWriter, TruthRow, frame_file_name};

/// Most frames one call renders (about 9 hours at 30 fps).
const MAX_FRAMES: usize = 1_000_000;

/// Arguments of `looming render`.
#[derive(Debug, Args)]
#[command(
    after_help = "Example: looming render out/approach --trajectory constant-divergence \
    --height0 2 --divergence -0.3 --duration 2 --texture coarse --noise 2"
)]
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
    /// Horizontal drift speed along the image's u axis (m/s).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    drift_x: f64,
    /// Horizontal drift speed along the image's v axis (m/s).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    drift_y: f64,
    /// Frame rate (frames per second); frame k is at t = k / fps.
    #[arg(long, allow_negative_numbers = true, default_value_t = 30.0)]
    fps: f64,
    /// Number of frames [default: 60].
    #[arg(long, conflicts_with = "duration")]
    frames: Option<usize>,
    /// Duration (s): frames from t = 0 to t = duration.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Ground texture: fine, coarse (gravel), low-contrast, checker, grass, or an
    /// image file (PNG/JPEG; write ./fine for a file named like a kind).
    #[arg(long, default_value = "fine")]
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
    /// Replace OUT_DIR if it exists and is not empty (once the new one is complete).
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
    /// Z = Z0 + A sin(2π t / T).
    Oscillation,
}

/// Runs `looming render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    let trajectory = match args.trajectory {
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
    trajectory.validate().context("invalid trajectory")?;
    let frame_count = frame_count(args)?;
    for (name, value) in [("--drift-x", args.drift_x), ("--drift-y", args.drift_y)] {
        if !value.is_finite() {
            bail!("{name} {value} must be finite");
        }
    }
    // Ground truth of every frame first: refuse before writing anything.
    let truth = (0..frame_count)
        .map(|index| {
            let t_s = index as f64 / args.fps;
            let state = trajectory
                .state_at(t_s)
                .with_context(|| format!("frame {index} (t = {t_s} s)"))?;
            Ok(TruthRow {
                t_s,
                height_m: state.height_m,
                velocity_mps: state.velocity_mps,
                divergence_per_s: state.divergence_per_s,
                x_m: args.drift_x * t_s,
                y_m: args.drift_y * t_s,
            })
        })
        .collect::<Result<Vec<_>>>()?;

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
    for (index, row) in truth.iter().enumerate() {
        let pose = CameraPose {
            x_m: row.x_m,
            y_m: row.y_m,
            ..CameraPose::at_height(row.height_m)
        };
        renderer
            .render(&texture, pose, row.t_s, index as u64, &mut frame)
            .with_context(|| format!("frame {index} (t = {} s)", row.t_s))?;
        let file_name = frame_file_name(index, frame_count);
        writer.write_frame(&file_name, &frame, camera.width_px, camera.height_px, row)?;
    }
    writer.finish()?;
    eprintln!(
        "wrote {frame_count} frames ({}×{} px) to {}",
        camera.width_px,
        camera.height_px,
        args.out_dir.display()
    );
    Ok(())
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
    let image = image::ImageReader::open(path)
        .with_context(|| {
            let kinds: Vec<&str> = TextureKind::ALL.iter().map(|kind| kind.name()).collect();
            format!(
                "--texture {name}: not one of {}, and cannot open it as an image",
                kinds.join(", ")
            )
        })?
        .with_guessed_format()
        .with_context(|| format!("cannot read texture image {name}"))?
        .decode()
        .with_context(|| format!("cannot decode texture image {name}"))?
        .into_luma8();
    let (width, height) = (image.width() as usize, image.height() as usize);
    Texture::from_gray(image.as_raw(), width, height, args.texture_size_m)
        .with_context(|| format!("texture image {name}"))
}
