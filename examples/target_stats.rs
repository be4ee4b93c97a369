use heatplan::train::make_batch;
fn main() {
    let b = make_batch(123, 0, 16, 0.5);
    let cells = 4096;
    for l in 0..10 {
        let mut v: Vec<f32> = Vec::new();
        for i in 0..b.n {
            for ch in [2 * l, 2 * l + 1] {
                for c in 0..cells {
                    if b.mask[i * cells + c] > 0.5 {
                        v.push(b.target[(i * 20 + ch) * cells + c].abs());
                    }
                }
            }
        }
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let q = |p: f64| v[((v.len() - 1) as f64 * p) as usize];
        let ms: f64 = v.iter().map(|x| (*x as f64).powi(2)).sum::<f64>() / v.len() as f64;
        println!("level {l}: p50 {:.2} p90 {:.2} p99 {:.2} max {:.2} meansq {:.2}", q(0.5), q(0.9), q(0.99), q(1.0), ms);
    }
    let t = std::time::Instant::now();
    let _ = make_batch(123, 1, 8, 0.5);
    println!("batch of 8: {:?}", t.elapsed());
}
