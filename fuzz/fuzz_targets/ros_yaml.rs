//! Fuzz the ROS map_server YAML: any bytes, often behind a real map YAML's first lines (so
//! that the search reaches the fields, anchors, aliases and nesting), through
//! [`import::parse_ros_yaml`], then, when it parses, the image it names (a small PGM with any
//! pixels) through [`import::read_map`]. An error is fine; a panic, a hang or a large
//! allocation (a YAML whose aliases expand, libFuzzer's `-rss_limit_mb`) is a bug.
#![no_main]

use heatplan::io::import::{self, ImportOptions, Unknown};
use libfuzzer_sys::arbitrary::{self, Arbitrary};
use libfuzzer_sys::fuzz_target;

#[derive(Arbitrary, Debug)]
struct Input {
    header: u8,
    yaml: Vec<u8>,
    side: (u8, u8),
    pixels: Vec<u8>,
    free: bool,
}

const HEADERS: [&[u8]; 4] = [
    b"",
    b"image: map.pgm\n",
    b"image: map.pgm\nresolution: 0.05\n",
    b"image: map.pgm\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
];

fuzz_target!(|input: Input| {
    let mut yaml = HEADERS[input.header as usize % HEADERS.len()].to_vec();
    yaml.extend_from_slice(&input.yaml);
    let Ok(fields) = import::parse_ros_yaml("map.yaml", &yaml) else { return };
    assert!(fields.resolution > 0.0 && fields.free_thresh <= fields.occupied_thresh);
    let (w, h) = (input.side.0 as usize % 64 + 1, input.side.1 as usize % 64 + 1);
    let mut pgm = format!("P5\n{w} {h}\n255\n").into_bytes();
    pgm.extend((0..w * h).map(|i| input.pixels.get(i).copied().unwrap_or(0)));
    let image = import::base_name(&fields.image).to_string();
    let unknown = if input.free { Unknown::Free } else { Unknown::Obstacle };
    let opts = ImportOptions { unknown, ..ImportOptions::default() };
    if let Ok(map) = import::read_map(&[("map.yaml".to_string(), yaml), (image, pgm)], &opts) {
        assert_eq!((map.occupancy.width, map.occupancy.height), (w, h));
        assert_eq!(map.occupancy.obstacle.len(), w * h);
    }
});
