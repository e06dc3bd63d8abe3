//! The scenario parser and validator (`looming simulate FILE.toml`) on the
//! bytes as text, then the size of the run it describes; and the sweep
//! plan parser (`looming sweep FILE.toml`), which reads the same format
//! plus a `[sweep]` table, on the same text.

use looming_sim::scenario::Scenario;
use looming_sim::sweep::Sweep;

/// Runs one input (see the module doc).
pub fn run(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(scenario) = Scenario::from_toml(text) {
        let _ = looming_sim::run::total_sample_count(&scenario);
    }
    let _ = Sweep::from_toml(text);
}
