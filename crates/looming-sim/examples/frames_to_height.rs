//! From camera frames to height: frames → [`Pipeline`] → [`Autopilot`] →
//! height and velocity, on a rendered flight.
//!
//! The flight is a hover that oscillates ±0.25 m around 2 m with a 2 s
//! period, rendered over the built-in `fine` ground texture by the
//! simulator's pinhole camera at 30 frames per second. The vehicle's
//! acceleration is known (its commanded input, the efference copy); the
//! estimator starts 50 % off, at 3 m. In your own code the frames come
//! from your camera and the acceleration from your controller or IMU.
//!
//! Prints the estimate against the truth once a second and the height
//! error after 5 s; exits with status 1 if that error exceeds 5 %.
//!
//! ```sh
//! cargo run --release -p looming-sim --example frames_to_height
//! ```

use core::f64::consts::TAU;

use looming_core::estimation::{Estimator, EstimatorConfig};
use looming_core::flight::{Autopilot, ExternalInput, LoopConfig};
use looming_sim::camera::{
    CameraPose, PinholeCamera, RenderOptions, Renderer, Texture, TextureKind,
};
use looming_vision::{GrayImage, Pipeline, PipelineConfig};

const FPS: f64 = 30.0;
const DURATION_S: f64 = 20.0;
const MEAN_HEIGHT_M: f64 = 2.0;
const AMPLITUDE_M: f64 = 0.25;
const PERIOD_S: f64 = 2.0;

/// The true height (m) and acceleration (m/s²) at `t_s`.
fn truth(t_s: f64) -> (f64, f64) {
    let w = TAU / PERIOD_S;
    let height_m = MEAN_HEIGHT_M + AMPLITUDE_M * (w * t_s).sin();
    let accel_mps2 = -AMPLITUDE_M * w * w * (w * t_s).sin();
    (height_m, accel_mps2)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let camera = PinholeCamera::default();
    let (width_px, height_px) = (camera.width_px, camera.height_px);
    let mut renderer = Renderer::new(camera, RenderOptions::default())?;
    let texture = Texture::procedural(TextureKind::Fine, 1024, 4.0, 1)?;
    let mut frame = vec![0u8; width_px * height_px];
    let mut pipeline = Pipeline::new(PipelineConfig::default())?;

    let estimator = Estimator::new(&EstimatorConfig {
        height_m: 1.5 * MEAN_HEIGHT_M,
        var_height: 4.0,
        var_velocity: 1.0,
        accel_noise_var: 0.01,
        divergence_noise_var: 1e-4,
        ..EstimatorConfig::default()
    })?;
    let config = LoopConfig {
        low_pass_time_constant_s: 0.0,
        first_step_s: 1.0 / FPS,
    };
    let mut autopilot = Autopilot::new(estimator, ExternalInput::default(), config)?;

    let (mut sum_sq, mut count) = (0.0, 0u32);
    let frames = (DURATION_S * FPS) as u64;
    println!("   t (s)   true Z (m)   est Z (m)   est Vz (m/s)   tracked");
    for frame_index in 0..frames {
        let t_s = frame_index as f64 / FPS;
        let (height_m, _) = truth(t_s);
        renderer.render(
            &texture,
            CameraPose::at_height(height_m),
            t_s,
            frame_index,
            &mut frame,
        )?;
        let image = GrayImage::new(&frame, width_px, height_px, width_px)?;
        let measurement = pipeline.process(image, t_s)?;
        // The acceleration that acts until the next frame (its mean over
        // the interval, sampled at the middle).
        let (_, accel_mps2) = truth(t_s + 0.5 / FPS);
        autopilot.pilot_mut().set(accel_mps2);
        let step = autopilot.on_sample(t_s, measurement.divergence_per_s)?;
        let estimate = step.estimate.state;
        if frame_index % FPS as u64 == 0 {
            println!(
                "{t_s:8.2} {height_m:12.3} {:11.3} {:14.3} {:9}",
                estimate.height_m, estimate.velocity_mps, measurement.tracked
            );
        }
        if t_s >= 5.0 {
            sum_sq += ((estimate.height_m - height_m) / height_m).powi(2);
            count += 1;
        }
    }
    let rms_percent = 100.0 * (sum_sq / f64::from(count.max(1))).sqrt();
    println!("height error after 5 s: {rms_percent:.2} % RMS");
    if rms_percent > 5.0 {
        std::process::exit(1);
    }
    Ok(())
}
