//! `heatplan bench`: in-process timings of each stage (medians over repeated runs), with the
//! plain scalar explicit loop measured in the same run for the solver ratio, and the exact field
//! on maps of 64 to 512 cells a side ([`bench_maps::bench_scene`]).

use std::time::Instant;

use heatplan::evaluation::bench_maps;
use heatplan::evaluation::eval::episode;
use heatplan::evaluation::eval::Suite;
use heatplan::learned::fields;
use heatplan::method::heat::{self, Simd, SolverOptions};
use heatplan::method::sampler::Sampler;
use heatplan::params::SamplerParams;
use serde::Serialize;

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Runs of each fast stage at 64 x 64 (larger maps run 64^2 / side^2 as often, at least 5
    /// times; the plain loop runs a fifth as often, at least 3 times at 64 x 64 and once above).
    #[arg(long, default_value_t = 30)]
    pub runs: usize,
    /// Print one JSON object to stdout.
    #[arg(long)]
    pub json: bool,
    /// Sides of the square maps of the exact-field table (16..=512).
    #[arg(long, value_delimiter = ',', default_values_t = [64usize, 128, 256, 512])]
    pub sizes: Vec<usize>,
    /// Time the plain loop up to this side (it grows as side^4: about 0.25 s at 64, 4 s at 128,
    /// 60 s at 256).
    #[arg(long, default_value_t = 128)]
    pub plain_up_to: usize,
    /// Also time the exact field with each idea of the solver switched off, at every size (same
    /// run, interleaved).
    #[arg(long)]
    pub ablation: bool,
    /// Also time the learned fields of these networks (heat weight files), interleaved with the
    /// shipped network's.
    #[arg(long, num_args = 1..)]
    pub weights: Vec<std::path::PathBuf>,
}

/// Median wall time of `f` over `runs` runs, in milliseconds.
pub fn median_ms(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Wall times (ms) of each of `fs`, `runs` rounds, one run of each per round (so that the load
/// of the machine falls on all alike); the median and the fastest of each.
fn interleaved(runs: usize, fs: &mut [&mut dyn FnMut()]) -> Vec<(f64, f64)> {
    let mut t: Vec<Vec<f64>> = vec![Vec::new(); fs.len()];
    for _ in 0..runs.max(1) {
        for (f, t) in fs.iter_mut().zip(&mut t) {
            let s = Instant::now();
            f();
            t.push(s.elapsed().as_secs_f64() * 1e3);
        }
    }
    t.into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            (t[t.len() / 2], t[0])
        })
        .collect()
}

#[derive(Serialize)]
struct BenchReport {
    /// All ten levels plus score fields, fast solver.
    solver_ms: f64,
    /// The same by the plain scalar explicit loop.
    plain_loop_ms: f64,
    /// plain_loop_ms / solver_ms.
    solver_ratio: f64,
    /// The exact field (ten levels + score fields) on square maps of each size.
    sizes: Vec<SizeBench>,
    /// With `--ablation`: the exact field with one idea of the solver switched off.
    ablation: Vec<AblationRow>,
    /// One sampler iteration of 10 000 particles on the exact field.
    sampler_step_10k_ms: f64,
    /// Learned fields (all ten levels) for one map, one thread and all cores: the shipped
    /// network, then each of `--weights`.
    learned: Vec<LearnedBench>,
    /// One RRT* plan (Gaussian + RRT* baseline, default parameters) between points whose
    /// straight segment is blocked, so that the tree grows.
    rrt_plan_ms: f64,
}

#[derive(Serialize)]
struct SizeBench {
    side: usize,
    runs: usize,
    /// Median (and fastest) time of the exact field with the default solver (its workers:
    /// the machine's parallelism on large maps, one below).
    exact_ms: f64,
    exact_min_ms: f64,
    /// Workers of the default solver at this size (bands of the map, one thread each), and,
    /// when more than one, the median time of one worker alone.
    workers: usize,
    one_worker_ms: Option<f64>,
    /// Median time of the `exact-neumann` field (the same solve, the Neumann score), interleaved
    /// with the exact field.
    neumann_ms: f64,
    /// Sweeps of the Chebyshev recurrence (the plain loop takes 2 n_10^2 steps).
    /// On the map's own grid, and on the coarse grid of the wide levels (0: none).
    sweeps: (usize, usize),
    plain_steps: usize,
    /// The plain loop, up to `--plain-up-to`.
    plain_loop_ms: Option<f64>,
    ratio: Option<f64>,
}

