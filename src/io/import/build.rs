//! An imported grid to a version-2 scenario: the output map, its free-space components, the
//! automatic goal, the starts and the warnings.

use std::path::Path;

use rand::{Rng, SeedableRng};

use super::read::main_file;
use super::{
    base_name, compare_resampled, crop, default_target, load_path, option, read_map, resample, target_size, Format, GoalReport,
    ImportError, Imported, Occupancy, Report, ScenarioOptions, IMPORT_STARTS, OPENED_WARNING,
};
use crate::io::scenario::{mask_png, MaskSpec, Scenario, SizeSpec, StartsSpec, MAX_SCENARIO_BYTES, VERSION};
use crate::method::map::{Grid, Map, Scene};
use crate::method::sampler::within_bound;
use crate::params::{SamplerParams, CLEARANCE_PX, MAX_GOALS, MAX_PARTICLES, MAX_RADIUS};

/// Build a version-2 scenario from an imported grid: crop, resample to the output size with
/// the pooling rule, the robot radius, goals, starts.
///
/// - The starts are in the free-space component (under the radius) with the most cells among
///   those that have a point at least [`crate::params::CLEARANCE_PX`] (3) px from every
///   obstacle cell the robot may not enter: up to [`IMPORT_STARTS`] cell centres with that
///   clearance, drawn without replacement with the seed. If no component has such a point (a
///   map of corridors narrower than 6 px), the largest component's points of greatest
///   clearance are used instead, with a warning.
/// - No goal given: one goal is chosen in that component, at a cell centre with the same
///   clearance near its geodesic centre (where the longest shortest route to the goal is
///   shortest, so that no start is needlessly far away). The centre is estimated with two
///   sweeps of [`crate::method::geodesic::shortest_paths`]: b the cell farthest from some
///   cell, c the cell farthest from b; the eccentricity of x is taken as max(d(x, b), d(x, c)),
///   and the goal is drawn with the seed among the clear cells whose eccentricity is within
///   1 px + 5% of d(b, c) of the least one. So every particle can reach it.
/// - Goals given (output cells): used as they are; the report says which ones the starts can
///   reach (a goal sealed off from the largest free component is not reachable).
pub fn to_scenario(occ: &Occupancy, opts: &ScenarioOptions) -> Result<(Scenario, Report), ImportError> {
    check_options(occ, opts)?;
    let out = OutputMap::new(occ, opts)?;
    let free = FreeSpace::new(&out.map, &out.at)?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(crate::seed::mix_seed(opts.seed, 0x1_3907));
    let automatic = opts.goals.is_empty();
    let goals = if automatic {
        vec![out.grid.centre(central_cell(&out.map, free.best as u32, &free.candidates, &mut rng))]
    } else {
        opts.goals.clone()
    };
    let picks = draw_starts(&free.candidates, &mut rng);
    let scenario = scenario_of(&out, opts, goals, &picks);
    let (scene, _) =
        scenario.to_scene().map_err(|e| ImportError::Map { message: format!("{} the scenario built does not validate: {e}", out.at) })?;
    let mut warnings = free.warnings(&out, opts);
    warnings.extend(scene_warnings(&scene, &out, &free, opts, picks.len()));
    let bytes = scenario.to_json().len();
    if bytes > MAX_SCENARIO_BYTES {
        return Err(ImportError::Map {
            message: format!(
                "{} the scenario would have {bytes} bytes, more than a scenario file may ({MAX_SCENARIO_BYTES}); use a smaller --size",
                out.at
            ),
        });
    }
    let report = report_of(occ, opts, &out, &free, &scenario, &picks, warnings);
    Ok((scenario, report))
}

/// Refuse a radius, particle count or goal count past the limits, and a grid whose mask does
/// not match its size.
fn check_options(occ: &Occupancy, opts: &ScenarioOptions) -> Result<(), ImportError> {
    if opts.radius > MAX_RADIUS {
        return Err(option("--radius", format!("must be at most {MAX_RADIUS} cells, got {}", opts.radius)));
    }
    if !(1..=MAX_PARTICLES).contains(&opts.particles) {
        return Err(option("--particles", format!("must be in 1..={MAX_PARTICLES}, got {}", opts.particles)));
    }
    if opts.goals.len() > MAX_GOALS {
        return Err(option("--goal", format!("at most {MAX_GOALS} goals, got {}", opts.goals.len())));
    }
    if !occ.is_consistent() {
        return Err(ImportError::Map {
            message: format!(
                "the mask has {} cells; a {} x {} map has {}",
                occ.obstacle.len(),
                occ.width,
                occ.height,
                occ.width * occ.height
            ),
        });
    }
    Ok(())
}

