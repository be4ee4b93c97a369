//! Fuzz the map import (`heatplan import` and the page's file drop): up to three files of any
//! names and bytes through [`import::import_files`] with arbitrary options (format, size, crop,
//! pooling, radius, threshold, goals). The first file's bytes are often prefixed with a real
//! header (`P5`, a `.map` header, a ROS YAML naming the second file, a PNG signature) so that
//! the search gets past the format checks. An error is fine; a panic, a hang or an oversized
//! allocation (libFuzzer's `-rss_limit_mb`) is a bug.
#![no_main]

use heatplan::io::import::{self, Format, Pool, ScenarioOptions, Target, Unknown};
use libfuzzer_sys::arbitrary::{self, Arbitrary};
use libfuzzer_sys::fuzz_target;

#[derive(Arbitrary, Debug)]
struct Input {
    header: u8,
    files: Vec<(String, Vec<u8>)>,
    format: u8,
    size: Option<(u16, u16, u8)>,
    crop: Option<[u16; 4]>,
    pool: u8,
    radius: u8,
    threshold: Option<f32>,
    negate: Option<bool>,
    unknown: Option<bool>,
    goals: Vec<(f32, f32)>,
    seed: u64,
}

const HEADERS: [&[u8]; 6] = [
    b"",
    b"P5\n",
    b"type octile\nheight ",
    b"image: b.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    b"\x89PNG\r\n\x1a\n",
    b"P2\n",
];

fuzz_target!(|input: Input| {
    let mut files: Vec<(String, Vec<u8>)> = input.files.into_iter().take(3).collect();
    if let Some(first) = files.first_mut() {
        let mut bytes = HEADERS[input.header as usize % HEADERS.len()].to_vec();
        bytes.extend_from_slice(&first.1);
        first.1 = bytes;
    }
    let size = input.size.map(|(w, h, kind)| match kind % 3 {
        0 => Target::Longest(w as usize),
        1 => Target::Cells(w as usize, h as usize),
        _ => Target::CellM(w as f32 / 100.0),
    });
    let opts = ScenarioOptions {
        format: [Format::Auto, Format::Ros, Format::MovingAi, Format::Image][input.format as usize % 4],
        size,
        crop: input.crop.map(|c| c.map(|v| v as usize)),
        pool: [Pool::Any, Pool::Majority, Pool::Nearest][input.pool as usize % 3],
        radius: input.radius as usize % 10,
        threshold: input.threshold,
        negate: input.negate,
        unknown: input.unknown.map(|free| if free { Unknown::Free } else { Unknown::Obstacle }),
        goals: input.goals.into_iter().take(4).map(|(x, y)| [x, y]).collect(),
        particles: 100,
        seed: input.seed,
        ..Default::default()
    };
    if let Ok((scenario, _report)) = import::import_files(&files, &opts) {
        // What an import writes must load as a scenario.
        let json = scenario.to_json();
        if let Err(e) = heatplan::io::scenario::load(json.as_bytes()) {
            panic!("an imported scenario does not load: {e}");
        }
    }
});