#[derive(Serialize)]
struct AblationRow {
    side: usize,
    variant: &'static str,
    ms: f64,
    /// ms / the default solver's ms in the same rounds.
    vs_default: f64,
}

#[derive(Serialize)]
struct LearnedBench {
    /// "shipped" or the weight file's path.
    network: String,
    params: usize,
    /// It has a far-field head (timed with the far field it computes).
    far_head: bool,
    one_thread_ms: f64,
    all_cores_ms: f64,
    threads: usize,
}

/// Time the learned fields of one map (one forward pass, all ten levels) of the shipped network
/// and of each file of `weights`, interleaved, in a one-thread rayon pool and in the global
/// pool. An unreadable weight file is an error; no shipped weights, an empty table.
fn bench_learned(runs: usize, scene: &heatplan::method::map::Scene, weights: &[std::path::PathBuf]) -> Result<Vec<LearnedBench>, String> {
    use heatplan::learned::model::LearnedField;
    let Ok(shipped) = LearnedField::pretrained() else { return Ok(Vec::new()) };
    let mut nets = vec![("shipped".to_string(), shipped)];
    for w in weights {
        nets.push((w.display().to_string(), super::network_file(w, heatplan::learned::model::Target::Heat)?));
    }
    let imgs: Vec<_> = nets.iter().map(|(_, m)| m.input_image(scene, 1)).collect();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().map_err(|e| e.to_string())?;
    let time = |runs: usize| {
        let mut fs: Vec<Box<dyn FnMut()>> = nets
            .iter()
            .zip(&imgs)
            .map(|((_, m), img)| Box::new(|| drop(std::hint::black_box(m.fields(img)))) as Box<dyn FnMut()>)
            .collect();
        let mut refs: Vec<&mut dyn FnMut()> = fs.iter_mut().map(|f| &mut **f as &mut dyn FnMut()).collect();
        interleaved(runs, &mut refs)
    };
    let one_thread = one.install(|| time(runs));
    let all_cores = time(runs);
    Ok(nets
        .iter()
        .zip(one_thread.iter().zip(&all_cores))
        .map(|((name, m), (&(one_thread_ms, _), &(all_cores_ms, _)))| LearnedBench {
            network: name.clone(),
            params: m.num_params(),
            far_head: m.model().config().far_head,
            one_thread_ms,
            all_cores_ms,
            threads: rayon::current_num_threads(),
        })
        .collect())
}

/// Median time of one RRT* plan between free points of the maps whose straight segment
/// crosses an obstacle (so that the tree grows).
fn bench_rrt(runs: usize, scenes: &[heatplan::method::map::Scene]) -> Result<f64, String> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let mut pairs = Vec::new();
    for _ in 0..10_000 {
        if pairs.len() == 8 {
            break;
        }
        let scene = &scenes[pairs.len() % scenes.len()];
        let mut p = || [rng.random_range(4.0..60.0f32), rng.random_range(4.0..60.0f32)];
        let (a, b) = (p(), p());
        if scene.map.has_clearance(a) && scene.map.has_clearance(b) && scene.map.segment_hits_obstacle(a, b) {
            pairs.push((scene, a, b));
        }
    }
    if pairs.is_empty() {
        return Err("bench: no blocked pair of points found for RRT*".into());
    }
    let params = heatplan::evaluation::baselines::rrt::RrtParams::default();
    let mut k = 0;
    Ok(median_ms(runs, || {
        let (scene, a, b) = pairs[k % pairs.len()];
        let _ = std::hint::black_box(heatplan::evaluation::baselines::rrt::plan(&scene.map, a, b, &params, &mut rng));
        k += 1;
    }))
}

/// Runs at a side: `runs` at 64 x 64, fewer in proportion to the cells, at least `min`.
fn runs_at(runs: usize, side: usize, min: usize) -> usize {
    (runs * 64 * 64 / (side * side)).max(min)
}