/// The scenario's map: the source cropped and resampled, with the robot's radius.
struct OutputMap {
    out: Occupancy,
    change: super::Resampled,
    grid: Grid,
    map: Map,
    /// "at W x H cells with radius R", the start of the messages about the map.
    at: String,
}

impl OutputMap {
    fn new(occ: &Occupancy, opts: &ScenarioOptions) -> Result<OutputMap, ImportError> {
        let cropped;
        let src = match opts.crop {
            Some([x, y, w, h]) => {
                cropped = crop(occ, x, y, w, h)?;
                &cropped
            }
            None => occ,
        };
        let (w, h) = target_size(src, opts.size.unwrap_or_else(|| default_target(src)))?;
        let out = resample(src, w, h, opts.pool);
        let change = compare_resampled(src, &out);
        let grid = Grid::new(w, h).map_err(|m| option("--size", m))?;
        for g in &opts.goals {
            if !(g[0].is_finite() && g[1].is_finite()) || grid.cell_of(*g).is_none() {
                return Err(option(
                    "--goal",
                    format!("{},{} is outside the map, which is {grid} cells (goals are in output cells)", g[0], g[1]),
                ));
            }
        }
        let map = Map::with_grid(grid, out.obstacle.clone(), opts.radius).map_err(|m| option("--radius", m))?;
        let at = format!("at {grid} cells with radius {}", opts.radius);
        Ok(OutputMap { out, change, grid, map, at })
    }
}

/// What the output map's advice ends with when its free space is too small or too narrow.
const HINT: &str = "import at a larger --size or with a smaller --radius";

/// The free-space components of the output map and where the starts may go.
struct FreeSpace {
    /// Number of components (labels 1..=n).
    n: usize,
    /// Cells of each component, by label (0: obstacles and insulators).
    sizes: Vec<usize>,
    /// Clearance of each cell centre of free space inside the sampler's bound (-1 elsewhere).
    clearance: Vec<f32>,
    largest: usize,
    /// The component of the starts: the largest with a point [`CLEARANCE_PX`] from the walls.
    best: usize,
    /// The clearance the starts keep ([`CLEARANCE_PX`], or less on a narrow map).
    need: f32,
    /// The cells of `best` with clearance `need`.
    candidates: Vec<usize>,
}

impl FreeSpace {
    fn new(map: &Map, at: &str) -> Result<FreeSpace, ImportError> {
        let n = map.n_components() as usize;
        if n == 0 {
            return Err(ImportError::Map {
                message: format!(
                    "{at} the map has no free cell (the obstacles dilated by the radius and the 2-cell frame cover it); {HINT}"
                ),
            });
        }
        let (grid, comp) = (map.grid(), map.components());
        let mut sizes = vec![0usize; n + 1];
        for &c in comp {
            sizes[c as usize] += 1;
        }
        let clearance = clearances(map);
        let mut clear = vec![0usize; n + 1];
        for c in 0..grid.cells() {
            if clearance[c] >= CLEARANCE_PX {
                clear[comp[c] as usize] += 1;
            }
        }
        let largest = (1..=n).max_by_key(|&k| (sizes[k], std::cmp::Reverse(k))).unwrap_or(1);
        let best = (1..=n).max_by_key(|&k| (clear[k] > 0, sizes[k], std::cmp::Reverse(k))).unwrap_or(1);
        let need = if clear[best] > 0 {
            CLEARANCE_PX
        } else {
            (0..grid.cells()).filter(|&c| comp[c] as usize == best).map(|c| clearance[c]).fold(-1.0f32, f32::max)
        };
        let candidates: Vec<usize> =
            (0..grid.cells()).filter(|&c| comp[c] as usize == best && clearance[c] >= need && need > 0.0).collect();
        if candidates.is_empty() {
            return Err(ImportError::Map {
                message: format!("{at} the largest free component has no cell inside the sampler's bound; {HINT}"),
            });
        }
        Ok(FreeSpace { n, sizes, clearance, largest, best, need, candidates })
    }

