//! Training: the loss and its terms, the data (shifted maps, close goals, the far-field
//! target), reproducible and resumable runs, checkpoints that survive a kill between any two
//! writes, and the refusals of a run that cannot start.

#[path = "common/learned.rs"]
mod learned;

use heatplan::learned::fields;
use heatplan::learned::generate;
use heatplan::learned::model::unet::{UNet, UNetConfig};
use heatplan::learned::model::weights::{self, Precision};
use heatplan::learned::model::{device, LearnedField};
use heatplan::learned::render;
use heatplan::learned::render::input_planes;
use heatplan::learned::train::{self, make_batch, RunOptions, TrainConfig, Trainer};
use heatplan::params::{CELLS, LEVELS};
use learned::{fixed_scenes, rendered_batch, serial};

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
fn wall_row_scene(
    y: usize,
    xs: std::ops::Range<usize>,
    goals: Vec<[f32; 2]>,
) -> (heatplan::method::map::Map, heatplan::method::map::Scene, Vec<f32>) {
    let mut obstacle = vec![false; CELLS];
    for x in xs {
        obstacle[y * 64 + x] = true;
    }
    let map = heatplan::method::map::Map::new(obstacle);
    let scene = heatplan::method::map::Scene::new(map.clone(), goals);
    let mask = map.insulators().iter().map(|&i| if i { 0.0 } else { 1.0 }).collect();
    (map, scene, mask)
}

#[test]
fn the_cells_between_close_goals_can_be_left_out_of_the_direction_loss_and_weighed_on_their_own() {
    use heatplan::method::map::dist;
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
    let _ = std::fs::remove_dir_all(&base);
    let config = TrainConfig { seed: 5, val_every: 2, ..tiny_config(4) };
    let opts = |name: &str, resume: bool, max_secs: Option<f64>| RunOptions {
        dir: base.join(name),
        out: base.join(name).join("w.bpk"),
        f32_out: true,
        ckpt_secs: 1e9,
        max_secs,
        resume,
        progress: false,
        writer: train::Writer::atomic(),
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
    // The final weights record what they were trained on, so they cannot be loaded as another kind of field.
    let out = std::fs::read(base.join("a").join("w.bpk")).unwrap();
    assert_eq!(weights::target_of(&out).unwrap(), Some(config.target));
    let state = train::checkpoint::read_state(&train::checkpoint::RunFiles::in_dir(&base.join("a"))).unwrap();
    assert_eq!((state.weights.as_str(), state.optim.as_str()), ("ckpt-0000004.bpk", "optim-0000004.bin"));
    for f in ["loss.csv", "val.csv", "loss.png", "state.json", &state.weights, &state.optim] {
        assert!(base.join("a").join(f).exists(), "{f} missing");
    }
    // Only the last checkpoint's files are kept.
    let names: Vec<String> =
        std::fs::read_dir(base.join("b")).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(!names.iter().any(|n| n.contains("0000001")), "{names:?}");
    let loss_a = std::fs::read_to_string(base.join("a/loss.csv")).unwrap();
    let loss_b = std::fs::read_to_string(base.join("b/loss.csv")).unwrap();
    let cols = |s: &str| s.lines().map(|l| l.split(',').take(3).collect::<Vec<_>>().join(",")).collect::<Vec<_>>();
    assert_eq!(cols(&loss_a), cols(&loss_b));
    let _ = std::fs::remove_dir_all(&base);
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
        writer: train::Writer::atomic(),
    }
}

