//! Running a scenario: the flight loop over the vehicle physics.
//!
//! At each sensor sample `t_k = k / sample_rate_hz` the sensor measures
//! the true state (an ideal divergence, or a rendered camera frame through
//! the vision pipeline), and the core's flight loop
//! ([`looming_core::flight::Autopilot`]) takes that raw measurement:
//! it filters it, steps the estimator, asks the strategy for the command
//! μ_k and holds it as the efference copy (the loop's rules are in its
//! docs: they are the same on board). The vehicle integrates μ_k —
//! through its own lag, bias, drag and gusts — until the next sample or
//! ground contact: in one exact step, or at `physics_rate_hz` when it has
//! gusts or attitude dynamics ([`physics_steps_per_sample`]). The
//! estimator and the controller never see the truth.
//!
//! With an IMU in the loop (`[sensor.imu]`), the physics steps are split
//! at the IMU's own ticks (`offset + k / rate`, not aligned with the
//! frames) so that each IMU sample reads the vehicle's state at its exact
//! time; the camera then derotates each frame with what the IMU measured
//! up to it. The efference copy stays the commanded μ unless
//! `estimator_input = "imu"`: the estimator's prediction over each sample
//! interval then integrates the IMU's mean vertical acceleration over it
//! ([`Autopilot::hold_measured_input`], just before the sample), bias and
//! noise included.
//!
//! With `[sensor] delay_samples = n`, each reading reaches the loop `n`
//! samples after it was taken ([`DelayLine`]): the processing delay of a
//! real vision pipeline, which sets (with the frame pair, the command hold
//! and the lags) the gain at which a divergence loop oscillates.
//!
//! A scenario with several runs runs them in parallel (rayon).
//!
//! [`fly`] runs one landing and hands each sample to a [`SampleSink`]
//! as it is made, so a caller decides what to keep: the whole trace
//! ([`simulate`] collects a `Vec<Sample>`), running figures only (a
//! sweep), or a file written as it goes.

mod strategy;

pub use crate::error::SimError;

use std::ops::ControlFlow;

use rayon::prelude::*;

use crate::scenario::{EstimatorInput, Scenario};
use crate::sensor::{DelayLine, ImuFeed, Sensor};
use crate::timing::SampleClock;
use crate::trace::{RunTrace, Sample, Touchdown};
use crate::vehicle::{Contact, Vehicle};
use looming_core::estimation::Estimator;
use looming_core::flight::{Autopilot, FlightError, LoopConfig};
pub use strategy::ScenarioPilot;

/// Runs every run of `scenario`; `on_samples(n)` is called as samples are
/// done (from several threads when there are several runs).
///
/// # Examples
///
/// ```
/// use looming_sim::scenario::{Scenario, builtin};
///
/// let scenario = Scenario::from_toml(builtin("fig3").unwrap())?;
/// let runs = looming_sim::run::simulate(&scenario, &|_| {})?;
/// let last = runs[0].samples.last().unwrap();
/// assert!(last.height_m < 0.5 * scenario.vehicle.height_m);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn simulate(
    scenario: &Scenario,
    on_samples: &(dyn Fn(u64) + Sync),
) -> Result<Vec<RunTrace>, SimError> {
    scenario.validate()?;
    scenario
        .expand_runs()
        .par_iter()
        .map(|(name, run)| simulate_run(run, name, on_samples))
        .collect()
}

/// Number of sensor samples in one run of `scenario` (including t = 0),
/// if it does not touch down first.
pub fn sample_count(scenario: &Scenario) -> usize {
    // The tolerance keeps 149.95 s at 20 Hz at 3000 samples despite rounding.
    (scenario.duration_s * scenario.sample_rate_hz + 1e-9).floor() as usize + 1
}

/// Physics steps per sample interval: `physics_rate_hz / sample_rate_hz`
/// for a vehicle with gusts or attitude dynamics, and 1 for the others,
/// whose step over a whole control period is exact
/// ([`Vehicle::needs_physics_steps`]).
pub fn physics_steps_per_sample(scenario: &Scenario, vehicle: &Vehicle) -> usize {
    if vehicle.needs_physics_steps() {
        (scenario.physics_rate_hz / scenario.sample_rate_hz)
            .round()
            .max(1.0) as usize
    } else {
        1
    }
}