/// The exact field on a `side` x `side` map: default solver, one worker, the plain loop.
fn bench_size(a: &BenchArgs, side: usize) -> SizeBench {
    let scene = bench_maps::bench_scene(side);
    let runs = runs_at(a.runs, side, 5);
    let default = SolverOptions::default();
    let one = SolverOptions { threads: 1, ..default };
    let workers = heat::workers(&default, scene.map.grid());
    let mut exact = || drop(std::hint::black_box(fields::exact_field(&scene)));
    let mut neumann = || drop(std::hint::black_box(fields::exact_neumann_field(&scene)));
    let mut one_worker = || drop(std::hint::black_box(fields::exact_field_with(&scene, &one)));
    let (exact, neumann_ms, one_worker_ms) = if workers > 1 {
        let t = interleaved(runs, &mut [&mut exact, &mut neumann, &mut one_worker]);
        (t[0], t[1].0, Some(t[2].0))
    } else {
        let t = interleaved(runs, &mut [&mut exact, &mut neumann]);
        (t[0], t[1].0, None)
    };
    let scale = scene.map.scale();
    let plain_steps = scale.level_steps(heatplan::params::LEVELS - 1);
    let plain_loop_ms = (side <= a.plain_up_to).then(|| {
        let plain_runs = runs_at((a.runs / 5).max(3), side, 1);
        let pb = super::progress(plain_runs as u64, &format!("plain {side}"));
        let t = median_ms(plain_runs, || {
            std::hint::black_box(fields::exact_field_by_plain_loop(&scene));
            pb.inc(1);
        });
        pb.finish_and_clear();
        t
    });
    SizeBench {
        side,
        runs,
        exact_ms: exact.0,
        exact_min_ms: exact.1,
        workers,
        one_worker_ms,
        neumann_ms,
        sweeps: heat::sweep_counts(&scene, &default),
        plain_steps,
        plain_loop_ms,
        ratio: plain_loop_ms.map(|p| p / exact.0),
    }
}

