//! The maps of the solver's benchmarks and size tests: rich 64 x 64 maps tiled up to any size.

use crate::method::map::{Grid, Map, Scene};

/// The benchmark's map of `side` x `side` cells: [`tiled_scene`] with seed 1000.
pub fn bench_scene(side: usize) -> Scene {
    tiled_scene(side, side, 1000)
}

/// A `width` x `height` map (16..=512 a side) of rich 64 x 64 maps (`generate::rich_episode`,
/// seeds `seed`, `seed + 1`, ... one per tile) tiled up at their own resolution and cut to size,
/// so a larger map has more walls, not thicker ones. The goals are those of the central tile
/// that fall inside the map (heat has to travel around the walls of every other tile), else
/// those of the first tile, else the first free cell. Deterministic.
pub fn tiled_scene(width: usize, height: usize, seed: u64) -> Scene {
    use crate::params::SIZE;
    let grid = Grid::new(width, height).expect("sides in 16..=512");
    let (tx_n, ty_n) = (width.div_ceil(SIZE), height.div_ceil(SIZE));
    let centre = ((width / 2) / SIZE, (height / 2) / SIZE);
    let mut obstacle = vec![false; grid.cells()];
    let (mut goals, mut first) = (Vec::new(), Vec::new());
    let inside = |g: &[f32; 2]| g[0] < width as f32 && g[1] < height as f32;
    for ty in 0..ty_n {
        for tx in 0..tx_n {
            let tile = crate::learned::generate::rich_episode(seed + (ty * tx_n + tx) as u64);
            let (ox, oy) = (tx * SIZE, ty * SIZE);
            for y in 0..SIZE.min(height - oy) {
                for x in 0..SIZE.min(width - ox) {
                    obstacle[grid.idx(ox + x, oy + y)] = tile.map.obstacles()[y * SIZE + x];
                }
            }
            let shifted: Vec<[f32; 2]> = tile.goals.iter().map(|g| [g[0] + ox as f32, g[1] + oy as f32]).filter(inside).collect();
            if (tx, ty) == centre {
                goals = shifted;
            } else if (tx, ty) == (0, 0) {
                first = shifted;
            }
        }
    }
    let map = Map::with_grid(grid, obstacle, crate::params::DILATION).expect("a valid mask");
    if goals.is_empty() {
        goals = first;
    }
    if goals.is_empty() {
        if let Some(c) = map.insulators().iter().position(|&i| !i) {
            goals.push(grid.centre(c));
        }
    }
    Scene::new(map, goals)
}
