//! Temporary: the spin-barrier pool against rayon's fork-join per block, interleaved.
use heatplan::heat::{self, SolverOptions, SPIN_POOL};
use std::sync::atomic::Ordering;
use std::time::Instant;

fn main() {
    let runs: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(15);
    for (side, threads) in [(128usize, 2usize), (256, 0), (512, 0)] {
        let scene = heat::bench_scene(side);
        let two = SolverOptions { threads, ..SolverOptions::default() };
        let one = SolverOptions { threads: 1, ..SolverOptions::default() };
        let workers = heat::workers(&two, scene.map.grid());
        let u0 = heat::source(&scene.map, &scene.goals);
        SPIN_POOL.store(true, Ordering::Relaxed);
        let a = heat::levels_with(&scene.map, &u0, &two);
        SPIN_POOL.store(false, Ordering::Relaxed);
        let b = heat::levels_with(&scene.map, &u0, &two);
        let c = heat::levels_with(&scene.map, &u0, &one);
        assert!(a == b && b == c, "{side}: levels differ");
        let mut t = [Vec::new(), Vec::new(), Vec::new()];
        for r in 0..runs {
            let order: [usize; 3] = if r % 2 == 0 { [0, 1, 2] } else { [2, 1, 0] };
            for v in order {
                SPIN_POOL.store(v == 0, Ordering::Relaxed);
                let o = if v == 2 { &one } else { &two };
                let s = Instant::now();
                std::hint::black_box(heatplan::fields::exact_field_with(&scene, o));
                t[v].push(s.elapsed().as_secs_f64() * 1e3);
            }
        }
        let med = |v: &mut Vec<f64>| {
            v.sort_by(|a, b| a.partial_cmp(b).unwrap());
            v[v.len() / 2]
        };
        let (spin, fj, single) = (med(&mut t[0]), med(&mut t[1]), med(&mut t[2]));
        println!(
            "{side}x{side} workers {workers}: spin pool {spin:.2} ms, rayon fork-join {fj:.2} ms, one worker {single:.2} ms; rayon/spin {:.3}, one/spin {:.3}, one/rayon {:.3}",
            fj / spin,
            single / spin,
            single / fj
        );
    }
}
