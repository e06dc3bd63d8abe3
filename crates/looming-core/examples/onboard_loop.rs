//! A minimal on-board loop with no heap: a constant-divergence landing
//! with the paper's touchdown handling, flown by [`Autopilot`] on a
//! simulated vertical double integrator with a noisy divergence sensor.
//!
//! Everything the loop holds lives on the stack; a counting allocator
//! checks that not one allocation happens while it flies (the process
//! exits with status 1 if one does, or if the landing fails).
//!
//! ```sh
//! cargo run --release -p looming-core --example onboard_loop
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use looming_core::control::PiGains;
use looming_core::estimation::{Estimator, EstimatorConfig};
use looming_core::flight::{Autopilot, LoopConfig};
use looming_core::landing::{Lander, LandingConfig, LandingStrategy, TouchdownConfig};
use looming_core::model::DoubleIntegrator;
use looming_core::rng::SplitMix64;

/// Counts every allocation made through it.
struct CountingAllocator;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Camera and control rate (Hz).
const RATE_HZ: f64 = 30.0;
/// Divergence noise of the sensor (1/s, one standard deviation).
const NOISE_STD_PER_S: f64 = 0.01;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dt_s = 1.0 / RATE_HZ;
    // The EKF's guess is 50 % off: it starts at 3 m, the vehicle at 2 m.
    let estimator = Estimator::new(&EstimatorConfig {
        height_m: 3.0,
        var_height: 4.0,
        var_velocity: 1.0,
        accel_noise_var: 0.01,
        divergence_noise_var: NOISE_STD_PER_S * NOISE_STD_PER_S,
        height_floor_m: Some(0.02),
        ..EstimatorConfig::default()
    })?;
    let lander = Lander::new(LandingConfig {
        strategy: LandingStrategy::ConstantDivergence {
            setpoint_per_s: -0.3,
            gains: PiGains { kp: 1.5, ki: 0.2 },
        },
        touchdown: Some(TouchdownConfig::default()),
        accel_limit_mps2: 3.0,
        dither: None,
    });
    let config = LoopConfig {
        low_pass_time_constant_s: looming_core::filter::DIVERGENCE_LOW_PASS_S,
        first_step_s: dt_s,
    };
    let mut autopilot = Autopilot::new(estimator, lander, config)?;
    let mut vehicle = DoubleIntegrator::new(2.0, 0.0);
    let mut noise = SplitMix64::new(7);

    let allocations_before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut touchdown = None;
    let mut sample_index = 0u32;
    while sample_index < 60 * RATE_HZ as u32 {
        let t_s = f64::from(sample_index) * dt_s;
        let measured = vehicle.divergence_per_s() + NOISE_STD_PER_S * noise.next_gaussian();
        let step = autopilot.on_sample(t_s, Some(measured))?;
        vehicle.step(step.command.accel_mps2, dt_s);
        if vehicle.height_m <= 0.0 {
            touchdown = Some((t_s + dt_s, -vehicle.velocity_mps));
            break;
        }
        sample_index += 1;
    }
    let allocations = ALLOCATIONS.load(Ordering::Relaxed) - allocations_before;

    let estimate = autopilot.estimator().state();
    println!("allocations while flying: {allocations}");
    match touchdown {
        Some((time_s, speed_mps)) => {
            println!("touchdown after {time_s:.2} s at {speed_mps:.3} m/s");
            println!(
                "last estimate: {:.3} m, {:.3} m/s",
                estimate.height_m, estimate.velocity_mps
            );
        }
        None => println!("no touchdown within 60 s"),
    }
    let landed_softly = matches!(touchdown, Some((_, speed_mps)) if speed_mps < 0.5);
    if allocations != 0 || !landed_softly {
        std::process::exit(1);
    }
    Ok(())
}
