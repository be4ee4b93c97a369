//! Criterion benchmark of the heat solver: all ten levels plus score fields for one 64 x 64
//! map, the fast Chebyshev solver against the plain explicit loop.

use criterion::{criterion_group, criterion_main, Criterion};
use heatplan::eval::{episode, Suite};
use heatplan::heat;

fn solver(c: &mut Criterion) {
    let scene = episode(Suite::Rich, 99, 0).scene;
    let mut g = c.benchmark_group("heat solver, 10 levels + score");
    g.bench_function("chebyshev", |b| b.iter(|| heat::exact_field(std::hint::black_box(&scene))));
    g.sample_size(10);
    g.bench_function("plain explicit loop", |b| b.iter(|| heat::reference::exact_field(std::hint::black_box(&scene))));
    g.finish();
}

criterion_group!(benches, solver);
criterion_main!(benches);
