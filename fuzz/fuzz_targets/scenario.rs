//! Fuzz the scenario parser: any bytes through `scenario::parse_bytes`, `Scenario::to_scene` and
//! a bounded `Sampler::new`. Errors are fine; a panic, a hang or a sampler error on a scenario
//! that validated is a bug.
#![no_main]

use heatplan::params::SamplerParams;
use heatplan::method::sampler::Sampler;
use heatplan::io::scenario::parse_bytes;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(scenario) = parse_bytes(data) else { return };
    // The way back parses to the same scenario.
    let again = parse_bytes(scenario.to_json().as_bytes()).expect("to_json parses back");
    assert_eq!(again.to_json(), scenario.to_json());
    let Ok((scene, _warnings)) = scenario.to_scene() else { return };
    // Bounded: at most 1,000 particles whatever the file asks.
    let n = scenario.particles().min(1000);
    if let Err(e) = Sampler::new(&scene, n, SamplerParams::default(), scenario.seed()) {
        panic!("a validated scenario did not sample: {e}");
    }
});
