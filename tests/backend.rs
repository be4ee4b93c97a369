//! The same model code on burn's two CPU backends: the shipped weights give the same fields on
//! Flex (the default) and on ndarray (compiled in beside it by `--features ndarray`), within a
//! stated tolerance.
//!
//! Every CPU backend of the build is compared against one reference,
//! `tests/data/backend-reference.json`, made on Flex (`HEATPLAN_BLESS_BACKEND=1 cargo test
//! --release --test backend` rewrites it). `make test` builds with both backends, so this one
//! run checks both, and the two agree with each other to twice the tolerance.

use heatplan::learned::generate::{self, Setting};
use heatplan::learned::model::{backend, Device, LearnedField, Target, PRETRAINED_BPK};
use heatplan::learned::render::input_planes;

/// Largest allowed difference, in the network's normalised output units (each level's field
/// divided by its typical size, so 1e-3 is a thousandth of a typical score).
const TOL: f32 = 2e-3;
/// Every STRIDE-th output value is kept in the reference (the file stays small).
const STRIDE: usize = 97;

fn shipped_on(device: &Device) -> LearnedField {
    LearnedField::from_bytes_on(PRETRAINED_BPK, Target::Heat, device.clone()).expect("shipped weights")
}

fn sampled_outputs(field: &LearnedField) -> Vec<Vec<f32>> {
    let scenes = [
        generate::episode(700_001, Setting::Uni),
        generate::episode(700_002, Setting::Multi),
        generate::episode(700_003, Setting::Unreachable),
        generate::rich_episode(700_004),
    ];
    scenes
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let planes = input_planes(&field.input_image(s, i as u64));
            let raw = field.raw_from_planes(&planes, 1);
            let scale = field.target().output_scale();
            // Channels 2l and 2l + 1 (x and y) belong to level l: 2 * CELLS values per level.
            let per_level = raw.len() / scale.len();
            raw.iter().enumerate().step_by(STRIDE).map(|(k, v)| v / scale[k / per_level]).collect()
        })
        .collect()
}

#[test]
fn shipped_weights_give_the_reference_fields_on_every_cpu_backend() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/backend-reference.json");
    let devices = backend::cpu_devices();
    assert_eq!(devices.len(), cfg!(feature = "flex") as usize + cfg!(feature = "ndarray") as usize);
    if std::env::var_os("HEATPLAN_BLESS_BACKEND").is_some() {
        let (name, flex) = &devices[0];
        assert_eq!(*name, "flex", "the reference is made on the Flex backend");
        std::fs::write(&path, serde_json::to_string(&sampled_outputs(&shipped_on(flex))).unwrap()).unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path).expect("tests/data/backend-reference.json (bless it on flex)");
    let want: Vec<Vec<f32>> = serde_json::from_str(&text).unwrap();
    for (name, device) in &devices {
        let field = shipped_on(device);
        let got = sampled_outputs(&field);
        assert_eq!(want.len(), got.len());
        let mut worst = 0.0f32;
        for (w, g) in want.iter().zip(&got) {
            assert_eq!(w.len(), g.len(), "reference made with other weights? re-bless it");
            for (a, b) in w.iter().zip(g) {
                worst = worst.max((a - b).abs());
            }
        }
        eprintln!("backend {name}: largest difference from the Flex reference {worst:.2e} (tolerance {TOL:.0e})");
        // A timing to print beside the other backend's (not asserted: the machine is shared).
        let planes = input_planes(&field.input_image(&generate::episode(700_001, Setting::Uni), 0));
        let mut ms: Vec<f64> = (0..7)
            .map(|_| {
                let t = std::time::Instant::now();
                field.raw_from_planes(&planes, 1);
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        ms.sort_by(f64::total_cmp);
        eprintln!("backend {name}: learned fields of one map, median of 7: {:.1} ms", ms[3]);
        assert!(worst <= TOL, "backend {name} differs from the reference by {worst}");
    }
}
