//! The learned score field: the shipped weights (they load, give the same fields batched or
//! not, match the exact field, are mirror-equivariant, plan the examples), weight I/O, the
//! mirror projection and the far-field head's reading.

#[path = "common/learned.rs"]
mod learned;

use heatplan::learned::fields;
use heatplan::learned::model::unet::{UNet, UNetConfig};
use heatplan::learned::model::weights::{self, Precision};
use heatplan::learned::model::{device, LearnedField, PRETRAINED_BPK};
use heatplan::learned::render;
use heatplan::learned::render::input_planes;
use heatplan::learned::train;
use heatplan::params::{CELLS, LEVELS};
use learned::{fixed_scenes, rendered_batch, serial};

fn mean_cosine(field: &LearnedField, scenes: &[(heatplan::method::map::Scene, u64)]) -> ([f64; LEVELS], f64) {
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

/// A network's left-right equivariance error on `x`, its projection and the projection's error.
fn projected_left_right(raw: UNet, x: &burn::tensor::Tensor<4>) -> (f32, UNet, f32) {
    use heatplan::learned::model::mirror;
    let before = mirror::equivariance_error(&raw, x.clone());
    let net = mirror::project(raw);
    let after = mirror::equivariance_error(&net, x.clone());
    (before, net, after)
}

#[test]
fn projected_weights_are_mirror_equivariant() {
    let _serial = serial();
    use heatplan::learned::model::mirror;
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
    let again = mirror::project(net.clone());
    let (a, b) = (net.forward_normalized(x.clone()), again.forward_normalized(x.clone()));
    assert!((a.clone() - b).abs().max().into_scalar::<f32>() < 1e-5);
    let loaded = weights::from_bytes_any(&weights::to_bytes(&net, Precision::F32).unwrap(), &dev).unwrap();
    assert_eq!(loaded.config(), net.config());
    assert!(mirror::equivariance_error(&loaded, x.clone()) < 1e-5);
    // 3 x 3 stride-2 windows do not map onto windows: the same projection leaves an error.
    assert!(mirror::unsupported(&UNetConfig::default()).is_some());
    let odd = mirror::project_unchecked(UNet::new(&UNetConfig { width: 8, groups: 4, ..UNetConfig::default() }, &dev));
    let odd_error = mirror::equivariance_error(&odd, x);
    println!("3 x 3 down-sampling, projected: {odd_error}");
    assert!(odd_error > 1e-3);
}

#[test]
fn the_shipped_weights_are_mirror_equivariant_and_split_two_mirrored_goals() {
    let _serial = serial();
    use heatplan::method::map::{Map, Scene, Starts};
    use heatplan::params::{OnCollision, SamplerParams};
    let field = LearnedField::pretrained().unwrap();
    assert_eq!(field.model().config().down_kernel, 4);
    let error = heatplan::learned::model::mirror::equivariance_error(field.model(), rendered_batch(2));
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
            let m = heatplan::evaluation::eval::run_scene(&scene, &grid, 200, params, seed).unwrap();
            assert!(m.success_rate.unwrap() >= 0.95, "{name} seed {seed}: {:?}", m.success_rate);
            // Each goal gets at least a quarter. The exact field gives 38.5-48% to the left one;
            // the networks have given 23.5-47.5%; the bar is there to catch a collapse onto one
            // goal (a network that was not equivariant sent 95-100% of the particles to one).
            assert!(m.mode_shares.iter().all(|&s| s >= 0.25), "{name} seed {seed}: mode shares {:?}", m.mode_shares);
        }
    }
}

#[test]
fn the_shipped_weights_plan_the_maze_example_whose_goal_is_near_the_edge() {
    let _serial = serial();
    // A maze whose goal (57.5, 55) is 9 px from the bottom edge, in a corner the training maps'
    // goals rarely reach. A network trained without shifted maps planned it 2%, the shipped one
    // (trained with shifted maps, `train --shift-share`) 99% with the file's seed, as
    // `heatplan plan examples/maze.json --field learned --robust --on-collision reject` does.
    use heatplan::params::{OnCollision, SamplerParams};
    let loaded = heatplan::io::scenario::load(include_bytes!("../examples/maze.json")).unwrap();
    let (sc, scene) = (loaded.scenario, loaded.scene);
    let field = LearnedField::pretrained().unwrap();
    let grid = field.fields(&field.input_image(&scene, sc.seed()));
    let m = heatplan::evaluation::eval::run_scene(&scene, &grid, sc.particles(), SamplerParams::robust(OnCollision::Reject), sc.seed())
        .unwrap();
    assert!(m.success_rate.unwrap() >= 0.95, "examples/maze.json, learned field: {:?}", m.success_rate);
}

#[test]
fn the_far_field_head_reads_the_frame_as_insulating_and_goals_only_in_free_cells() {
    use heatplan::learned::model::far;
    use heatplan::method::map::Grid;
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
fn the_shipped_far_field_head_reads_the_insulators_and_the_goals_of_held_out_maps() {
    let _serial = serial();
    use heatplan::evaluation::eval::{episode, Suite};
    use heatplan::learned::families::Family;
    use heatplan::learned::generate::Setting;
    use heatplan::learned::model::far;
    use heatplan::method::map::{dist, Grid};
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
    use heatplan::evaluation::eval::{episode, Suite};
    use heatplan::learned::families::Family;
    use heatplan::params::{OnCollision, SamplerParams};
    // The U-net alone (`--no-far-head`) planned maze-095 43% and maze-015 62%, pointing into dead
    // ends far from the goal (`pretrained/MODEL_CARD.md`); with the far field taken
    // along the routes its head reads, each plans as the exact field does.
    let net = LearnedField::pretrained().unwrap();
    let params = SamplerParams::robust(OnCollision::Reject);
    for e in [95, 15] {
        let ep = episode(Suite::Family(Family::Maze), 2023, e);
        let rate = |net: &LearnedField| {
            let field = heatplan::learned::fields::learned(net, &ep.scene, ep.seed).field;
            heatplan::evaluation::eval::run_scene(&ep.scene, &field, 100, params, ep.seed).unwrap().success_rate.unwrap()
        };
        let with_head = rate(&net);
        let alone = rate(&LearnedField::pretrained().unwrap().without_far_head());
        println!("{}: {with_head} with the far-field head, {alone} without", ep.name);
        assert!(with_head >= 0.95, "{}: {with_head}", ep.name);
        assert!(alone < 0.8, "{}: the U-net alone plans {alone}: not one of its misses", ep.name);
    }
}