    /// Warnings about narrow passages, a start component that is not the largest, and free
    /// space that falls apart or walls the resampling erased.
    fn warnings(&self, out: &OutputMap, opts: &ScenarioOptions) -> Vec<String> {
        let (at, need, sizes, best) = (&out.at, self.need, &self.sizes, self.best);
        let mut warnings = Vec::new();
        if need < CLEARANCE_PX {
            warnings.push(format!(
                "{at} no free point is {CLEARANCE_PX} px from the obstacles (every passage is narrower than {} px); the starts{} keep {need:.1} px; {HINT}; mazes this narrow plan better with the exact-neumann field and the drift clipped per axis",
                2.0 * CLEARANCE_PX,
                if opts.goals.is_empty() { " and the goal" } else { "" }
            ));
        }
        if best != self.largest {
            warnings.push(format!(
                "the largest free component ({} cells) has no point {CLEARANCE_PX} px from the obstacles; the starts are in one of {} cells",
                sizes[self.largest], sizes[best]
            ));
        }
        warnings
    }
}

/// Clearance of each cell centre of free space inside the sampler's bound (-1 elsewhere).
fn clearances(map: &Map) -> Vec<f32> {
    let (grid, comp) = (map.grid(), map.components());
    let bound = SamplerParams::default().bound;
    (0..grid.cells())
        .map(|c| {
            let p = grid.centre(c);
            if comp[c] == 0 || !within_bound(grid, p, bound) {
                -1.0
            } else {
                map.obstacle_distance(p, CLEARANCE_PX)
            }
        })
        .collect()
}

/// Up to [`IMPORT_STARTS`] of the candidate cells, drawn without replacement, in cell order.
fn draw_starts(candidates: &[usize], rng: &mut impl Rng) -> Vec<usize> {
    let mut picks = candidates.to_vec();
    let k = picks.len().min(IMPORT_STARTS);
    for i in 0..k {
        let j = rng.random_range(i..picks.len());
        picks.swap(i, j);
    }
    picks.truncate(k);
    picks.sort_unstable();
    picks
}

/// The version-2 scenario of the output map with its goals and the start cells `picks`.
fn scenario_of(out: &OutputMap, opts: &ScenarioOptions, goals: Vec<[f32; 2]>, picks: &[usize]) -> Scenario {
    let grid = out.grid;
    Scenario {
        version: Some(VERSION),
        name: opts.name.clone().unwrap_or_else(|| "imported".to_string()),
        size: SizeSpec::Dims([grid.width, grid.height]),
        radius: Some(opts.radius),
        obstacles: Vec::new(),
        mask: Some(MaskSpec::Png(mask_png(grid, out.map.obstacles()))),
        goals,
        starts: Some(StartsSpec::Points(picks.iter().map(|&c| grid.centre(c)).collect())),
        particles: Some(opts.particles),
        seed: Some(opts.seed),
    }
}

/// The scenario's warnings about its goals and long routes, and one line with counts for the
/// starts that reach no goal or are close to walls (in place of the scenario's lines per start
/// point), the free space falling apart and erased walls.
fn scene_warnings(scene: &Scene, out: &OutputMap, free: &FreeSpace, opts: &ScenarioOptions, k: usize) -> Vec<String> {
    let mut warnings = crate::io::scenario::goal_warnings(scene);
    warnings.extend(long_route_warning(scene));
    let problems = crate::io::scenario::start_point_problems(scene);
    let (near_walls, stranded) = (problems.near_walls.len(), problems.stranded.len());
    let best = free.sizes[free.best];
    if near_walls > 0 {
        warnings.push(format!("starts: {near_walls} of the {k} starts are closer than {CLEARANCE_PX} px to an obstacle"));
    }
    if stranded > 0 {
        warnings.push(format!(
            "starts: {stranded} of the {k} starts (in the component of {best} cells) cannot reach any goal: their particles will be stranded"
        ));
    }
    let cells = out.map.free_cells();
    if 4 * best < cells {
        warnings.push(format!(
            "the free space falls apart: the starts' component has {best} of the {cells} free cells ({:.1}%), in {} components; \
             the resampling ({:.1}% of the free space closed) or the radius closed the passages between them; \
             import at a larger --size, with a smaller --radius or with --pool nearest (which can erase thin walls: the report's opened line says how many)",
            100.0 * best as f64 / cells as f64,
            free.n,
            100.0 * out.change.fraction
        ));
    }
    if out.change.opened_fraction > OPENED_WARNING {
        warnings.push(format!(
            "the resampling (pool {}) erased {:.1}% of the source's obstacle pixels: walls thinner than a cell vanish and can \
             open passages the map does not have; --pool any keeps every wall",
            opts.pool.name(),
            100.0 * out.change.opened_fraction
        ));
    }
    warnings
}

