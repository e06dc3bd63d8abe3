//! Running a scenario: the sensor–estimator–controller loop over the
//! vehicle physics.
//!
//! At each sensor sample `t_k = k / sample_rate_hz` the sensor measures
//! the divergence of the true state, the EKF steps with it (predicting
//! over the interval with the command it was told was held), the strategy
//! computes the command μ_k from the measurement or the estimates, the
//! EKF is told μ_k is held until `t_(k+1)`, and the physics integrates μ_k
//! at `physics_rate_hz` until the next sample or ground contact (Z ≤ 0).
//! The estimator never sees the truth.

mod error;
mod strategy;

pub use error::SimError;

use looming_core::estimation::{Covariance2, DivergenceEkf, EkfConfig, StateAndCovariance};
use looming_core::model::DoubleIntegrator;
use looming_core::rng::SplitMix64;

use crate::scenario::Scenario;
use crate::trace::{RunTrace, Sample, Touchdown};
use strategy::Controller;

/// Runs every run of `scenario`; `on_progress(done, total)` is called after
/// each sample.
///
/// # Examples
///
/// ```
/// use looming_sim::scenario::{Scenario, builtin};
///
/// let scenario = Scenario::from_toml(builtin("fig3").unwrap())?;
/// let runs = looming_sim::run::simulate(&scenario, |_, _| {})?;
/// let last = runs[0].samples.last().unwrap();
/// assert!(last.height_m < 0.5 * scenario.vehicle.height_m);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn simulate(
    scenario: &Scenario,
    mut on_progress: impl FnMut(usize, usize),
) -> Result<Vec<RunTrace>, SimError> {
    scenario.validate()?;
    let run = simulate_run(scenario, &scenario.name, &mut on_progress)?;
    Ok(vec![run])
}

/// Number of sensor samples in `scenario` (including the one at t = 0).
pub fn sample_count(scenario: &Scenario) -> usize {
    // The tolerance keeps 149.95 s at 20 Hz at 3000 samples despite rounding.
    (scenario.duration_s * scenario.sample_rate_hz + 1e-9).floor() as usize + 1
}

fn simulate_run(
    scenario: &Scenario,
    name: &str,
    on_progress: &mut impl FnMut(usize, usize),
) -> Result<RunTrace, SimError> {
    let sample_dt_s = 1.0 / scenario.sample_rate_hz;
    let substeps = (scenario.physics_rate_hz / scenario.sample_rate_hz)
        .round()
        .max(1.0) as usize;
    let physics_dt_s = sample_dt_s / substeps as f64;
    let total = sample_count(scenario);

    let mut vehicle =
        DoubleIntegrator::new(scenario.vehicle.height_m, scenario.vehicle.velocity_mps);
    let mut noise = SplitMix64::new(scenario.sensor.seed);
    let estimator = &scenario.estimator;
    let mut ekf = DivergenceEkf::new(
        EkfConfig {
            accel_noise_var: estimator.accel_noise_var,
            divergence_noise_var: estimator.divergence_noise_var,
            height_floor_m: None,
        },
        StateAndCovariance {
            height_m: estimator.height_m,
            velocity_mps: estimator.velocity_mps,
            covariance: Covariance2::diagonal(estimator.var_height, estimator.var_velocity),
        },
    )
    .map_err(|source| SimError::Estimator { t_s: 0.0, source })?;
    let mut controller = Controller::new(&scenario.strategy);

    let mut samples = Vec::with_capacity(total);
    let mut touchdown = None;
    for sample_index in 0..total {
        let t_s = sample_index as f64 * sample_dt_s;
        let divergence_per_s = vehicle.divergence_per_s();
        let measured = divergence_per_s + scenario.sensor.noise_std_per_s * noise.next_gaussian();
        let divergence_measured_per_s = Some(measured);
        let estimate = ekf
            .step(t_s, 0.0, divergence_measured_per_s)
            .map_err(|source| SimError::Estimator { t_s, source })?;
        let command = controller
            .command(t_s, sample_dt_s, divergence_measured_per_s, &estimate.state)
            .map_err(|source| SimError::Controller { t_s, source })?;
        ekf.hold_input(command.accel_mps2)
            .map_err(|source| SimError::Estimator { t_s, source })?;
        samples.push(Sample {
            t_s,
            height_m: vehicle.height_m,
            velocity_mps: vehicle.velocity_mps,
            divergence_per_s,
            divergence_measured_per_s,
            height_est_m: estimate.state.height_m,
            velocity_est_mps: estimate.state.velocity_mps,
            innovation_per_s: estimate.innovation_per_s,
            accel_cmd_mps2: command.accel_mps2,
            height_ref_m: command.height_ref_m,
            phase: command.phase,
        });
        on_progress(sample_index + 1, total);
        if sample_index + 1 == total {
            break;
        }
        for substep in 0..substeps {
            let before = vehicle;
            vehicle.step(command.accel_mps2, physics_dt_s);
            if vehicle.height_m <= 0.0 {
                // Linear interpolation of the contact within the substep.
                let fraction = before.height_m / (before.height_m - vehicle.height_m);
                touchdown = Some(Touchdown {
                    time_s: t_s + (substep as f64 + fraction) * physics_dt_s,
                    speed_mps: (before.velocity_mps
                        + fraction * (vehicle.velocity_mps - before.velocity_mps))
                        .abs(),
                });
                break;
            }
        }
        if touchdown.is_some() {
            break;
        }
    }
    Ok(RunTrace {
        name: name.to_owned(),
        samples,
        touchdown,
    })
}
