//! Fuzz the weights loader (`--weights FILE`, the page's weight upload): any bytes, or the
//! shipped heat weights with bytes overwritten, cut short or both (so that the search gets
//! past the burnpack header into the metadata and the tensors), through
//! [`weights::config_of`] and [`weights::from_bytes_any`]. An error is fine; a panic, a hang
//! or a large allocation (libFuzzer's `-rss_limit_mb`) is a bug.
#![no_main]

use heatplan::learned::model::{device, weights, PRETRAINED_BPK};
use libfuzzer_sys::arbitrary::{self, Arbitrary};
use libfuzzer_sys::fuzz_target;

#[derive(Arbitrary, Debug)]
struct Input {
    /// 0: `bytes` as they are; 1: the shipped weights with `edits`; 2: the same, cut to `cut`.
    mode: u8,
    edits: Vec<(u32, u8)>,
    cut: u32,
    bytes: Vec<u8>,
}

fuzz_target!(|input: Input| {
    let bytes = match input.mode % 3 {
        0 => input.bytes,
        mode => {
            let mut b = PRETRAINED_BPK.to_vec();
            for (at, v) in input.edits.iter().take(16) {
                let i = *at as usize % b.len();
                b[i] = *v;
            }
            if mode == 2 {
                b.truncate(input.cut as usize % (b.len() + 1));
            }
            b
        }
    };
    if weights::config_of(&bytes).is_ok() {
        let _ = weights::from_bytes_any(&bytes, &device());
    }
});