/// The report of an import from a grid (the file fields are filled in by [`finish`]).
fn report_of(
    occ: &Occupancy,
    opts: &ScenarioOptions,
    out: &OutputMap,
    free: &FreeSpace,
    scenario: &Scenario,
    picks: &[usize],
    warnings: Vec<String>,
) -> Report {
    let (grid, map) = (out.grid, &out.map);
    let automatic = opts.goals.is_empty();
    let goals = scenario
        .goals
        .iter()
        .map(|&g| {
            let component = map.goal_component(g);
            GoalReport { at: g, automatic, component, reachable: component == Some(free.best as u32) }
        })
        .collect();
    let clearance = picks
        .iter()
        .copied()
        .chain(automatic.then(|| grid.cell_of(scenario.goals[0]).map(|(x, y)| grid.idx(x, y))).flatten())
        .map(|c| free.clearance[c])
        .fold(CLEARANCE_PX, f32::min);
    Report {
        name: scenario.name.clone(),
        file: None,
        format: None,
        image: None,
        source_size: [occ.width, occ.height],
        crop: opts.crop,
        output_size: [grid.width, grid.height],
        pool: opts.pool.name(),
        source_cell_m: occ.cell_m,
        cell_m: out.out.cell_m,
        obstacle_fraction: out.out.obstacle_fraction(),
        free_closed: out.change.fraction,
        obstacles_opened: out.change.opened_fraction,
        unknown_pixels: None,
        radius: opts.radius,
        components: free.n as u32,
        largest_component: free.sizes[free.largest],
        start_component: free.best as u32,
        start_component_cells: free.sizes[free.best],
        goals,
        starts: picks.len(),
        clearance,
        particles: opts.particles,
        seed: opts.seed.to_string(),
        warnings,
    }
}

/// Routes longer than this many times what one level's iterations carry at the robust recipe's
/// drift clip get a warning ([`long_route_warning`]).
pub const LONG_ROUTE_LEVELS: f32 = 2.0;

/// A warning when the longest route from a start point to its nearest goal (geodesic, px) is
/// more than [`LONG_ROUTE_LEVELS`] times the distance that one level's iterations can carry a
/// particle at the robust recipe's 1 px drift clip (`docs/method.md` §7, "Iterations": the 4 px
/// maze at 512, 3.5 times, planned 81% with the default iterations and 98-99% with four times
/// as many).
pub fn long_route_warning(scene: &crate::method::map::Scene) -> Option<String> {
    let crate::method::map::Starts::Points(points) = &scene.starts else { return None };
    let (map, grid) = (&scene.map, scene.map.grid());
    let d = crate::method::geodesic::distance(map, &scene.goals);
    let longest =
        points.iter().filter_map(|&p| grid.cell_of(p).map(|(x, y)| d[grid.idx(x, y)])).filter(|v| v.is_finite()).fold(0.0f32, f32::max);
    let paper = crate::params::SamplerParams::default();
    let iters = paper.for_scale(map.scale()).iters_per_level;
    let clip = crate::params::SamplerParams::robust(crate::params::OnCollision::Reject).drift_clip_px.unwrap_or(1.0);
    let carried = iters as f32 * clip;
    let ratio = longest / carried;
    (ratio > LONG_ROUTE_LEVELS).then(|| {
        format!(
            "routes from the starts to the goal are up to {longest:.0} px, {ratio:.1} times the {carried:.0} px that one level's {iters} iterations \
             carry a particle at the {clip} px drift clip; long routes may plan better with more iterations (--iters-per-level {})",
            paper.iters_per_level * ratio.ceil() as usize
        )
    })
}

