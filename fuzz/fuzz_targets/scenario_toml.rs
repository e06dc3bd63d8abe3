//! The scenario parser and validator on arbitrary text, then the size of
//! the run it describes: an error or a scenario, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use looming_sim::scenario::Scenario;

fuzz_target!(|text: &str| {
    if let Ok(scenario) = Scenario::from_toml(text) {
        let _ = looming_sim::run::total_sample_count(&scenario);
    }
});