#[test]
fn resume_refuses_a_checkpoint_that_is_not_this_run() {
    let _serial = serial();
    let base = std::env::temp_dir().join(format!("heatplan-resume-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let (c, d) = (base.join("c"), base.join("d"));
    train::train(&tiny_config(3), &tiny_opts(&c, false)).unwrap();
    // A step count above --steps.
    let e = train::train(&tiny_config(2), &tiny_opts(&c, true)).unwrap_err();
    assert!(e.contains("past --steps 2"), "{e}");
    // An optimiser state of another run (another width).
    let mut other = tiny_config(1);
    other.unet = UNetConfig { width: 4, groups: 2, ..UNetConfig::default() };
    train::train(&other, &tiny_opts(&d, false)).unwrap();
    let (optim_c, optim_d) = (c.join("optim-0000003.bin"), d.join("optim-0000001.bin"));
    let own = std::fs::read(&optim_c).unwrap();
    std::fs::copy(&optim_d, &optim_c).unwrap();
    let e = train::train(&tiny_config(4), &tiny_opts(&c, true)).unwrap_err();
    assert!(e.contains("not the optimiser state"), "{e}");
    std::fs::write(&optim_c, own).unwrap();
    // Weights of another width, and of the same width with a far-field head the run does not
    // have: the fingerprint, and without one the shape, refuses them.
    let ckpt_c = c.join("ckpt-0000003.bpk");
    std::fs::copy(d.join("ckpt-0000001.bpk"), &ckpt_c).unwrap();
    let e = train::train(&tiny_config(4), &tiny_opts(&c, true)).unwrap_err();
    assert!(e.contains("not the network this checkpoint wrote"), "{e}");
    let state_path = c.join("state.json");
    let mut state: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&state_path).unwrap()).unwrap();
    state["weights_fnv"] = serde_json::Value::Null;
    std::fs::write(&state_path, serde_json::to_string(&state).unwrap()).unwrap();
    let e = train::train(&tiny_config(4), &tiny_opts(&c, true)).unwrap_err();
    assert!(e.contains("width 4") && e.contains("width 8"), "{e}");
    let far = UNet::new(&UNetConfig { far_head: true, ..tiny_config(1).unet }, &device());
    std::fs::write(&ckpt_c, weights::to_bytes(&far, Precision::F32).unwrap()).unwrap();
    let e = train::train(&tiny_config(4), &tiny_opts(&c, true)).unwrap_err();
    assert!(e.contains("a far-field head") && e.contains("no far-field head"), "{e}");
    // A manifest that names a file outside the run directory.
    state["weights"] = serde_json::json!("../elsewhere.bpk");
    std::fs::write(&state_path, serde_json::to_string(&state).unwrap()).unwrap();
    let e = train::train(&tiny_config(4), &tiny_opts(&c, true)).unwrap_err();
    assert!(e.contains("not a file of the run directory"), "{e}");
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
fn a_shifted_training_map_moves_obstacles_and_goals_and_keeps_the_goals_off_the_frame() {
    let _serial = serial();
    let scene = generate::rich_episode(930_123);
    let grid = scene.map.grid();
    let edge = |s: &heatplan::method::map::Scene, axis: usize| {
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
fn equivariant_training_stays_equivariant() {
    let _serial = serial();
    use heatplan::learned::model::mirror;
    let config = UNetConfig { width: 8, groups: 4, ..UNetConfig::mirror() };
    let mut trainer = Trainer::new(&config, 2, train::Target::Heat).mirror_equivariant().unwrap();
    let batch = make_batch(2, 0, 2, first_mix(), train::Target::Heat);
    let before = trainer.loss(&batch);
    for _ in 0..10 {
        trainer.step(&batch, 3e-3);
    }
    assert!(trainer.loss(&batch) < before, "the constrained network still learns");
    let net = trainer.field().model().clone();
    assert!(mirror::equivariance_error(&net, rendered_batch(2)) < 1e-5);
    // A configuration that cannot be equivariant is refused with the reason.
    let err = Trainer::new(&UNetConfig { width: 8, groups: 4, ..UNetConfig::default() }, 2, train::Target::Heat)
        .mirror_equivariant()
        .err()
        .unwrap();
    assert!(err.contains("4 x 4"), "{err}");
}

#[test]
fn the_far_field_target_is_the_planners_field_capped_where_the_heat_is_unresolved() {
    let _serial = serial();
    // A serpentine: a route that winds across the whole map, so the narrow levels' heat is
    // unresolved over most of it.
    let scene = heatplan::learned::families::episode(3, heatplan::learned::families::Family::Serpentine);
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
fn a_far_field_head_trained_alone_leaves_the_fields_bit_for_bit_and_keeps_the_mirror() {
    let _serial = serial();
    use burn::module::Module;
    use heatplan::learned::model::mirror;
    // The shipped U-net with a fresh head, trained alone on a batch: the head learns, the
    // U-net's fields stay the shipped ones exactly (the head reads them detached and no fields'
    // loss is taken), and the file records the head.
    let shipped = LearnedField::pretrained().unwrap().without_far_head();
    let plain = weights::to_bytes(shipped.model(), Precision::F16).unwrap();
    let config = UNetConfig { far_head: true, ..shipped.model().config() };
    let mut trainer = Trainer::new(&config, 4, train::Target::Heat);
    let fresh = weights::load_warm_start(&mut trainer.model, &plain).unwrap();
    assert!(!fresh.is_empty() && fresh.iter().all(|k| k.contains("far.")), "{fresh:?}");
    let mut trainer = trainer.mirror_equivariant().unwrap();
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
        let a = logits(net, mirror::mirror_image(x.clone()));
        let b = logits(net, x.clone()).flip([3]);
        (a - b.clone()).abs().max().into_scalar::<f32>() / b.abs().max().into_scalar::<f32>()
    };
    let before = error(&raw);
    let net = mirror::project(raw);
    let after = error(&net);
    println!("far-field head, equivariance error: random {before}, projected {after}");
    assert!(before > 0.05, "{before}");
    assert!(after < 1e-5, "{after}");
}

/// A writer that writes (atomically) the first `n` files of a run and fails at the next, as a
/// kill there would stop the run; it counts the writes it was asked for.
fn failing_writer(n: usize, count: std::sync::Arc<std::sync::atomic::AtomicUsize>) -> train::Writer {
    train::Writer(std::sync::Arc::new(move |path: &std::path::Path, bytes: &[u8]| {
        if count.fetch_add(1, std::sync::atomic::Ordering::SeqCst) >= n {
            return Err(format!("{}: killed before this write", path.display()));
        }
        heatplan::files::write_atomic(path, bytes)
    }))
}

#[test]
fn a_run_killed_between_any_two_writes_resumes_to_the_weights_of_an_uninterrupted_one() {
    let _serial = serial();
    let base = std::env::temp_dir().join(format!("heatplan-kill-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    // A checkpoint after every step: each writes the weights, the Adam state, the two logs and
    // the manifest; the final weights follow.
    let config = TrainConfig { seed: 3, ..tiny_config(3) };
    let opts = |name: &str, resume: bool| RunOptions { ckpt_secs: 0.0, ..tiny_opts(&base.join(name), resume) };
    let whole = train::train(&config, &opts("whole", false)).unwrap();
    assert!(whole.finished);
    let planes = input_planes(&render::render(&fixed_scenes()[1].0, 4));
    let fields_of = |name: &str| {
        let net = weights::load_file(&base.join(name).join("w.bpk"), &config.unet, &device()).unwrap();
        LearnedField::new(net, device()).raw_from_planes(&planes, 1)
    };
    let expected = fields_of("whole");
    let loss_rows = |name: &str| {
        let text = std::fs::read_to_string(base.join(name).join("loss.csv")).unwrap();
        text.lines().map(|l| l.split(',').take(3).collect::<Vec<_>>().join(",")).collect::<Vec<_>>()
    };
    let writes = 3 * 5 + 1;
    for n in 0..writes {
        let name = format!("killed-{n}");
        let count = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let killed = RunOptions { writer: failing_writer(n, count.clone()), ..opts(&name, false) };
        let e = train::train(&config, &killed).unwrap_err();
        assert!(e.contains("killed before this write"), "write {n}: {e}");
        assert_eq!(count.load(std::sync::atomic::Ordering::SeqCst), n + 1, "the run stopped at write {n}");
        // The last whole checkpoint, if the kill left one, resumes; else the run starts afresh.
        let dir = base.join(&name);
        let resume = dir.join("state.json").exists();
        assert_eq!(resume, n >= 5, "write {n}: a manifest exists once the first checkpoint is whole");
        let done = train::train(&config, &opts(&name, resume)).unwrap();
        assert!(done.finished, "write {n}");
        assert_eq!(fields_of(&name), expected, "killed at write {n}, resumed: other weights");
        assert_eq!(loss_rows(&name), loss_rows("whole"), "killed at write {n}, resumed: another loss log");
    }
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_checkpoint_of_the_file_layout_without_names_resumes() {
    let _serial = serial();
    // A manifest that names no files stands for `ckpt.bpk` and `optim.bin` without
    // fingerprints of the weights.
    let dir = std::env::temp_dir().join(format!("heatplan-layout-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let stopped = RunOptions { max_secs: Some(0.0), ..tiny_opts(&dir, false) };
    assert_eq!(train::train(&tiny_config(2), &stopped).unwrap().steps_done, 1);
    let state_path = dir.join("state.json");
    let mut state: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&state_path).unwrap()).unwrap();
    std::fs::rename(dir.join(state["weights"].as_str().unwrap()), dir.join("ckpt.bpk")).unwrap();
    std::fs::rename(dir.join(state["optim"].as_str().unwrap()), dir.join("optim.bin")).unwrap();
    for key in ["weights", "weights_fnv", "optim"] {
        state.as_object_mut().unwrap().remove(key);
    }
    std::fs::write(&state_path, serde_json::to_string(&state).unwrap()).unwrap();
    let done = train::train(&tiny_config(2), &tiny_opts(&dir, true)).unwrap();
    assert!(done.finished && done.steps_done == 2);
    assert!(!dir.join("ckpt.bpk").exists() && !dir.join("optim.bin").exists(), "the new checkpoint replaces them");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_refuses_before_any_work_what_it_cannot_train() {
    let _serial = serial();
    let dir = std::env::temp_dir().join(format!("heatplan-refuse-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let refused = |config: TrainConfig| train::train(&config, &tiny_opts(&dir, false)).unwrap_err();
    let unet = |width: usize, groups: usize| UNetConfig { width, groups, ..UNetConfig::default() };
    assert!(refused(TrainConfig { val_maps: 0, ..tiny_config(1) }).contains("--val-maps 0"));
    assert!(refused(TrainConfig { unet: unet(12, 8), ..tiny_config(1) }).contains("multiple of 8"));
    assert!(refused(TrainConfig { unet: unet(0, 8), ..tiny_config(1) }).contains("--width 0"));
    assert!(refused(TrainConfig { batch: 100_000, ..tiny_config(1) }).contains("--batch 100000: expected 1 to 64"));
    assert!(!dir.exists(), "nothing is created");
    // A directory that holds a run is refused without `resume`.
    train::train(&tiny_config(1), &tiny_opts(&dir, false)).unwrap();
    assert!(train::train(&tiny_config(1), &tiny_opts(&dir, false)).unwrap_err().contains("holds a run"));
    let _ = std::fs::remove_dir_all(&dir);
}