/// A clear cell near the geodesic centre of component `label` (see [`to_scenario`]).
fn central_cell(map: &crate::method::map::Map, label: u32, candidates: &[usize], rng: &mut impl rand::Rng) -> usize {
    use crate::method::geodesic::shortest_paths;
    let (grid, comp) = (map.grid(), map.components());
    let farthest = |d: &[f32]| {
        (0..grid.cells())
            .filter(|&c| comp[c] == label && d[c].is_finite())
            .max_by(|&a, &b| d[a].total_cmp(&d[b]).then(b.cmp(&a)))
            .unwrap_or(candidates[0])
    };
    let d0 = shortest_paths(map, grid.centre(candidates[0]));
    let b = farthest(&d0);
    let db = shortest_paths(map, grid.centre(b));
    let c = farthest(&db);
    let dc = shortest_paths(map, grid.centre(c));
    let ecc = |x: usize| db[x].max(dc[x]);
    let least = candidates.iter().map(|&x| ecc(x)).fold(f32::INFINITY, f32::min);
    let slack = 1.0 + 0.05 * db[c];
    let near: Vec<usize> = candidates.iter().copied().filter(|&x| ecc(x) <= least + slack).collect();
    near[rng.random_range(0..near.len())]
}

/// The base name of a file without its extension (`maps/den101d.map` is `den101d`).
fn stem(file: &str) -> String {
    let base = base_name(file);
    match base.rsplit_once('.') {
        Some((s, _)) if !s.is_empty() => s.to_string(),
        _ => base.to_string(),
    }
}

/// The last steps of an import from a file: the options checked against the format, the
/// scenario, the report's file fields.
fn finish(file: &str, imported: Imported, opts: &ScenarioOptions, mut notes: Vec<String>) -> Result<(Scenario, Report), ImportError> {
    notes.extend(opts.check_for(file, imported.format)?);
    let named = ScenarioOptions { name: Some(opts.name.clone().unwrap_or_else(|| stem(file))), ..opts.clone() };
    let (scenario, mut report) = to_scenario(&imported.occupancy, &named).map_err(|e| match e {
        ImportError::Map { message } => ImportError::File { file: file.to_string(), message },
        e => e,
    })?;
    report.file = Some(file.to_string());
    report.format = Some(imported.format.name());
    report.image = imported.image;
    report.unknown_pixels = (imported.format == Format::Ros).then_some(imported.unknown);
    notes.append(&mut report.warnings);
    report.warnings = notes;
    Ok((scenario, report))
}

/// Import a map from the bytes of its files (the page's dropped files: one map file, or a ROS
/// YAML and its image, looked up by base name; [`read_map`]) and build its scenario
/// ([`to_scenario`]). Files that are not used are named in a warning.
pub fn import_files<N: AsRef<str>, B: AsRef<[u8]>>(files: &[(N, B)], opts: &ScenarioOptions) -> Result<(Scenario, Report), ImportError> {
    let (main, format) = main_file(files, opts.format)?;
    let file = files[main].0.as_ref();
    opts.check_for(file, format)?;
    let imported = read_map(files, &opts.import_options())?;
    let notes = files
        .iter()
        .enumerate()
        .filter(|(i, (n, _))| *i != main && imported.image.as_deref() != Some(n.as_ref()))
        .map(|(_, (n, _))| format!("{}: not used (the map is {file})", n.as_ref()))
        .collect();
    finish(file, imported, opts, notes)
}

/// Import a map file from disk ([`load_path`]) and build its scenario ([`to_scenario`]): what
/// `heatplan import` does.
pub fn import_path(path: &Path, opts: &ScenarioOptions) -> Result<(Scenario, Report), ImportError> {
    let imported = load_path(path, &opts.import_options())?;
    finish(&path.display().to_string(), imported, opts, Vec::new())
}
