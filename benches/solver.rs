//! Criterion benchmark of the heat solver: all ten levels plus score fields, the fast Chebyshev
//! solver against the plain explicit loop on one 64 x 64 map, then the fast solver on the
//! benchmark maps of 64 to 512 cells a side (`heatplan::evaluation::bench_maps::bench_scene`, rich maps tiled up), with one
//! worker and with the machine's parallelism.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use heatplan::evaluation::eval::{episode, Suite};
use heatplan::method::heat::{self, SolverOptions};

fn solver(c: &mut Criterion) {
    let scene = episode(Suite::Rich, 99, 0).scene;
    let mut g = c.benchmark_group("heat solver, 10 levels + score");
    g.bench_function("chebyshev", |b| b.iter(|| heatplan::learned::fields::exact_field(std::hint::black_box(&scene))));
    g.sample_size(10);
    g.bench_function("plain explicit loop", |b| {
        b.iter(|| heatplan::learned::fields::exact_field_by_plain_loop(std::hint::black_box(&scene)))
    });
    g.finish();
}

fn sizes(c: &mut Criterion) {
    let mut g = c.benchmark_group("exact field by map side");
    g.sample_size(10);
    for side in [64usize, 128, 256, 512] {
        let scene = heatplan::evaluation::bench_maps::bench_scene(side);
        g.bench_with_input(BenchmarkId::new("one worker", side), &scene, |b, s| {
            b.iter(|| heatplan::learned::fields::exact_field(std::hint::black_box(s)))
        });
        let auto = SolverOptions { threads: 0, ..SolverOptions::default() };
        if heat::workers(&auto, scene.map.grid()) > 1 {
            g.bench_with_input(BenchmarkId::new("all workers", side), &scene, |b, s| {
                b.iter(|| heatplan::learned::fields::exact_field_with(std::hint::black_box(s), &auto))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, solver, sizes);
criterion_main!(benches);
