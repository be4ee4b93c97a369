//! The learned score field: shipped weights, weight I/O, a training smoke test, resumable and
//! reproducible training, and the field accuracy of the shipped model on fixed maps.

use heatplan::fields;
use heatplan::generate::{self, Setting};
use heatplan::model::unet::{UNet, UNetConfig};
use heatplan::model::weights::{self, Precision};
use heatplan::model::{device, LearnedField, PRETRAINED_BPK};
use heatplan::params::{CELLS, LEVELS};
use heatplan::render;
use heatplan::render::input_planes;
use heatplan::train::{self, make_batch, RunOptions, TrainConfig, Trainer};

/// A few fixed held-out maps of each kind.
fn fixed_scenes() -> Vec<(heatplan::map::Scene, u64)> {
    let mut v = Vec::new();
    for s in 0..2u64 {
        v.push((generate::episode(900_000 + s, Setting::Uni), s));
        v.push((generate::episode(910_000 + s, Setting::Multi), s));
        v.push((generate::episode(920_000 + s, Setting::Unreachable), s));
        v.push((generate::rich_episode(930_000 + s), s));
    }
    v
}

fn mean_cosine(field: &LearnedField, scenes: &[(heatplan::map::Scene, u64)]) -> ([f64; LEVELS], f64) {
    let mut per = [0.0; LEVELS];
    for (scene, seed) in scenes {
        let learned = field.fields(&field.input_image(scene, *seed));
        let exact = fields::solved_field(scene);
        let c = train::field_cosine(&learned, &exact, &train::reachable_free_cells(scene));
        for l in 0..LEVELS {
            per[l] += c[l] / scenes.len() as f64;
        }
    }
    (per, per.iter().sum::<f64>() / LEVELS as f64)
}

#[test]
fn shipped_weights_load_and_give_finite_fields() {
    let _serial = serial();
    assert!(PRETRAINED_BPK.len() <= 2 * 1024 * 1024, "shipped weights exceed 2 MB");
    let field = LearnedField::pretrained().expect("shipped weights load");
    let (scene, seed) = &fixed_scenes()[0];
    let grid = field.fields(&render::render(scene, *seed));
    for l in 0..LEVELS {
        assert_eq!(grid.level(l).len(), CELLS);
        assert!(grid.level(l).iter().all(|v| v[0].is_finite() && v[1].is_finite()));
    }
    let n = field.num_params();
    assert!(n > 100_000 && n < 2_000_000, "{n} parameters");
}

#[test]
fn batched_fields_match_single_fields() {
    let _serial = serial();
    let field = LearnedField::pretrained().unwrap();
    let imgs: Vec<_> = fixed_scenes().iter().take(3).map(|(s, r)| render::render(s, *r)).collect();
    let batch = field.fields_batch(&imgs);
    for (img, b) in imgs.iter().zip(&batch) {
        let one = field.fields(img);
        for l in 0..LEVELS {
            for (p, q) in one.level(l).iter().zip(b.level(l)) {
                assert!((p[0] - q[0]).abs() < 1e-4 && (p[1] - q[1]).abs() < 1e-4);
            }
        }
    }
}

#[test]
fn weights_round_trip_in_f32_and_f16() {
    let _serial = serial();
    let dev = device();
    dev.seed(3);
    let model = UNet::new(&UNetConfig::default(), &dev);
    let planes = input_planes(&render::render(&fixed_scenes()[1].0, 1));
    let reference = LearnedField::new(model, dev.clone());
    let want = reference.raw_from_planes(&planes, 1);
    let bytes32 = weights::to_bytes(reference.model(), Precision::F32).unwrap();
    let bytes16 = weights::to_bytes(reference.model(), Precision::F16).unwrap();
    assert!(bytes16.len() < bytes32.len() * 6 / 10, "f16 {} vs f32 {}", bytes16.len(), bytes32.len());
    let got32 = LearnedField::from_bytes(&bytes32).unwrap().raw_from_planes(&planes, 1);
    assert_eq!(want, got32);
    let got16 = LearnedField::from_bytes(&bytes16).unwrap().raw_from_planes(&planes, 1);
    let scale = want.iter().map(|v| v.abs()).fold(0.0f32, f32::max).max(1e-3);
    let err = want.iter().zip(&got16).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    assert!(err < 0.02 * scale, "f16 max error {err} (output scale {scale})");
    assert!(LearnedField::from_bytes(&bytes32[..bytes32.len() / 2]).is_err());
}

#[test]
fn a_weight_file_records_its_group_count_and_loads_back_as_it_was() {
    let _serial = serial();
    let dev = device();
    dev.seed(4);
    let config = UNetConfig { groups: 4, ..UNetConfig::mirror() };
    let net = LearnedField::new(UNet::new(&config, &dev), dev.clone());
    let bytes = weights::to_bytes(net.model(), Precision::F32).unwrap();
    // No tensor shape holds the groups: they come from the file's metadata.
    assert_eq!(weights::config_of(&bytes).unwrap(), config);
    let planes = input_planes(&render::render(&fixed_scenes()[0].0, 2));
    assert_eq!(LearnedField::from_bytes(&bytes).unwrap().raw_from_planes(&planes, 1), net.raw_from_planes(&planes, 1));
    // The shipped files, written before the key, have the default 8.
    assert_eq!(weights::config_of(PRETRAINED_BPK).unwrap().groups, 8);
}

/// The first model's data: half rich maps, half the paper's, nothing else.
fn first_mix() -> train::DataMix {
    train::DataMix::of(&TrainConfig { rich_share: 0.5, ..TrainConfig::default() })
}

#[test]
fn a_few_training_steps_lower_the_loss() {
    let _serial = serial();
    let config = UNetConfig { width: 8, groups: 4, ..UNetConfig::default() };
    let mut trainer = Trainer::new(&config, 1, train::Target::Heat);
    let batch = make_batch(1, 0, 2, first_mix(), train::Target::Heat);
    let before = trainer.loss(&batch);
    for _ in 0..25 {
        let l = trainer.step(&batch, 3e-3);
        assert!(l.is_finite());
    }
    let after = trainer.loss(&batch);
    assert!(after < 0.85 * before, "loss {before} -> {after}");
    // Per-level loss weights: equal weights are the unweighted loss; weights on the narrowest
    // level alone give that level's error (scaled by 10, the weights' mean being 1/10 of it).
    let loss_with = |trainer: &mut Trainer, w: Option<[f32; LEVELS]>| {
        trainer.loss_weights.levels = w;
        trainer.loss(&batch)
    };
    let equal = loss_with(&mut trainer, Some([3.0; LEVELS]));
    assert!((equal - after).abs() <= 1e-6 * after, "{equal} vs {after}");
    let mut narrow = [0.0; LEVELS];
    narrow[0] = 1.0;
    let level0 = loss_with(&mut trainer, Some(narrow));
    narrow[0] = 0.0;
    narrow[9] = 1.0;
    let level9 = loss_with(&mut trainer, Some(narrow));
    assert!(level0 != level9 && level0 > 0.0 && level9 > 0.0, "{level0} {level9}");
    let mut sum = 0.0;
    for l in 0..LEVELS {
        let mut one = [0.0; LEVELS];
        one[l] = 1.0;
        sum += loss_with(&mut trainer, Some(one));
    }
    assert!((sum / LEVELS as f32 - after).abs() <= 1e-4 * after, "the levels' losses average {} against {after}", sum / LEVELS as f32);
}

