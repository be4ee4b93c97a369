//! Fuzz the page's API inputs natively: a sequence of calls on a [`Session`] (what `src/web.rs`
//! forwards from JavaScript) with arbitrary maps, goals, start regions, scenario bytes, seeds,
//! particle counts and step counts. Errors are fine; a panic or a hang is a bug. The learned
//! fields are left out (a forward pass per call would slow the search a thousandfold); they
//! take no user input but the map, which the exact field reads the same way.
#![no_main]

use heatplan::learned::fields::FieldKind;
use heatplan::app::session::{self, Session};
use libfuzzer_sys::arbitrary::{self, Arbitrary};
use libfuzzer_sys::fuzz_target;

#[derive(Arbitrary, Debug)]
enum Op {
    /// `set_map(mask, goals, starts_kind, starts)`: the mask as bits (repeated to 64 x 64).
    SetMap { mask: Vec<u8>, goals: Vec<f32>, kind: u8, starts: Vec<f32> },
    LoadScenario(Vec<u8>),
    SetField(bool),
    Compute,
    Reset { n: u16, seed: String },
    Step(u16),
    Inspect,
    Parse { level: usize, seed: String, xy: Vec<f32> },
}

fuzz_target!(|ops: Vec<Op>| {
    let mut s = Session::new();
    for op in ops.into_iter().take(16) {
        match op {
            Op::SetMap { mask, goals, kind, starts } => {
                let bits: Vec<bool> = if mask.is_empty() {
                    vec![false; heatplan::params::CELLS]
                } else {
                    (0..heatplan::params::CELLS).map(|i| mask[(i / 8) % mask.len()] >> (i % 8) & 1 == 1).collect()
                };
                let kind = ["anywhere", "rect", "points", "bogus"][kind as usize % 4];
                let (Ok(goals), Ok(starts)) = (session::points(heatplan::method::map::Grid::PAPER, "goals", &goals), session::starts_from(heatplan::method::map::Grid::PAPER, kind, &starts)) else { continue };
                let _ = s.set_map(bits, goals, starts);
            }
            Op::LoadScenario(bytes) => {
                let _ = s.load_scenario(&bytes);
            }
            Op::SetField(gaussian) => s.set_field(if gaussian { FieldKind::Gaussian } else { FieldKind::Exact }),
            Op::Compute => {
                let _ = s.compute();
            }
            Op::Reset { n, seed } => {
                if let Ok(seed) = session::parse_seed(&seed) {
                    let _ = s.reset((n as usize) % 2000, seed);
                }
            }
            Op::Step(k) => {
                let _ = s.step(k as usize % 300);
            }
            Op::Inspect => {
                let _ = (s.counts(), s.goal_states(), s.metrics(), s.warnings(), s.level(), s.iteration());
                let _ = s.scenario_json("fuzz", 100, 1, false);
            }
            Op::Parse { level, seed, xy } => {
                let _ = (session::level_index(level), session::parse_seed(&seed), session::points(heatplan::method::map::Grid::PAPER, "p", &xy));
                let _ = s.score(level % 12).map(|v| v.len());
            }
        }
    }
});