/// Samples in all runs of `scenario`, for progress reporting.
pub fn total_sample_count(scenario: &Scenario) -> usize {
    sample_count(scenario) * scenario.runs.len().max(1)
}

fn simulate_run(
    scenario: &Scenario,
    name: &str,
    on_samples: &(dyn Fn(u64) + Sync),
) -> Result<RunTrace, SimError> {
    let mut samples = Vec::with_capacity(sample_count(scenario));
    let end = fly(scenario, &mut samples, on_samples)?;
    Ok(RunTrace {
        name: name.to_owned(),
        samples,
        touchdown: end.touchdown,
    })
}

/// Where the samples of a run go, one at a time, in time order.
pub trait SampleSink {
    /// Takes one sample; [`ControlFlow::Break`] ends the run after it
    /// (e.g. a sweep that has seen the vehicle fly away).
    fn record(&mut self, sample: &Sample) -> ControlFlow<()>;
}

impl SampleSink for Vec<Sample> {
    fn record(&mut self, sample: &Sample) -> ControlFlow<()> {
        self.push(*sample);
        ControlFlow::Continue(())
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunEnd {
    /// Ground contact, if the vehicle touched down.
    pub touchdown: Option<Touchdown>,
    /// Samples made.
    pub samples: usize,
    /// Time of the last sample (s).
    pub last_sample_s: f64,
    /// The sink ended the run early.
    pub stopped: bool,
}

/// Flies one run of `scenario` (the scenario as given: its `[[runs]]`
/// are not expanded, see [`Scenario::expand_runs`]), handing every
/// sample to `sink`; `on_samples(n)` is called as samples are done.
/// Divergence-valued settings are taken in the scenario's
/// [`crate::scenario::DivergenceConvention`].
pub fn fly(
    scenario: &Scenario,
    sink: &mut impl SampleSink,
    on_samples: &(dyn Fn(u64) + Sync),
) -> Result<RunEnd, SimError> {
    let converted;
    let scenario = if scenario.divergence_convention.scale() == 1.0 {
        scenario
    } else {
        converted = scenario.in_project_convention();
        &converted
    };
    let sample_dt_s = 1.0 / scenario.sample_rate_hz;
    let total = sample_count(scenario);
    let mut clock = SampleClock::new(&scenario.timing, scenario.sample_rate_hz);

    let mut vehicle = Vehicle::new(&scenario.vehicle);
    let substeps = physics_steps_per_sample(scenario, &vehicle);
    let mut sensor = Sensor::new(&scenario.sensor)?;
    let estimator = Estimator::new(&scenario.estimator)
        .map_err(|source| SimError::Estimator { t_s: 0.0, source })?;
    let loop_config = LoopConfig {
        low_pass_time_constant_s: scenario.sensor.low_pass_time_constant_s(),
        first_step_s: sample_dt_s,
    };
    let mut autopilot = Autopilot::new(estimator, ScenarioPilot::new(scenario)?, loop_config)
        .map_err(flight_error)?;
    let mut delay = DelayLine::new(scenario.sensor.delay_samples());

    let mut touchdown = None;
    let mut reported = 0u64;
    let mut made = 0usize;
    let mut last_sample_s = 0.0;
    let mut stopped = false;
    let mut previous_s = 0.0;
    for sample_index in 0..total {
        let t_s = clock.sample_time_s(sample_index);
        if let Some(imu) = sensor.imu_mut() {
            while imu.next_time_s() <= t_s {
                imu.record(&vehicle.imu_truth());
            }
        }
        if scenario.estimator_input == EstimatorInput::Imu
            && sample_index > 0
            && let Some(accel_mps2) = sensor.imu_mut().and_then(|imu| {
                let from_s = if clock.is_regular() {
                    t_s - sample_dt_s
                } else {
                    previous_s
                };
                imu.mean_accel_mps2(from_s, t_s)
            })
        {
            autopilot
                .hold_measured_input(accel_mps2)
                .map_err(flight_error)?;
        }
        let reading = delay.pass(sensor.measure(t_s, &vehicle)?);
        let step = autopilot
            .on_measurement(t_s, reading.divergence_per_s, reading.uncertainty_per_s)
            .map_err(flight_error)?;
        let command = step.command;
        let flow = sink.record(&Sample {
            t_s,
            height_m: vehicle.height_m,
            velocity_mps: vehicle.velocity_mps,
            divergence_per_s: vehicle.divergence_per_s(),
            divergence_measured_per_s: step.divergence_per_s,
            height_est_m: step.estimate.state.height_m,
            velocity_est_mps: step.estimate.state.velocity_mps,
            accel_bias_est_mps2: step.accel_bias.map(|(bias_mps2, _)| bias_mps2),
            innovation_per_s: step.estimate.innovation_per_s,
            accel_cmd_mps2: command.accel_mps2,
            height_ref_m: command.height_ref_m,
            phase: command.phase,
            corners: reading.corners,
            tracked: reading.tracked,
            gain: command.gain,
            oscillation_covariance: command.oscillation_covariance,
            height_observed_m: command.height_observation.map(|o| o.height_m),
        });
        made += 1;
        last_sample_s = t_s;
        previous_s = t_s;
        if sample_index % 16 == 15 {
            on_samples(16);
            reported += 16;
        }
        if flow.is_break() {
            stopped = true;
            break;
        }
        if sample_index + 1 == total {
            break;
        }
        let interval_s = clock.interval_s(sample_index, t_s);
        // The contact and the start of the step it is counted from.
        let contact = if sensor.imu_mut().is_none() {
            vehicle
                .step_period(command.accel_mps2, interval_s, substeps)
                .map(|contact| (t_s, contact))
        } else {
            let physics_dt_s = interval_s / substeps as f64;
            (0..substeps).find_map(|substep| {
                let substep_s = t_s + substep as f64 * physics_dt_s;
                advance(
                    &mut vehicle,
                    command.accel_mps2,
                    substep_s,
                    physics_dt_s,
                    sensor.imu_mut(),
                )
                .map(|contact| (substep_s, contact))
            })
        };
        if let Some((from_s, contact)) = contact {
            touchdown = Some(Touchdown {
                time_s: from_s + contact.after_s,
                speed_mps: contact.speed_mps,
            });
            break;
        }
    }
    // Account for every sample of the run, including those it skipped by
    // touching down early.
    on_samples(total as u64 - reported);
    Ok(RunEnd {
        touchdown,
        samples: made,
        last_sample_s,
        stopped,
    })
}

/// Advances the vehicle `dt_s` seconds from `start_s` under
/// `accel_cmd_mps2`, recording the IMU (if any) at each of its ticks
/// before `start_s + dt_s` on the way; the contact's time is from
/// `start_s`.
fn advance(
    vehicle: &mut Vehicle,
    accel_cmd_mps2: f64,
    start_s: f64,
    dt_s: f64,
    imu: Option<&mut ImuFeed>,
) -> Option<Contact> {
    let Some(imu) = imu else {
        return vehicle.step(accel_cmd_mps2, dt_s);
    };
    let end_s = start_s + dt_s;
    let mut now_s = start_s;
    let from_start = |contact: Contact, now_s: f64| Contact {
        after_s: now_s - start_s + contact.after_s,
        ..contact
    };
    while imu.next_time_s() < end_s {
        let step_s = imu.next_time_s() - now_s;
        if step_s > 0.0 {
            if let Some(contact) = vehicle.step(accel_cmd_mps2, step_s) {
                return Some(from_start(contact, now_s));
            }
            now_s += step_s;
        }
        imu.record(&vehicle.imu_truth());
    }
    vehicle
        .step(accel_cmd_mps2, end_s - now_s)
        .map(|contact| from_start(contact, now_s))
}

/// The loop's error as the simulator's (with the sample's time).
fn flight_error(error: FlightError) -> SimError {
    match error {
        FlightError::Estimator { t_s, source } => SimError::Estimator { t_s, source },
        FlightError::Controller { t_s, source } => SimError::Controller { t_s, source },
        FlightError::InvalidConfig { parameter, value } => {
            SimError::InvalidLoop { parameter, value }
        }
    }
}