#[test]
fn the_direction_loss_sees_the_narrow_levels_direction_and_nothing_else() {
    use burn::tensor::{Tensor, TensorData};
    let dev = device();
    let (h, w) = (4, 3);
    // A target with a vector in every cell and level (cell 0 of each level zero), a mask that
    // leaves out the last row.
    let vals: Vec<f32> = (0..20 * h * w).map(|k| if k % (h * w) == 0 { 0.0 } else { ((k * 7919) % 13) as f32 - 6.0 + 0.5 }).collect();
    let target = Tensor::<4>::from_data(TensorData::new(vals.clone(), [1, 20, h, w]), &dev);
    let mask_vals: Vec<f32> = (0..h * w).map(|k| if k / w == h - 1 { 0.0 } else { 1.0 }).collect();
    let mask = Tensor::<4>::from_data(TensorData::new(mask_vals, [1, 1, h, w]), &dev);
    let loss = |pred: Vec<f32>| {
        train::direction_loss(Tensor::from_data(TensorData::new(pred, [1, 20, h, w]), &dev), target.clone(), mask.clone())
            .into_scalar::<f32>()
    };
    let per_level = |f: &dyn Fn(f32, f32) -> [f32; 2], levels: std::ops::Range<usize>| -> Vec<f32> {
        let mut p = vals.clone();
        for l in levels {
            for k in 0..h * w {
                let (x, y) = (vals[2 * l * h * w + k], vals[(2 * l + 1) * h * w + k]);
                let [a, b] = f(x, y);
                p[2 * l * h * w + k] = a;
                p[(2 * l + 1) * h * w + k] = b;
            }
        }
        p
    };
    let n = train::DIRECTION_LEVELS;
    assert!(loss(vals.clone()).abs() < 1e-5, "the target itself");
    assert!(loss(per_level(&|x, y| [3.0 * x, 3.0 * y], 0..n)).abs() < 1e-5, "the magnitude does not count");
    assert!((loss(per_level(&|x, y| [-x, -y], 0..n)) - 2.0).abs() < 1e-4, "opposite directions");
    assert!((loss(per_level(&|x, y| [-y, x], 0..n)) - 1.0).abs() < 1e-4, "right angles");
    assert!(loss(per_level(&|x, y| [-x, -y], n..LEVELS)).abs() < 1e-5, "the wider levels do not count");
    // The masked-out row does not count.
    let mut p = vals.clone();
    for c in 0..20 {
        for x in 0..w {
            p[c * h * w + (h - 1) * w + x] = -vals[c * h * w + (h - 1) * w + x];
        }
    }
    assert!(loss(p).abs() < 1e-5, "masked cells");
    // In a trainer the direction loss adds to the MSE with its weight.
    let config = UNetConfig { width: 8, groups: 4, ..UNetConfig::default() };
    let mut trainer = Trainer::new(&config, 1, train::Target::Heat);
    let batch = make_batch(1, 0, 1, first_mix(), train::Target::Heat);
    let mse = trainer.loss(&batch);
    trainer.loss_weights.direction = Some(1.0);
    let one = trainer.loss(&batch);
    trainer.loss_weights.direction = Some(3.0);
    let three = trainer.loss(&batch);
    assert!(one > mse && ((three - mse) - 3.0 * (one - mse)).abs() < 1e-4 * three, "{mse} {one} {three}");
}

/// A 64 x 64 map with one wall row at `y` over the columns `xs`, its scene with `goals`, and its
/// loss mask (1 in free cells).
fn wall_row_scene(y: usize, xs: std::ops::Range<usize>, goals: Vec<[f32; 2]>) -> (heatplan::map::Map, heatplan::map::Scene, Vec<f32>) {
    let mut obstacle = vec![false; CELLS];
    for x in xs {
        obstacle[y * 64 + x] = true;
    }
    let map = heatplan::map::Map::new(obstacle);
    let scene = heatplan::map::Scene::new(map.clone(), goals);
    let mask = map.insulators().iter().map(|&i| if i { 0.0 } else { 1.0 }).collect();
    (map, scene, mask)
}

#[test]
fn the_goal_ring_is_the_free_cells_4_to_10_px_from_the_nearest_goal() {
    // One goal at (20.5, 20.5) with a wall row at y = 26 below it, and one at (50.5, 50.5).
    let (map, scene, mask) = wall_row_scene(26, 10..40, vec![[20.5, 20.5], [50.5, 50.5]]);
    let ring = train::goal_ring_cells(&scene, &mask);
    let grid = map.grid();
    let at = |x: usize, y: usize| ring[grid.idx(x, y)];
    // Centres 0, 3, 4, 7, 10 and 11 px right of the first goal; 7 px right of the second.
    assert_eq!([at(20, 20), at(23, 20), at(24, 20), at(27, 20), at(30, 20), at(31, 20)], [0.0, 0.0, 1.0, 1.0, 1.0, 0.0]);
    assert_eq!(at(57, 50), 1.0);
    // 5 and 6 px below the first goal lie under the wall's rim (y = 25..=27): not in the loss mask.
    assert_eq!([at(20, 24), at(20, 25), at(20, 26), at(20, 27), at(20, 28)], [1.0, 0.0, 0.0, 0.0, 1.0]);
    // Far from both goals: none.
    assert_eq!(at(35, 40), 0.0);
}

#[test]
fn the_cells_between_close_goals_can_be_left_out_of_the_direction_loss_and_weighed_on_their_own() {
    use heatplan::map::dist;
    // Two goals 10 px apart and one far from both; a wall row.
    let goals = vec![[20.5, 20.5], [30.5, 20.5], [50.5, 52.5]];
    let (map, scene, mask) = wall_row_scene(40, 0..30, goals.clone());
    assert!(train::close_goal_cells(&scene, &mask, None).iter().all(|&c| c == 0.0), "unset: none");
    let close = train::close_goal_cells(&scene, &mask, Some(14.0));
    let grid = map.grid();
    for c in 0..CELLS {
        let p = grid.centre(c);
        let near_pair = dist(p, goals[0]) < 14.0 || dist(p, goals[1]) < 14.0;
        assert_eq!(close[c], if near_pair { mask[c] } else { 0.0 }, "cell {:?}", grid.xy(c));
    }
    // The lone goal's cells are not close-goal cells; with a radius of 8 no goal is crowded.
    assert!(close[grid.idx(50, 52)] == 0.0 && close[grid.idx(25, 20)] == 1.0);
    assert!(train::close_goal_cells(&scene, &mask, Some(8.0)).iter().all(|&c| c == 0.0));

    // A batch carries them; the direction loss leaves them out, the close-goal loss counts
    // only them.
    let mix = train::DataMix { close_goals: Some(14.0), ..first_mix() };
    let mut batch = make_batch(3, 0, 2, mix, train::Target::Heat);
    assert_eq!(batch.close_mask.len(), batch.mask.len());
    assert!(batch.close_mask.iter().zip(&batch.mask).all(|(c, m)| c <= m));
    let config = UNetConfig { width: 8, groups: 4, ..UNetConfig::default() };
    let mut trainer = Trainer::new(&config, 1, train::Target::Heat);
    let mse = trainer.loss(&batch);
    trainer.loss_weights.direction = Some(1.0);
    batch.close_mask.iter_mut().for_each(|c| *c = 0.0);
    assert!(trainer.loss(&batch) > mse, "no close-goal cells: the direction loss counts every free cell");
    batch.close_mask = batch.mask.clone(); // every cell close: nothing left for the direction loss
    assert!((trainer.loss(&batch) - mse).abs() <= 1e-6 * mse, "the close-goal cells are out of the direction loss");
    trainer.loss_weights.direction = None;
    trainer.loss_weights.close_goals = Some(2.0);
    let with_all = trainer.loss(&batch);
    assert!(with_all > mse);
    batch.close_mask.iter_mut().for_each(|c| *c = 0.0);
    assert!((trainer.loss(&batch) - mse).abs() <= 1e-6 * mse, "no close-goal cells, no close-goal loss");
    // With every free cell close, the close-goal loss is the narrow levels' MSE.
    use burn::tensor::{Tensor, TensorData};
    let dev = device();
    let diff: Vec<f32> = (0..20 * CELLS).map(|k| if k < 6 * CELLS { 2.0 } else { 5.0 }).collect();
    let ones = Tensor::<4>::from_data(TensorData::new(vec![1.0f32; CELLS], [1, 1, 64, 64]), &dev);
    let l = train::close_goal_loss(Tensor::from_data(TensorData::new(diff, [1, 20, 64, 64]), &dev), ones).into_scalar::<f32>();
    assert!((l - 4.0).abs() < 1e-5, "{l}");
}

