//! The `scenario_toml` body of crates/looming-fuzz under libFuzzer (its module
//! doc says what the bytes feed).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| looming_fuzz::scenario_toml::run(data));