/// The exact field with each idea switched off, interleaved with the default, at one size.
fn bench_ablation(a: &BenchArgs, side: usize) -> Vec<AblationRow> {
    let scene = bench_maps::bench_scene(side);
    let d = SolverOptions::default();
    let variants: [(&'static str, SolverOptions); 10] = [
        ("default", d),
        ("SSE2 only (no AVX dispatch)", SolverOptions { simd: Simd::Baseline, ..d }),
        ("AVX2 instead of AVX-512", SolverOptions { simd: Simd::Avx2, ..d }),
        ("one even term per accumulation", SolverOptions { pair: false, ..d }),
        ("tolerance 1e-10 for the wide levels", SolverOptions { wide_tol: heat::CHEB_TOL, ..d }),
        ("every cell swept (no spans)", SolverOptions { gap: 0, ..d }),
        ("no band of reached rows", SolverOptions { band: false, ..d }),
        ("no wavefront (one sweep per pass)", SolverOptions { block: 1, ..d }),
        ("one worker (no bands)", SolverOptions { threads: 1, ..d }),
        ("every level on the map's own grid (no coarse grid)", SolverOptions { coarse_px: 0, ..d }),
    ];
    let scene = &scene;
    let mut fs: Vec<Box<dyn FnMut()>> = variants
        .iter()
        .map(|&(_, o)| -> Box<dyn FnMut()> { Box::new(move || drop(std::hint::black_box(fields::exact_field_with(scene, &o)))) })
        .collect();
    let mut refs: Vec<&mut dyn FnMut()> = fs.iter_mut().map(|f| &mut **f as &mut dyn FnMut()).collect();
    let t = interleaved(runs_at(a.runs, side, 5), &mut refs);
    variants.iter().zip(&t).map(|((name, _), &(ms, _))| AblationRow { side, variant: name, ms, vs_default: ms / t[0].0 }).collect()
}

pub fn run(a: &BenchArgs) -> Result<(), String> {
    if !(1..=10_000).contains(&a.runs) {
        return Err(format!("--runs: must be in 1..=10000, got {}", a.runs));
    }
    if let Some(s) = a.sizes.iter().find(|s| !(heatplan::params::MIN_SIDE..=heatplan::params::MAX_SIDE).contains(s)) {
        return Err(format!("--sizes: {s} is outside {}..={}", heatplan::params::MIN_SIDE, heatplan::params::MAX_SIDE));
    }
    let scenes: Vec<_> = (0..4).map(|e| episode(Suite::Rich, 99, e).scene).collect();
    // Warm up (the first milliseconds of a process run slower: page faults, clock ramp-up).
    let warm = Instant::now();
    while warm.elapsed().as_secs_f64() < 0.3 {
        std::hint::black_box(fields::exact_field(&scenes[0]));
    }
    let mut k = 0;
    let solver_ms = median_ms(a.runs, || {
        std::hint::black_box(fields::exact_field(&scenes[k % scenes.len()]));
        k += 1;
    });
    let plain_runs = (a.runs / 5).max(3);
    let pb = super::progress(plain_runs as u64, "plain loop");
    let plain_loop_ms = median_ms(plain_runs, || {
        std::hint::black_box(fields::exact_field_by_plain_loop(&scenes[k % scenes.len()]));
        k += 1;
        pb.inc(1);
    });
    pb.finish_and_clear();
    let sizes: Vec<SizeBench> = a.sizes.iter().map(|&s| bench_size(a, s)).collect();
    let ablation: Vec<AblationRow> = if a.ablation { a.sizes.iter().flat_map(|&s| bench_ablation(a, s)).collect() } else { Vec::new() };
    let field = fields::exact_field(&scenes[0]);
    let mut sampler = Sampler::new(&scenes[0], 10_000, SamplerParams::robust(heatplan::params::OnCollision::Reject), 1)?;
    let sampler_step_10k_ms = median_ms(a.runs, || sampler.step(&field, &scenes[0].map));
    let learned = bench_learned(a.runs, &scenes[0], &a.weights)?;
    let rrt_plan_ms = bench_rrt(a.runs, &scenes)?;
    let rep = BenchReport {
        solver_ms,
        plain_loop_ms,
        solver_ratio: plain_loop_ms / solver_ms,
        sizes,
        ablation,
        sampler_step_10k_ms,
        learned,
        rrt_plan_ms,
    };
    if a.json {
        println!("{}", serde_json::to_string(&rep).map_err(|e| e.to_string())?);
        return Ok(());
    }
    println!("heat solver, 10 levels + score fields   {:>9.3} ms (median of {})", rep.solver_ms, a.runs);
    println!("plain scalar explicit loop, same work   {:>9.3} ms (median of {plain_runs})", rep.plain_loop_ms);
    println!("ratio                                   {:>9.1} x", rep.solver_ratio);
    println!();
    println!("exact field (10 levels + score) on the benchmark maps (rich 64 x 64 maps tiled up):");
    println!(
        "   side   sweeps (+ coarse)  plain steps   median ms      min ms  workers  1 worker ms   plain loop ms    ratio  exact-neumann ms"
    );
    for s in &rep.sizes {
        let one = s.one_worker_ms.map_or("-".to_string(), |v| format!("{v:.3}"));
        let plain = s.plain_loop_ms.map_or("-".to_string(), |v| format!("{v:.1}"));
        let ratio = s.ratio.map_or("-".to_string(), |v| format!("{v:.1} x"));
        let sweeps = match s.sweeps {
            (f, 0) => format!("{f}"),
            (f, c) => format!("{f} + {c}"),
        };
        println!(
            "{:>7} {:>19} {:>12} {:>11.3} {:>11.3} {:>8} {:>12} {:>15} {:>8} {:>17.3}",
            s.side, sweeps, s.plain_steps, s.exact_ms, s.exact_min_ms, s.workers, one, plain, ratio, s.neumann_ms
        );
    }
    if !rep.ablation.is_empty() {
        println!();
        println!("ablation: the exact field with one idea switched off (medians, interleaved with the default):");
        for r in &rep.ablation {
            println!("{:>7}  {:<38} {:>11.3} ms  {:>6.2} x the default", r.side, r.variant, r.ms, r.vs_default);
        }
    }
    println!();
    println!("sampler, one iteration of 10k particles {:>9.3} ms", rep.sampler_step_10k_ms);
    for l in &rep.learned {
        let stages = if l.far_head { ", far-field head" } else { "" };
        let what = match l.network.as_str() {
            "shipped" => String::new(),
            w => format!(" ({w}, {} parameters{stages})", l.params),
        };
        println!("learned fields, one map, 1 thread       {:>9.3} ms{what}", l.one_thread_ms);
        println!("learned fields, one map, all cores      {:>9.3} ms{what}", l.all_cores_ms);
    }
    println!("RRT* plan, 1500 samples, blocked line   {:>9.3} ms", rep.rrt_plan_ms);
    Ok(())
}