#[test]
fn training_is_reproducible_and_resumable() {
    let _serial = serial();
    let base = std::env::temp_dir().join(format!("heatplan-train-test-{}", std::process::id()));
    let config = TrainConfig { seed: 5, val_every: 2, ..tiny_config(4) };
    let opts = |name: &str, resume: bool, max_secs: Option<f64>| RunOptions {
        dir: base.join(name),
        out: base.join(name).join("w.bpk"),
        f32_out: true,
        ckpt_secs: 1e9,
        max_secs,
        resume,
        progress: false,
        snapshots: false,
    };
    let a = train::train(&config, &opts("a", false, None)).unwrap();
    assert!(a.finished && a.steps_done == 4);
    // Same command and seed, stopped after the first step (max_secs = 0) and resumed.
    let b1 = train::train(&config, &opts("b", false, Some(0.0))).unwrap();
    assert!(!b1.finished && b1.steps_done == 1);
    let b = train::train(&config, &opts("b", true, None)).unwrap();
    assert!(b.finished && b.steps_done == 4);
    assert_eq!(a.last_loss, b.last_loss);
    let planes = input_planes(&render::render(&fixed_scenes()[2].0, 2));
    let load =
        |name: &str| weights::load_file(&base.join(name).join("w.bpk"), &config.unet, &device()).map(|m| LearnedField::new(m, device()));
    assert_eq!(load("a").unwrap().raw_from_planes(&planes, 1), load("b").unwrap().raw_from_planes(&planes, 1));
    for f in ["loss.csv", "val.csv", "state.json", "ckpt.bpk", "optim.bin"] {
        assert!(base.join("a").join(f).exists(), "{f} missing");
    }
    let loss_a = std::fs::read_to_string(base.join("a/loss.csv")).unwrap();
    let loss_b = std::fs::read_to_string(base.join("b/loss.csv")).unwrap();
    let cols = |s: &str| s.lines().map(|l| l.split(',').take(3).collect::<Vec<_>>().join(",")).collect::<Vec<_>>();
    assert_eq!(cols(&loss_a), cols(&loss_b));
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn shipped_model_matches_the_exact_field_and_an_untrained_one_does_not() {
    let _serial = serial();
    let scenes = fixed_scenes();
    let (per, mean) = mean_cosine(&LearnedField::pretrained().unwrap(), &scenes);
    eprintln!("shipped model cosine per level {per:.3?}, mean {mean:.3}");
    let dev = device();
    dev.seed(11);
    let untrained = LearnedField::new(UNet::new(&UNetConfig::default(), &dev), dev);
    let (uper, umean) = mean_cosine(&untrained, &scenes);
    eprintln!("untrained cosine per level {uper:.3?}, mean {umean:.3}");
    assert!(mean > THRESHOLD, "shipped model: mean cosine {mean:.3} <= {THRESHOLD}");
    assert!(per[0] > THRESHOLD_LEVEL, "shipped model: level-0 cosine {:.3}", per[0]);
    assert!(umean < THRESHOLD, "untrained model passes: {umean:.3}");
}

/// The shipped model's mean cosine over levels on the fixed maps must exceed this (measured:
/// 0.797 for the shipped model, 0.02 for an untrained one).
const THRESHOLD: f64 = 0.6;
/// ... and its finest level (the one that lands the particles on the goals) this (measured 0.988).
const THRESHOLD_LEVEL: f64 = 0.9;

/// The tests of this file one at a time. burn's device has one random generator per process:
/// `device.seed(s)` and the draws of a network's initial weights (`UNet::new`, also inside every
/// weight load and training start) would interleave between tests running in parallel, and a
/// run's initial weights would depend on the timing (`training_is_reproducible_and_resumable`
/// failed so once).
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn tiny_config(steps: usize) -> TrainConfig {
    TrainConfig {
        steps,
        batch: 1,
        seed: 7,
        warmup: 1,
        unet: UNetConfig { width: 8, groups: 4, ..UNetConfig::default() },
        val_maps: 2,
        val_every: 0,
        ..TrainConfig::default()
    }
}

fn tiny_opts(dir: &std::path::Path, resume: bool) -> RunOptions {
    RunOptions {
        dir: dir.to_path_buf(),
        out: dir.join("w.bpk"),
        f32_out: true,
        ckpt_secs: 1e9,
        max_secs: None,
        resume,
        progress: false,
        snapshots: false,
    }
}

#[test]
fn snapshots_keep_the_weights_of_every_validation_step_and_average_into_a_network() {
    let _serial = serial();
    let dir = std::env::temp_dir().join(format!("heatplan-snapshot-test-{}", std::process::id()));
    let config = TrainConfig { val_every: 2, ..tiny_config(4) };
    train::train(&config, &RunOptions { snapshots: true, ..tiny_opts(&dir, false) }).unwrap();
    let snaps: Vec<_> = [2, 4].iter().map(|&s| train::snapshot_path(&dir, s)).collect();
    let models: Vec<UNet> = snaps.iter().map(|p| weights::load_file(p, &config.unet, &device()).expect("a snapshot loads")).collect();
    // The last snapshot is the run's final weights (half precision against f32).
    let last = weights::load_file(&dir.join("w.bpk"), &config.unet, &device()).unwrap();
    let x = rendered_batch(1);
    let (p, q) =
        (models[1].forward(x.clone()).into_data().try_to_vec::<f32>().unwrap(), last.forward(x).into_data().try_to_vec::<f32>().unwrap());
    let scale = q.iter().fold(1e-6f32, |m, v| m.max(v.abs()));
    assert!(p.iter().zip(&q).all(|(a, b)| (a - b).abs() <= 1e-2 * scale));
    assert!(heatplan::model::average::average(&models).is_ok());
    assert!(!train::snapshot_path(&dir, 1).exists(), "only validation steps are kept");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_refuses_a_checkpoint_that_is_not_this_run() {
    let _serial = serial();
    let base = std::env::temp_dir().join(format!("heatplan-resume-test-{}", std::process::id()));
    let (c, d) = (base.join("c"), base.join("d"));
    train::train(&tiny_config(3), &tiny_opts(&c, false)).unwrap();
    // A step count above --steps.
    let e = train::train(&tiny_config(2), &tiny_opts(&c, true)).unwrap_err();
    assert!(e.contains("past --steps 2"), "{e}");
    // An optimiser state of another run (another width).
    let mut other = tiny_config(1);
    other.unet = UNetConfig { width: 4, groups: 2, ..UNetConfig::default() };
    train::train(&other, &tiny_opts(&d, false)).unwrap();
    let own = std::fs::read(c.join("optim.bin")).unwrap();
    std::fs::copy(d.join("optim.bin"), c.join("optim.bin")).unwrap();
    let e = train::train(&tiny_config(4), &tiny_opts(&c, true)).unwrap_err();
    assert!(e.contains("not the optimiser state"), "{e}");
    std::fs::write(c.join("optim.bin"), own).unwrap();
    // Weights of another width.
    std::fs::copy(d.join("ckpt.bpk"), c.join("ckpt.bpk")).unwrap();
    let e = train::train(&tiny_config(4), &tiny_opts(&c, true)).unwrap_err();
    assert!(e.contains("width 4") && e.contains("width 8"), "{e}");
    // Weights of the same width with a far-field head the run does not have.
    let far = UNet::new(&UNetConfig { far_head: true, ..tiny_config(1).unet }, &device());
    weights::save_file(&far, &c.join("ckpt.bpk"), Precision::F32).unwrap();
    let e = train::train(&tiny_config(4), &tiny_opts(&c, true)).unwrap_err();
    assert!(e.contains("a far-field head") && e.contains("no far-field head"), "{e}");
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn sigterm_writes_a_checkpoint_and_the_run_resumes_from_it() {
    let _serial = serial();
    let dir = std::env::temp_dir().join(format!("heatplan-sigterm-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let bin = env!("CARGO_BIN_EXE_heatplan");
    // The run's configuration, the same for the launch and the resume.
    let config = ["--batch", "1", "--width", "8", "--val-every", "0", "--val-maps", "2", "--quiet"];
    let child = std::process::Command::new(bin)
        .args(["train", "--steps", "100000", "--ckpt-minutes", "1000"])
        .args(config)
        .arg("--run-dir")
        .arg(&dir)
        .arg("--out")
        .arg(dir.join("w.bpk"))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for a few steps in the loss log, then SIGTERM (as a scheduler would).
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(dir.join("loss.csv")).map_or(0, |s| s.lines().count()) < 4 {
        assert!(t0.elapsed().as_secs() < 120, "training did not start");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let st = std::process::Command::new("kill").arg("-TERM").arg(child.id().to_string()).status().unwrap();
    assert!(st.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "stderr: {err}");
    assert!(err.contains("interrupted"), "{err}");
    let state: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("state.json")).unwrap()).unwrap();
    let step = state["step"].as_u64().unwrap() as usize;
    let logged = std::fs::read_to_string(dir.join("loss.csv")).unwrap().lines().count() - 1;
    assert!(step >= 3 && step == logged, "checkpoint at step {step}, {logged} steps logged");
    // The checkpoint resumes (here shortened to step + 1 so the test ends).
    let out = std::process::Command::new(bin)
        .args(["train", "--steps", &(step + 1).to_string()])
        .args(config)
        .arg("--resume")
        .arg(&dir)
        .arg("--out")
        .arg(dir.join("w.bpk"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.join("w.bpk").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_recurrent_stage_warm_started_from_plain_weights_changes_nothing_until_trained() {
    let _serial = serial();
    let dev = device();
    let plain = LearnedField::pretrained().unwrap();
    let planes = input_planes(&render::render(&fixed_scenes()[1].0, 1));
    let a = plain.raw_from_planes(&planes, 1);
    // At either resolution the stage refines its skip by a projection that starts at zero.
    for at in heatplan::model::unet::RECUR_AT {
        let mut rec = UNet::new(&UNetConfig { recur_width: 16, recur_at: at, ..weights::config_of(PRETRAINED_BPK).unwrap() }, &dev);
        let fresh = weights::load_warm_start(&mut rec, PRETRAINED_BPK).unwrap();
        assert!(!fresh.is_empty() && fresh.iter().all(|k| k.contains("recur")), "{fresh:?}");
        assert_eq!(rec.config().recur_at, at);
        let rec = LearnedField::new(rec, dev.clone());
        let b = rec.raw_from_planes(&planes, 1);
        let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
        assert!(worst < 1e-4, "warm-started recurrent net at {at} x {at} differs by {worst}");
        // The file records the architecture: the recurrent width and resolution come back from
        // the shapes, the iterations it was trained for from the metadata.
        let bytes = weights::to_bytes(&rec.model().clone().with_recur_iters(23), Precision::F16).unwrap();
        let cfg = weights::config_of(&bytes).unwrap();
        assert_eq!((cfg.width, cfg.recur_width, cfg.recur_iters, cfg.recur_at), (16, 16, 23, at));
    }
    // The goal layer of the network's input image is recorded too; files without it are on-top.
    let under = UNet::new(&UNetConfig { goal_layer: heatplan::render::GoalLayer::UnderWalls, ..UNetConfig::default() }, &dev);
    let bytes = weights::to_bytes(&under, Precision::F16).unwrap();
    assert_eq!(weights::config_of(&bytes).unwrap().goal_layer, heatplan::render::GoalLayer::UnderWalls);
    let field = LearnedField::from_bytes(&bytes).unwrap();
    let scene = &fixed_scenes()[2].0;
    assert_eq!(field.input_image(scene, 1), heatplan::render::render_with(scene, 1, heatplan::render::GoalLayer::UnderWalls));
    // The shipped network (since session 14) was trained on such images.
    assert_eq!(weights::config_of(PRETRAINED_BPK).unwrap().goal_layer, heatplan::render::GoalLayer::UnderWalls);
    // Files written before the keys existed (the shipped recurrent experiment, the first
    // network) get the defaults.
    let old = weights::config_of(&std::fs::read("pretrained/heat-recurrent.bpk").unwrap()).unwrap();
    assert_eq!((old.recur_width, old.recur_iters, old.recur_at), (48, heatplan::model::unet::RECUR_ITERS, 16));
    let first = weights::config_of(&std::fs::read("pretrained/heat-v1.bpk").unwrap()).unwrap();
    assert_eq!(first.goal_layer, heatplan::render::GoalLayer::OnTop);
}

#[test]
fn a_mirrored_training_map_has_the_mirrored_image_and_target() {
    let _serial = serial();
    let scene = generate::rich_episode(930_123);
    let m = train::mirrored(&scene);
    assert_eq!(train::mirrored(&m), scene);
    let (a, b) = (train::example(&scene, 5, train::Target::Heat), train::example(&m, 5, train::Target::Heat));
    // The target's x components change sign, the y components do not; the cells swap sides.
    // (The image's clutter background is drawn from the seed, not mirrored, so only the target
    // and the mask are compared.)
    let side = heatplan::params::SIZE;
    for ch in 0..2 * LEVELS {
        let sign = if ch % 2 == 0 { -1.0 } else { 1.0 };
        for y in 2..side - 2 {
            for x in 2..side - 2 {
                let (p, q) = (ch * CELLS + y * side + x, ch * CELLS + y * side + side - 1 - x);
                assert!(
                    (a.target[p] - sign * b.target[q]).abs() <= 1e-3 * (1.0 + a.target[p].abs()),
                    "channel {ch} ({x}, {y}): {} vs {}",
                    a.target[p],
                    b.target[q]
                );
            }
        }
    }
    for y in 0..side {
        for x in 0..side {
            assert_eq!(a.mask[y * side + x], b.mask[y * side + side - 1 - x]);
        }
    }
}

#[test]
fn a_shifted_training_map_moves_obstacles_and_goals_and_keeps_the_goals_off_the_frame() {
    let _serial = serial();
    let scene = generate::rich_episode(930_123);
    let grid = scene.map.grid();
    let edge = |s: &heatplan::map::Scene, axis: usize| {
        s.goals.iter().map(|g| g[axis].min([grid.width, grid.height][axis] as f32 - g[axis])).fold(f32::INFINITY, f32::min)
    };
    for (dx, dy) in [(3, -2), (-4, 4), (0, 0)] {
        let s = train::shifted(&scene, dx, dy);
        // Each goal moves by the shift, shrunk (same sign, never past 0) where a goal would
        // come nearer than the margin to the edge.
        let (mx, my) = (s.goals[0][0] - scene.goals[0][0], s.goals[0][1] - scene.goals[0][1]);
        assert!(mx.abs() <= dx.abs() as f32 && mx * dx as f32 >= 0.0 && my.abs() <= dy.abs() as f32 && my * dy as f32 >= 0.0);
        for (a, b) in scene.goals.iter().zip(&s.goals) {
            assert_eq!([b[0] - a[0], b[1] - a[1]], [mx, my]);
        }
        assert!(edge(&s, 0) >= train::SHIFT_GOAL_MARGIN && edge(&s, 1) >= train::SHIFT_GOAL_MARGIN);
        // Every obstacle cell that stays on the map moves with it; the strip that opens is free.
        let (o, n) = (scene.map.obstacles(), s.map.obstacles());
        for y in 0..grid.height {
            for x in 0..grid.width {
                let (sx, sy) = (x as i64 - mx as i64, y as i64 - my as i64);
                let inside = (0..grid.width as i64).contains(&sx) && (0..grid.height as i64).contains(&sy);
                let want = inside && o[grid.idx(sx as usize, sy as usize)];
                assert_eq!(n[grid.idx(x, y)], want, "cell ({x}, {y}), shift ({mx}, {my})");
            }
        }
    }
    // A goal 6.4 px from the left edge moves 2 px towards it, not 4 (2.4 px) or 3 (3.4 px).
    let mut near = scene.clone();
    near.goals = vec![[6.4, 30.0]];
    assert_eq!(train::shifted(&near, -4, 0).goals[0], [6.4 - 2.0, 30.0]);
}

/// RGB planes of rendered training maps, as a batch tensor.
fn rendered_batch(n: u64) -> burn::tensor::Tensor<4> {
    let mut planes = Vec::new();
    for s in 0..n {
        planes.extend(input_planes(&render::render(&generate::rich_episode(940_000 + s), s)));
    }
    burn::tensor::Tensor::from_data(burn::tensor::TensorData::new(planes, [n as usize, 3, 64, 64]), &device())
}

/// A network's left-right equivariance error on `x`, its projection and the projection's error.
fn projected_left_right(raw: UNet, x: &burn::tensor::Tensor<4>) -> (f32, UNet, f32) {
    use heatplan::model::mirror::{self, Mirror, Mirrors};
    let before = mirror::equivariance_error(&raw, x.clone(), Mirror::X);
    let net = mirror::project(raw, Mirrors::X);
    let after = mirror::equivariance_error(&net, x.clone(), Mirror::X);
    (before, net, after)
}

#[test]
fn projected_weights_are_mirror_equivariant() {
    let _serial = serial();
    use heatplan::model::mirror::{self, Mirror, Mirrors};
    let dev = device();
    dev.seed(3);
    // The shipped width and groups.
    let raw = UNet::new(&UNetConfig::mirror(), &dev);
    let x = rendered_batch(2);
    let (before, net, after) = projected_left_right(raw, &x);
    println!("equivariance error: random {before}, projected {after}");
    // Measured: 1.49 before (a random network), 3.3e-6 after (f32 rounding); 1.01 with 3 x 3
    // down-sampling.
    assert!(before > 0.1, "a random network is far from equivariant: {before}");
    assert!(after < 1e-5, "projected: {after}");
    // The projection is idempotent and the weights survive a save and a load.
    let again = mirror::project(net.clone(), Mirrors::X);
    let (a, b) = (net.forward_normalized(x.clone()), again.forward_normalized(x.clone()));
    assert!((a.clone() - b).abs().max().into_scalar::<f32>() < 1e-5);
    let loaded = weights::from_bytes_any(&weights::to_bytes(&net, Precision::F32).unwrap(), &dev).unwrap();
    assert_eq!(loaded.config(), net.config());
    assert!(mirror::equivariance_error(&loaded, x.clone(), Mirror::X) < 1e-5);
    // Only the left-right mirror: up-down, the network is as far off as a random one.
    assert!(mirror::equivariance_error(&net, x.clone(), Mirror::Y) > 0.1);
    // 3 x 3 stride-2 windows do not map onto windows: the same projection leaves an error.
    assert!(mirror::unsupported(&UNetConfig::default(), Mirrors::X).is_some());
    let odd = mirror::project_unchecked(UNet::new(&UNetConfig { width: 8, groups: 4, ..UNetConfig::default() }, &dev), Mirrors::X);
    let odd_error = mirror::equivariance_error(&odd, x, Mirror::X);
    println!("3 x 3 down-sampling, projected: {odd_error}");
    assert!(odd_error > 1e-3);
}

/// Adds Gaussian noise of std `std` to every float parameter (so that a recurrent stage's
/// zero-initialised output projection does something).
struct Jitter(f64);

impl burn::module::ModuleMapper for Jitter {
    fn map_float<const D: usize>(
        &mut self,
        param: burn::module::Param<burn::tensor::Tensor<D>>,
    ) -> burn::module::Param<burn::tensor::Tensor<D>> {
        let std = self.0;
        param.map(|t| {
            let noise = burn::tensor::Tensor::random(t.shape(), burn::tensor::Distribution::Normal(0.0, std), &t.device());
            t + noise
        })
    }
}

#[test]
fn a_projected_recurrent_stage_is_mirror_equivariant() {
    let _serial = serial();
    use burn::module::Module;
    use heatplan::model::mirror::{self, Mirrors};
    let dev = device();
    dev.seed(5);
    let x = rendered_batch(2);
    for at in heatplan::model::unet::RECUR_AT {
        let config = UNetConfig { recur_width: 16, recur_iters: 6, recur_at: at, ..UNetConfig::mirror() };
        let raw = UNet::new(&config, &dev).map(&mut Jitter(0.05));
        // The stage does something: without it the fields differ.
        let plain = raw.clone().with_recur_iters(0);
        let stage = (raw.forward_normalized(x.clone()) - plain.forward_normalized(x.clone())).abs().max().into_scalar::<f32>();
        assert!(stage > 1e-2, "the jittered stage at {at} x {at} changes the output by {stage}");
        let (before, _, after) = projected_left_right(raw, &x);
        println!("recurrent stage at {at} x {at}, equivariance error: random {before}, projected {after}");
        assert!(before > 0.1, "{before}");
        assert!(after < 1e-5, "projected, at {at} x {at}: {after}");
        assert!(mirror::unsupported(&config, Mirrors::X).is_none());
    }
    // An odd number of channels per group cannot be paired.
    assert!(mirror::unsupported(&UNetConfig { recur_width: 24, ..UNetConfig::mirror() }, Mirrors::X).is_some());
}

#[test]
fn the_reach_stage_starts_as_the_identity_keeps_the_mirror_and_converges_to_a_fixed_point() {
    let _serial = serial();
    use burn::module::Module;
    use heatplan::model::mirror::{self, Mirrors};
    let dev = device();
    let plain = LearnedField::pretrained().unwrap();
    let planes = input_planes(&render::render(&fixed_scenes()[1].0, 1));
    let a = plain.raw_from_planes(&planes, 1);
    assert_eq!(weights::config_of(PRETRAINED_BPK).unwrap().reach_iters, 0);
    let x = rendered_batch(2);
    for at in heatplan::model::unet::REACH_AT {
        // Added to the shipped network, the stage changes nothing until trained (its mixing
        // convolution starts at zero), and the file records it.
        let config = UNetConfig { reach_iters: 40, reach_at: at, ..weights::config_of(PRETRAINED_BPK).unwrap() };
        let mut net = UNet::new(&config, &dev);
        let fresh = weights::load_warm_start(&mut net, PRETRAINED_BPK).unwrap();
        assert!(!fresh.is_empty() && fresh.iter().all(|k| k.contains("reach.")), "{fresh:?}");
        let reach = LearnedField::new(net.clone(), dev.clone());
        let b = reach.raw_from_planes(&planes, 1);
        let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
        assert!(worst < 1e-4, "a fresh reach stage at {at} x {at} changes the fields by {worst}");
        let bytes = weights::to_bytes(&net, Precision::F16).unwrap();
        let read = weights::config_of(&bytes).unwrap();
        assert_eq!((read.reach_iters, read.reach_at), (40, at));
        // Projected, a jittered network with the stage is mirror-equivariant.
        dev.seed(6);
        let raw = UNet::new(&UNetConfig { reach_iters: 24, reach_at: at, ..UNetConfig::mirror() }, &dev).map(&mut Jitter(0.05));
        let off = (raw.forward_normalized(x.clone()) - raw.clone().with_reach_iters(0).forward_normalized(x.clone()))
            .abs()
            .max()
            .into_scalar::<f32>();
        assert!(off > 1e-3, "the jittered stage at {at} x {at} changes the output by {off}");
        let (before, net, after) = projected_left_right(raw, &x);
        println!("reach stage at {at} x {at}, equivariance error: random {before}, projected {after}");
        assert!(before > 0.1, "{before}");
        assert!(after < 1e-5, "projected, at {at} x {at}: {after}");
        assert!(mirror::unsupported(&net.config(), Mirrors::X).is_none());
        assert_eq!(net.reach_distance(x.clone()).unwrap().dims(), [2, 1, at, at]);
        // Value iteration only lowers the distance, and after as many rounds as the grid has
        // cells along its longest route it no longer moves (Bellman's fixed point).
        let stage = net.reach().unwrap();
        let skip =
            burn::tensor::Tensor::<4>::random([2, stage.skip_channels(), 32, 32], burn::tensor::Distribution::Normal(0.0, 1.0), &dev);
        let d = |k| stage.distance(skip.clone(), k);
        let rises = (d(9) - d(8)).max().into_scalar::<f32>();
        assert!(rises <= 0.0, "a round raised the distance by {rises}");
        let moved = (d(1100) - d(1024)).abs().max().into_scalar::<f32>();
        assert_eq!(moved, 0.0, "the distance still moves after 1024 rounds");
    }
}

#[test]
fn the_reach_cost_loss_asks_for_one_in_free_space_and_the_wall_cost_on_insulators() {
    use burn::tensor::{Tensor, TensorData};
    let dev = device();
    // A 4 x 4 free-cell mask: the left half free, the right half insulators, one block half free.
    let free: Vec<f32> = (0..16).map(|c| if c % 4 < 2 { 1.0 } else { 0.0 }).collect();
    let mut free = free;
    free[2] = 1.0;
    free[3] = 1.0; // the top right block: two of four cells free
    let free = Tensor::<4>::from_data(TensorData::new(free, [1, 1, 4, 4]), &dev);
    let plane = |v: [f32; 4]| Tensor::<4>::from_data(TensorData::new(v.to_vec(), [1, 1, 2, 2]), &dev);
    let half = 1.0 + (train::REACH_WALL_COST - 1.0) / 16.0;
    let exact = plane([1.0, half, 1.0, train::REACH_WALL_COST]);
    let at = |cost| train::reach_cost_loss(cost, free.clone()).into_scalar::<f32>();
    assert!(at(exact) < 1e-10, "the target itself costs {}", at(plane([1.0, half, 1.0, train::REACH_WALL_COST])));
    // A flat cost of 1 misses the wall by ln 32 in one block of four.
    let flat = at(plane([1.0, 1.0, 1.0, 1.0]));
    let expect = (train::REACH_WALL_COST.ln().powi(2) + half.ln().powi(2)) / 4.0;
    assert!((flat - expect).abs() < 1e-5, "{flat} against {expect}");
}

#[test]
fn the_reach_start_loss_asks_for_zero_on_goal_cells_and_weighs_them_as_much_as_the_rest() {
    use burn::tensor::{Tensor, TensorData};
    use heatplan::model::reach::D_MAX;
    let dev = device();
    // The goal cells: the free cells within REACH_GOAL_PX of a goal, none under an obstacle.
    let map = heatplan::map::Map::new((0..CELLS).map(|c| c / 64 < 10).collect());
    let scene = heatplan::map::Scene::new(map, vec![[32.0, 32.0], [20.0, 5.0]]);
    let free: Vec<f32> = scene.map.insulators().iter().map(|&i| if i { 0.0 } else { 1.0 }).collect();
    let goals = train::goal_cells(&scene, &free);
    assert_eq!(goals.iter().filter(|&&g| g > 0.0).count(), 12, "the cells within 2 px of (32, 32); the other goal is under the obstacle");
    assert_eq!(goals[32 * 64 + 32], 1.0);
    // One 2 x 2 map block in four is a goal: the start plane [0, D, D, D] is exact, and a flat
    // start of D misses the goal block by 1 (its mean) and nothing elsewhere.
    let mut g = vec![0.0f32; 16];
    g[0] = 1.0;
    let goal = Tensor::<4>::from_data(TensorData::new(g, [1, 1, 4, 4]), &dev);
    let plane = |v: [f32; 4]| Tensor::<4>::from_data(TensorData::new(v.to_vec(), [1, 1, 2, 2]), &dev);
    let at = |start| train::reach_start_loss(start, goal.clone()).into_scalar::<f32>();
    assert!(at(plane([0.0, D_MAX, D_MAX, D_MAX])) < 1e-10);
    assert!((at(plane([D_MAX; 4])) - 1.0).abs() < 1e-6);
    assert!((at(plane([0.0; 4])) - 1.0).abs() < 1e-6, "all zero misses the three other blocks by 1 on average");
}

#[test]
fn weights_projected_under_both_mirrors_are_equivariant_under_each() {
    let _serial = serial();
    use heatplan::model::mirror::{self, Mirror, Mirrors};
    let dev = device();
    dev.seed(5);
    let x = rendered_batch(2);
    let raw = UNet::new(&UNetConfig::mirror_both(), &dev);
    let before = [Mirror::X, Mirror::Y].map(|m| mirror::equivariance_error(&raw, x.clone(), m));
    let net = mirror::project(raw, Mirrors::XY);
    let after = [Mirror::X, Mirror::Y].map(|m| mirror::equivariance_error(&net, x.clone(), m));
    println!("both mirrors, equivariance error (x, y): random {before:?}, projected {after:?}");
    assert!(before.iter().all(|&e| e > 0.1), "{before:?}");
    assert!(after.iter().all(|&e| e < 1e-5), "{after:?}");
    // The 4 groups survive a save and a load (the file's metadata), and so does the equivariance.
    let loaded = weights::from_bytes_any(&weights::to_bytes(&net, Precision::F32).unwrap(), &dev).unwrap();
    assert_eq!(loaded.config(), UNetConfig::mirror_both());
    assert!(mirror::equivariance_error(&loaded, x.clone(), Mirror::Y) < 1e-5);
    // With the shipped 8 groups the 48-channel norm has groups of 6, which the up-down partner
    // map (c -> c ^ 2) splits: refused, and the same projection is not equivariant up-down.
    let why = mirror::unsupported(&UNetConfig::mirror(), Mirrors::XY).unwrap();
    assert!(why.contains("48-channel norm has groups of 6"), "{why}");
    let split = mirror::project_unchecked(UNet::new(&UNetConfig::mirror(), &dev), Mirrors::XY);
    let (ex, ey) = (mirror::equivariance_error(&split, x.clone(), Mirror::X), mirror::equivariance_error(&split, x, Mirror::Y));
    println!("both mirrors with 8 groups, projected (x, y): {ex} {ey}");
    assert!(ex < 1e-5 && ey > 1e-3, "{ex} {ey}");
}

#[test]
fn equivariant_training_stays_equivariant() {
    let _serial = serial();
    use heatplan::model::mirror;
    let config = UNetConfig { width: 8, groups: 4, ..UNetConfig::mirror() };
    let mut trainer = Trainer::new(&config, 2, train::Target::Heat).mirror_equivariant(mirror::Mirrors::X).unwrap();
    let batch = make_batch(2, 0, 2, first_mix(), train::Target::Heat);
    let before = trainer.loss(&batch);
    for _ in 0..10 {
        trainer.step(&batch, 3e-3);
    }
    assert!(trainer.loss(&batch) < before, "the constrained network still learns");
    let net = trainer.field().model().clone();
    assert!(mirror::equivariance_error(&net, rendered_batch(2), mirror::Mirror::X) < 1e-5);
    // A configuration that cannot be equivariant is refused with the reason.
    let err = Trainer::new(&UNetConfig { width: 8, groups: 4, ..UNetConfig::default() }, 2, train::Target::Heat)
        .mirror_equivariant(mirror::Mirrors::X)
        .err()
        .unwrap();
    assert!(err.contains("4 x 4"), "{err}");
}

#[test]
fn the_shipped_weights_are_mirror_equivariant_and_split_two_mirrored_goals() {
    let _serial = serial();
    use heatplan::map::{Map, Scene, Starts};
    use heatplan::params::{OnCollision, SamplerParams};
    let field = LearnedField::pretrained().unwrap();
    assert_eq!(field.model().config().down_kernel, 4);
    let error = heatplan::model::mirror::equivariance_error(field.model(), rendered_batch(2), heatplan::model::mirror::Mirror::X);
    assert!(error < 1e-4, "the half-precision weights stay equivariant: {error}");
    // The map of tests/table.rs on which the family-data network sends 95-100% of the particles
    // to one goal: open space, the goals mirrored about the start region's axis.
    let mut scene = Scene::new(Map::empty(), vec![[16.0, 20.0], [48.0, 20.0]]);
    scene.starts = Starts::Rect([26.0, 44.0, 12.0, 12.0]);
    let grid = field.fields(&field.input_image(&scene, 3));
    for (name, params) in [
        ("paper", SamplerParams { on_collision: OnCollision::Stop, ..Default::default() }),
        ("robust", SamplerParams::robust(OnCollision::Stop)),
    ] {
        for seed in 1..=3 {
            let m = heatplan::eval::run_scene(&scene, &grid, 200, params, seed).unwrap();
            assert!(m.success_rate.unwrap() >= 0.95, "{name} seed {seed}: {:?}", m.success_rate);
            // Each goal gets at least a quarter. The exact field gives 38.5-48% to the left one;
            // the networks have given 23.5-47.5%; the bar is there to catch a collapse onto one
            // goal (session 5's family-data network sent 95-100% of the particles to one).
            assert!(m.mode_shares.iter().all(|&s| s >= 0.25), "{name} seed {seed}: mode shares {:?}", m.mode_shares);
        }
    }
}

#[test]
fn the_shipped_weights_plan_the_maze_example_whose_goal_is_near_the_edge() {
    let _serial = serial();
    // Issue 9's example: a maze whose goal (57.5, 55) is 9 px from the bottom edge, in a corner
    // the training maps' goals rarely reach. Session 8's network planned it 2%, the shipped one
    // (trained with shifted maps, `train --shift-share`) 99% with the file's seed, as
    // `heatplan plan examples/maze.json --field learned --robust --on-collision reject` does.
    use heatplan::params::{OnCollision, SamplerParams};
    let loaded = heatplan::scenario::load(include_bytes!("../examples/maze.json")).unwrap();
    let (sc, scene) = (loaded.scenario, loaded.scene);
    let field = LearnedField::pretrained().unwrap();
    let grid = field.fields(&field.input_image(&scene, sc.seed()));
    let m = heatplan::eval::run_scene(&scene, &grid, sc.particles(), SamplerParams::robust(OnCollision::Reject), sc.seed()).unwrap();
    assert!(m.success_rate.unwrap() >= 0.95, "examples/maze.json, learned field: {:?}", m.success_rate);
}

#[test]
fn the_far_field_target_is_the_planners_field_capped_where_the_heat_is_unresolved() {
    let _serial = serial();
    // A serpentine: a route that winds across the whole map, so the narrow levels' heat is
    // unresolved over most of it.
    let scene = heatplan::families::episode(3, heatplan::families::Family::Serpentine);
    let cap = 3.0;
    let target = train::far_field_target(&scene, cap);
    let solved = fields::solved_field(&scene).to_sigma_scaled();
    let planner = fields::exact_field(&scene).to_sigma_scaled();
    let scale = train::Target::Heat.output_scale();
    let (mut far, mut capped) = ([0usize; LEVELS], 0);
    for l in 0..LEVELS {
        let (x, y) = (2 * l * CELLS, (2 * l + 1) * CELLS);
        for c in 0..CELLS {
            let (t, s, p) = ([target[x + c], target[y + c]], [solved[x + c], solved[y + c]], [planner[x + c], planner[y + c]]);
            if s == p {
                assert_eq!(t, s, "level {l} cell {c}: where the heat is resolved the target is the solved score");
                continue;
            }
            far[l] += 1;
            let (nt, np) = (t[0].hypot(t[1]), p[0].hypot(p[1]));
            assert!(nt <= cap * scale[l] * (1.0 + 1e-5), "level {l} cell {c}: {nt} over the cap {}", cap * scale[l]);
            assert!((t[0] * p[0] + t[1] * p[1]) >= 0.9999 * nt * np, "level {l} cell {c}: the direction is the planner's");
            if np > cap * scale[l] {
                capped += 1;
                assert!((nt - cap * scale[l]).abs() <= 1e-4 * nt, "level {l} cell {c}: capped to the limit, not below it");
            } else {
                assert_eq!(t, p, "level {l} cell {c}: under the cap the planner's far field as it is");
            }
        }
    }
    eprintln!("far-field cells per level {far:?}, {capped} capped");
    // The narrowest level is mostly far field; the widest, whose heat fills the map, is not.
    assert!(far[0] > CELLS / 4, "far-field cells per level {far:?}");
    assert!(far[0] > far[LEVELS - 1], "far-field cells per level {far:?}");
    assert!(capped > 0, "some far-field cells exceed the cap ({far:?})");
}

#[test]
fn the_average_of_networks_is_their_elementwise_mean() {
    let _serial = serial();
    use heatplan::model::average::average;
    let dev = device();
    dev.seed(11);
    let (a, b) = (UNet::new(&UNetConfig::mirror(), &dev), UNet::new(&UNetConfig::mirror(), &dev));
    let x = rendered_batch(2);
    let out = |m: &UNet| m.forward(x.clone()).into_data().try_to_vec::<f32>().unwrap();
    // The largest difference relative to the largest output.
    let diff = |p: &[f32], q: &[f32]| {
        p.iter().zip(q).map(|(u, v)| (u - v).abs()).fold(0.0f32, f32::max) / q.iter().fold(1e-6f32, |m, v| m.max(v.abs()))
    };
    // The mean of a network with itself is the network; a mean of {a, a, b, b} is the mean of
    // {a, b} (up to f32 rounding); and that mean is neither of the two.
    assert!(diff(&out(&average(&[a.clone(), a.clone()]).unwrap()), &out(&a)) < 1e-5);
    let ab = out(&average(&[a.clone(), b.clone()]).unwrap());
    assert!(diff(&out(&average(&[a.clone(), a.clone(), b.clone(), b.clone()]).unwrap()), &ab) < 1e-5);
    assert!(diff(&ab, &out(&a)) > 1e-2 && diff(&ab, &out(&b)) > 1e-2);
    // Networks of two architectures are refused, naming a parameter's shapes.
    let plain = UNet::new(&UNetConfig::default(), &dev);
    let Err(err) = average(&[a, plain]) else { panic!("networks of different architectures averaged") };
    assert!(err.contains("shape"), "{err}");
    assert!(average(&[]).is_err());
}

#[test]
fn a_far_field_head_trained_alone_leaves_the_fields_bit_for_bit_and_keeps_the_mirror() {
    let _serial = serial();
    use burn::module::Module;
    use heatplan::model::mirror::{self, Mirror, Mirrors};
    // The shipped U-net with a fresh head, trained alone on a batch: the head learns, the
    // U-net's fields stay the shipped ones exactly (the head reads them detached and no fields'
    // loss is taken), and the file records the head.
    let shipped = LearnedField::pretrained().unwrap().without_far_head();
    let plain = weights::to_bytes(shipped.model(), Precision::F16).unwrap();
    let config = UNetConfig { far_head: true, ..shipped.model().config() };
    let mut trainer = Trainer::new(&config, 4, train::Target::Heat);
    let fresh = weights::load_warm_start(&mut trainer.model, &plain).unwrap();
    assert!(!fresh.is_empty() && fresh.iter().all(|k| k.contains("far.")), "{fresh:?}");
    let mut trainer = trainer.mirror_equivariant(Mirrors::X).unwrap();
    trainer.loss_weights.freeze_fields = true;
    let batch = make_batch(2, 0, 2, first_mix(), train::Target::Heat);
    let before = trainer.loss(&batch);
    for _ in 0..30 {
        trainer.step(&batch, 3e-3);
    }
    let after = trainer.loss(&batch);
    assert!(after < 0.7 * before, "the head's loss {before} -> {after}");
    let planes = input_planes(&render::render_with(&fixed_scenes()[2].0, 5, shipped.model().config().goal_layer));
    let trained = trainer.field();
    assert_eq!(trained.raw_from_planes(&planes, 1), shipped.raw_from_planes(&planes, 1));
    let bytes = weights::to_bytes(&trained.model().clone(), Precision::F16).unwrap();
    assert!(weights::config_of(&bytes).unwrap().far_head);
    // The head's logits come with the fields, and a network without its head has none.
    assert!(trained.raw_and_far_from_planes(&planes, 1).1.is_some());
    assert!(trained.without_far_head().raw_and_far_from_planes(&planes, 1).1.is_none());
    // Projected, a jittered head is mirror-equivariant: the logits of the mirrored image are
    // the mirrored logits.
    let dev = device();
    dev.seed(8);
    let x = rendered_batch(2);
    let raw = UNet::new(&UNetConfig { far_head: true, ..UNetConfig::mirror() }, &dev).map(&mut Jitter(0.05));
    let logits = |net: &UNet, x: burn::tensor::Tensor<4>| net.forward_all(x).far_logits.unwrap();
    let error = |net: &UNet| {
        let a = logits(net, mirror::mirror_image(x.clone(), Mirror::X));
        let b = logits(net, x.clone()).flip([3]);
        (a - b.clone()).abs().max().into_scalar::<f32>() / b.abs().max().into_scalar::<f32>()
    };
    let before = error(&raw);
    let net = mirror::project(raw, Mirrors::X);
    let after = error(&net);
    println!("far-field head, equivariance error: random {before}, projected {after}");
    assert!(before > 0.05, "{before}");
    assert!(after < 1e-5, "{after}");
}

#[test]
fn the_far_field_head_reads_the_frame_as_insulating_and_goals_only_in_free_cells() {
    use heatplan::map::Grid;
    use heatplan::model::far;
    let grid = Grid::PAPER;
    let n = grid.cells();
    // Logits: everything free, a goal blob at (20, 20) and one at (0, 0) in the frame; an
    // insulator across row 30 with a goal logit on it too.
    let mut logits = vec![-5.0f32; 2 * n];
    for (x, y) in [(20, 20), (21, 20), (0, 0), (10, 30)] {
        logits[far::GOAL * n + grid.idx(x, y)] = 5.0;
    }
    for x in 0..64 {
        logits[far::INSULATOR * n + grid.idx(x, 30)] = 5.0;
    }
    let (ins, goals) = far::read(&logits, grid);
    assert_eq!(goals, vec![grid.idx(20, 20), grid.idx(21, 20)]);
    assert!(ins[grid.idx(0, 0)] && ins[grid.idx(1, 40)] && ins[grid.idx(63, 5)] && ins[grid.idx(10, 30)]);
    assert!(!ins[grid.idx(2, 2)] && !ins[grid.idx(20, 20)]);
    assert_eq!(ins.iter().filter(|&&b| b).count(), n - 60 * 60 + 60);
}

#[test]
fn the_passage_cells_are_the_free_cells_between_two_insulators() {
    use burn::tensor::{Tensor, TensorData};
    use heatplan::map::Grid;
    // A wall along column 30 (x = 29..=31) with a one-cell door at row 20 and a two-cell door at
    // rows 40-41; a one-cell gap between two blocks in row 50 (x = 10 and x = 12 insulate).
    let grid = Grid::PAPER;
    let mut free = vec![1.0f32; grid.cells()];
    for y in 0..64 {
        for x in 0..64 {
            let wall = (29..=31).contains(&x) && y != 20 && y != 40 && y != 41;
            if grid.in_frame(x, y) || wall || (y == 50 && (x == 10 || x == 12)) {
                free[grid.idx(x, y)] = 0.0;
            }
        }
    }
    let t = Tensor::<4>::from_data(TensorData::new(free, [1, 1, 64, 64]), &device());
    let doors = train::passage_cells(t).into_data().try_to_vec::<f32>().unwrap();
    let marked: Vec<(usize, usize)> = (0..grid.cells()).filter(|&c| doors[c] > 0.0).map(|c| grid.xy(c)).collect();
    let mut expected = vec![(29, 20), (30, 20), (31, 20), (11, 50)];
    expected.sort_by_key(|&(x, y)| grid.idx(x, y));
    assert_eq!(marked, expected);
}

#[test]
fn the_shipped_far_field_head_reads_the_insulators_and_the_goals_of_held_out_maps() {
    let _serial = serial();
    use heatplan::eval::{episode, Suite};
    use heatplan::families::Family;
    use heatplan::generate::Setting;
    use heatplan::map::{dist, Grid};
    use heatplan::model::far;
    // Five episodes of every setting and family of the evaluation (base seed 2023, streams the
    // training never draws).
    let net = LearnedField::pretrained().unwrap();
    assert!(net.model().config().far_head, "the shipped network has a far-field head");
    let mut suites = vec![Suite::Paper(Setting::Uni), Suite::Paper(Setting::Multi), Suite::Paper(Setting::Unreachable), Suite::Rich];
    suites.extend(Family::all().map(Suite::Family));
    let grid = Grid::PAPER;
    let (mut cells, mut wrong, mut goals, mut found, mut stray) = (0usize, 0usize, 0usize, 0usize, 0usize);
    for suite in suites {
        for e in 0..5 {
            let ep = episode(suite, 2023, e);
            let planes = input_planes(&net.input_image(&ep.scene, ep.seed));
            let (ins, cells_read) = far::read(&net.raw_and_far_from_planes(&planes, 1).1.unwrap(), grid);
            let truth = ep.scene.map.insulators();
            cells += grid.cells();
            wrong += ins.iter().zip(truth).filter(|(a, b)| a != b).count();
            for g in &ep.scene.goals {
                let (x, y) = grid.cell_of(*g).unwrap();
                if !truth[grid.idx(x, y)] {
                    goals += 1;
                    found += cells_read.iter().any(|&c| dist(grid.centre(c), *g) < 3.0) as usize;
                }
            }
            stray += cells_read.iter().filter(|&&c| ep.scene.goals.iter().all(|g| dist(grid.centre(c), *g) > 8.0)).count();
        }
    }
    println!("far-field head: {wrong} of {cells} cells read wrongly, {found} of {goals} goals found, {stray} goal cells more than 8 px from every goal");
    assert!((wrong as f64) < 0.002 * cells as f64, "{wrong} of {cells} cells read wrongly");
    assert_eq!(found, goals, "every goal in free space is read");
    assert!(stray <= 2, "{stray} goal cells far from every goal");
}

#[test]
fn the_shipped_far_field_head_plans_the_maze_episodes_the_u_net_alone_missed() {
    let _serial = serial();
    use heatplan::eval::{episode, Suite};
    use heatplan::families::Family;
    use heatplan::params::{OnCollision, SamplerParams};
    // The U-net alone (`--no-far-head`) planned maze-095 43% and maze-015 62%, pointing into dead
    // ends far from the goal (`pretrained/MODEL_CARD.md`, "Session 16"); with the far field taken
    // along the routes its head reads, each plans as the exact field does.
    let net = LearnedField::pretrained().unwrap();
    let params = SamplerParams::robust(OnCollision::Reject);
    for e in [95, 15] {
        let ep = episode(Suite::Family(Family::Maze), 2023, e);
        let rate = |net: &LearnedField| {
            let field = heatplan::fields::learned(net, &ep.scene, ep.seed).field;
            heatplan::eval::run_scene(&ep.scene, &field, 100, params, ep.seed).unwrap().success_rate.unwrap()
        };
        let with_head = rate(&net);
        let alone = rate(&LearnedField::pretrained().unwrap().without_far_head());
        println!("{}: {with_head} with the far-field head, {alone} without", ep.name);
        assert!(with_head >= 0.95, "{}: {with_head}", ep.name);
        assert!(alone < 0.8, "{}: the U-net alone plans {alone}: no longer one of its misses", ep.name);
    }
}
