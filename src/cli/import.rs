//! `heatplan import`: a real map file (ROS map_server YAML + image, Moving AI `.map`, PNG, JPEG,
//! PGM) to a version-2 scenario file, through the library's [`heatplan::io::import::import_path`],
//! the same path as the page's dropped files. Prints what it did (text from the files with its
//! control characters escaped); writes nothing on error, and never over one of its inputs.

use std::path::Path;

use heatplan::files;
use heatplan::io::import::{self, Format, Pool, ScenarioOptions, Target, Unknown};
use heatplan::io::scenario::escape_controls;

#[derive(clap::Args)]
pub struct ImportArgs {
    /// The map file: a ROS map YAML (its image next to it), a Moving AI .map, or a picture.
    pub file: String,
    /// The scenario file to write.
    #[arg(long, short)]
    pub out: String,
    /// The file's kind: auto (told by the content, then the extension), ros, movingai or image.
    #[arg(long, default_value = "auto")]
    pub format: Format,
    /// Output size: N (the longer side N cells, the aspect kept) or WxH cells; 16..=512 a side
    /// (default: the source's size if it fits, else the longer side 256).
    #[arg(long, value_name = "N|WxH", value_parser = parse_size, conflicts_with = "cell_m")]
    pub size: Option<Target>,
    /// Output cells of M metres (maps whose file gives a cell size: ROS maps).
    #[arg(long, value_name = "M")]
    pub cell_m: Option<f32>,
    /// Keep the part X,Y,W,H of the source (px, before resampling).
    #[arg(long, value_name = "X,Y,W,H", value_parser = parse_crop)]
    pub crop: Option<[usize; 4]>,
    /// How an output cell is decided from the pixels under it: any (an obstacle if any is; thin
    /// walls survive), majority or nearest.
    #[arg(long, default_value = "any")]
    pub pool: Pool,
    /// ROS maps: what unknown pixels become, obstacle (default) or free.
    #[arg(long)]
    pub unknown: Option<Unknown>,
    /// Plain images: obstacle below this luminance, 0..=1 (default 0.5).
    #[arg(long, value_name = "T")]
    pub threshold: Option<f32>,
    /// Plain images: dark is free, light is an obstacle.
    #[arg(long)]
    pub negate: bool,
    /// Robot radius in output cells (default 1, the paper's; at most 8).
    #[arg(long, value_name = "R", default_value_t = 1)]
    pub radius: usize,
    /// A goal X,Y in output cells (repeatable; default: one near the centre of the largest free
    /// area, chosen with the seed).
    #[arg(long = "goal", value_name = "X,Y", value_parser = parse_point, allow_negative_numbers = true)]
    pub goals: Vec<[f32; 2]>,
    /// Particles of the scenario (default 100).
    #[arg(long, value_name = "N", default_value_t = heatplan::io::scenario::DEFAULT_PARTICLES)]
    pub particles: usize,
    /// The scenario's seed; it also picks the automatic goal and the starts (default 0).
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// The scenario's name (default: the file's base name).
    #[arg(long)]
    pub name: Option<String>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `N` or `WxH`.
fn parse_size(s: &str) -> Result<Target, String> {
    let num = |t: &str| t.trim().parse::<usize>().map_err(|_| format!("expected N or WxH (whole numbers of cells), got \"{s}\""));
    match s.split_once(['x', 'X']) {
        Some((w, h)) => Ok(Target::Cells(num(w)?, num(h)?)),
        None => Ok(Target::Longest(num(s)?)),
    }
}

/// `X,Y,W,H`.
fn parse_crop(s: &str) -> Result<[usize; 4], String> {
    let v: Vec<usize> = s
        .split(',')
        .map(|t| t.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected X,Y,W,H (four whole numbers of px), got \"{s}\""))?;
    <[usize; 4]>::try_from(v).map_err(|v| format!("expected X,Y,W,H (four numbers), got {}", v.len()))
}

/// `X,Y`.
fn parse_point(s: &str) -> Result<[f32; 2], String> {
    let bad = || format!("expected X,Y (two numbers, output cells), got \"{s}\"");
    let (x, y) = s.split_once(',').ok_or_else(bad)?;
    let (x, y) = (x.trim().parse::<f32>().map_err(|_| bad())?, y.trim().parse::<f32>().map_err(|_| bad())?);
    if !(x.is_finite() && y.is_finite()) {
        return Err(bad());
    }
    Ok([x, y])
}

pub fn run(a: &ImportArgs) -> Result<(), String> {
    let size = match (a.size, a.cell_m) {
        (Some(t), _) => Some(t),
        (None, Some(m)) => Some(Target::CellM(m)),
        (None, None) => None,
    };
    let opts = ScenarioOptions {
        name: a.name.clone(),
        format: a.format,
        unknown: a.unknown,
        threshold: a.threshold,
        negate: a.negate.then_some(true),
        crop: a.crop,
        size,
        pool: a.pool,
        radius: a.radius,
        goals: a.goals.clone(),
        particles: a.particles,
        seed: a.seed,
    };
    let (file, out) = (Path::new(&a.file), Path::new(&a.out));
    files::check_output(out, &[file]).map_err(|e| escape_controls(&e))?;
    let (scenario, report) = import::import_path(file, &opts).map_err(|e| escape_controls(&e.to_string()))?;
    // A ROS map's image is an input too; the scenario is written over neither.
    let inputs: Vec<&Path> = std::iter::once(file).chain(report.image.as_deref().map(Path::new)).collect();
    files::check_output(out, &inputs).map_err(|e| escape_controls(&e))?;
    files::write_atomic(out, scenario.to_json().as_bytes()).map_err(|e| escape_controls(&e))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?);
    } else {
        print!("{report}");
        println!("wrote         {}", escape_controls(&a.out));
    }
    Ok(())
}
