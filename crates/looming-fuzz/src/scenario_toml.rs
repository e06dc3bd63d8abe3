//! The scenario parser and validator (`looming simulate FILE.toml`) on the
//! bytes as text, then the size of the run it describes and, when the run
//! is small (an ideal sensor, at most [`MAX_SIMULATED_STEPS`] physics
//! steps in all), the simulation itself: whatever the validator accepts
//! must fly without a panic. And the sweep plan parser (`looming sweep
//! FILE.toml`), which reads the same format plus a `[sweep]` table, on the
//! same text.

use looming_sim::scenario::{Scenario, SensorConfig};
use looming_sim::sweep::Sweep;

/// Largest simulation run per input (physics steps over all runs): a
/// fraction of a second, so the fuzzer stays fast.
pub const MAX_SIMULATED_STEPS: f64 = 200_000.0;

/// Runs one input (see the module doc).
pub fn run(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(scenario) = Scenario::from_toml(text) {
        let samples = looming_sim::run::total_sample_count(&scenario) as f64;
        let steps = samples * (scenario.physics_rate_hz / scenario.sample_rate_hz).max(1.0);
        if matches!(scenario.sensor, SensorConfig::Ideal { .. }) && steps <= MAX_SIMULATED_STEPS {
            let _ = looming_sim::run::simulate(&scenario, &|_| {});
        }
    }
    let _ = Sweep::from_toml(text);
}
