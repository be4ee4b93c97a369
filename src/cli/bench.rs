//! `heatplan bench`: in-process timings of each stage (medians over repeated runs), with the
//! plain scalar explicit loop measured in the same run for the solver ratio.

use std::time::Instant;

use heatplan::eval::episode;
use heatplan::eval::Suite;
use heatplan::heat;
use heatplan::params::SamplerParams;
use heatplan::sampler::Sampler;
use serde::Serialize;

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Runs of each fast stage (the plain loop runs a fifth as often, at least 3 times).
    #[arg(long, default_value_t = 30)]
    pub runs: usize,
    /// Print one JSON object to stdout.
    #[arg(long)]
    pub json: bool,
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

#[derive(Serialize)]
struct BenchReport {
    /// All ten levels plus score fields, fast solver.
    solver_ms: f64,
    /// The same by the plain scalar explicit loop.
    plain_loop_ms: f64,
    /// plain_loop_ms / solver_ms.
    solver_ratio: f64,
    /// One sampler iteration of 10 000 particles on the exact field.
    sampler_step_10k_ms: f64,
    /// Learned fields (all ten levels) for one map, one thread and all cores.
    learned: Option<LearnedBench>,
    /// One RRT* plan (Gaussian + RRT* baseline, default parameters) between points whose
    /// straight segment is blocked, so that the tree grows.
    rrt_plan_ms: f64,
}

#[derive(Serialize)]
struct LearnedBench {
    one_thread_ms: f64,
    all_cores_ms: f64,
    threads: usize,
}

/// Time the learned fields of one map (one forward pass, all ten levels), in a one-thread rayon
/// pool and in the global pool. None when no pretrained weights are shipped.
fn bench_learned(runs: usize, scene: &heatplan::map::Scene) -> Option<LearnedBench> {
    let model = heatplan::model::LearnedField::pretrained().ok()?;
    let img = heatplan::render::render(scene, 1);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().ok()?;
    let one_thread_ms = one.install(|| median_ms(runs, || drop(std::hint::black_box(model.fields(&img)))));
    let all_cores_ms = median_ms(runs, || drop(std::hint::black_box(model.fields(&img))));
    Some(LearnedBench { one_thread_ms, all_cores_ms, threads: rayon::current_num_threads() })
}

/// Median time of one RRT* plan between free points of the maps whose straight segment
/// crosses an obstacle (so that the tree grows).
fn bench_rrt(runs: usize, scenes: &[heatplan::map::Scene]) -> Result<f64, String> {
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
    let params = heatplan::baselines::rrt::RrtParams::default();
    let mut k = 0;
    Ok(median_ms(runs, || {
        let (scene, a, b) = pairs[k % pairs.len()];
        let _ = std::hint::black_box(heatplan::baselines::rrt::plan(&scene.map, a, b, &params, &mut rng));
        k += 1;
    }))
}

pub fn run(a: &BenchArgs) -> Result<(), String> {
    if !(1..=10_000).contains(&a.runs) {
        return Err(format!("--runs: must be in 1..=10000, got {}", a.runs));
    }
    let scenes: Vec<_> = (0..4).map(|e| episode(Suite::Rich, 99, e).scene).collect();
    let mut k = 0;
    let solver_ms = median_ms(a.runs, || {
        std::hint::black_box(heat::exact_field(&scenes[k % scenes.len()]));
        k += 1;
    });
    let plain_runs = (a.runs / 5).max(3);
    let pb = super::progress(plain_runs as u64, "plain loop");
    let plain_loop_ms = median_ms(plain_runs, || {
        std::hint::black_box(heat::reference::exact_field(&scenes[k % scenes.len()]));
        k += 1;
        pb.inc(1);
    });
    pb.finish_and_clear();
    let field = heat::exact_field(&scenes[0]);
    let mut sampler = Sampler::new(&scenes[0], 10_000, SamplerParams::robust(heatplan::params::OnCollision::Reject), 1)?;
    let sampler_step_10k_ms = median_ms(a.runs, || sampler.step(&field, &scenes[0].map));
    let learned = bench_learned(a.runs, &scenes[0]);
    let rrt_plan_ms = bench_rrt(a.runs, &scenes)?;
    let rep = BenchReport { solver_ms, plain_loop_ms, solver_ratio: plain_loop_ms / solver_ms, sampler_step_10k_ms, learned, rrt_plan_ms };
    if a.json {
        println!("{}", serde_json::to_string(&rep).map_err(|e| e.to_string())?);
    } else {
        println!("heat solver, 10 levels + score fields   {:>9.3} ms (median of {})", rep.solver_ms, a.runs);
        println!("plain scalar explicit loop, same work   {:>9.3} ms (median of {plain_runs})", rep.plain_loop_ms);
        println!("ratio                                   {:>9.1} x", rep.solver_ratio);
        println!("sampler, one iteration of 10k particles {:>9.3} ms", rep.sampler_step_10k_ms);
        if let Some(l) = &rep.learned {
            println!("learned fields, one map, 1 thread       {:>9.3} ms", l.one_thread_ms);
            println!("learned fields, one map, all cores      {:>9.3} ms", l.all_cores_ms);
        }
        println!("RRT* plan, 1500 samples, blocked line   {:>9.3} ms", rep.rrt_plan_ms);
    }
    Ok(())
}
