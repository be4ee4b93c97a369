//! `heatplan eval`: evaluate scenario files, or run the paper's protocol on random maps.

use heatplan::evaluation::eval::{episode, run_scene, summarise, Suite, Summary};
use heatplan::learned::fields::FieldKind;
use heatplan::method::metrics::RunMetrics;
use serde::Serialize;

use std::path::{Path, PathBuf};

use heatplan::method::map::Grid;
use heatplan::params::MAX_EPISODES;

use super::{check_count, check_output, check_run_size, load_scenario_with, progress, refuse_unused, whole, NetworkArgs, SamplerArgs};

#[derive(clap::Args)]
pub struct EvalArgs {
    /// Scenario files; without any, random episodes of the paper's protocol.
    pub scenarios: Vec<String>,
    /// Score field: exact (default), exact-neumann (the exact heat with the Neumann score, for
    /// corridors two free cells wide), learned, gaussian (analytic) or learned-gaussian (the
    /// baseline's U-net).
    #[arg(long)]
    pub field: Option<FieldKind>,
    #[command(flatten)]
    pub network: NetworkArgs,
    /// Random episodes per setting (default 100; at most 100000).
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub episodes: Option<usize>,
    /// Particles per episode (default 100; for files, the file's `particles`; at most 100000,
    /// and particles x iterations at most 10^8).
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub samples: Option<usize>,
    /// Base seed of the random episodes (default 2023, the benchmark seed; training never
    /// uses it).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u64>)]
    pub seed: Option<u64>,
    /// Settings to run: comma-separated from uni, multi, unreachable, rich and the map
    /// families maze, maze-loops, rooms, serpentine, spiral, corridor, strokes, clutter, sealed
    /// (default uni,multi,unreachable).
    #[arg(long, value_delimiter = ',')]
    pub settings: Option<Vec<Suite>>,
    /// Run every map family after --settings (the benchmark of the maps the paper never
    /// trained on).
    #[arg(long)]
    pub families: bool,
    /// Also write every random episode as a scenario file into this directory (to open in the
    /// page or plan with `heatplan plan`; each file is written whole or not at all).
    #[arg(long, value_name = "DIR")]
    pub export_episodes: Option<PathBuf>,
    /// With scenario files: the robot radius in cells, instead of each file's (0..=8; 1 is
    /// the paper's).
    #[arg(long, value_name = "R", allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub radius: Option<usize>,
    /// Print one JSON object to stdout.
    #[arg(long)]
    pub json: bool,
    /// The paper's Table 1: every method (BC, Gaussian, Gaussian + RRT*, heat kernel learned
    /// and exact) on the same episodes; writes OUT/results.md, OUT/img/fig4.{png,svg} and plan
    /// pictures. Uses --episodes, --samples, --seed, --settings (paper settings only),
    /// --on-collision and --json.
    #[arg(long)]
    pub table: bool,
    /// With --table: the methods (comma-separated; default all).
    #[arg(long, value_delimiter = ',')]
    pub methods: Vec<heatplan::evaluation::table::Method>,
    /// With --table: the report directory (default docs).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// With --table: read heat.bpk, gaussian.bpk and bc.bpk from this directory instead of
    /// the embedded weights.
    #[arg(long)]
    pub weights_dir: Option<PathBuf>,
    /// With --table: the episode drawn for the plan pictures (default 0).
    #[arg(long, value_name = "E", allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub picture_episode: Option<usize>,
    #[command(flatten)]
    pub sampler: SamplerArgs,
}

#[derive(Serialize)]
struct ScenarioReport {
    name: String,
    setting: String,
    success_rate: Option<f64>,
    collision_rate: f64,
    refused_moves: u64,
    stranded: usize,
    kl: f64,
    mode_shares: Vec<f64>,
}

#[derive(Serialize)]
struct SettingReport {
    setting: String,
    #[serde(flatten)]
    summary: Summary,
}

#[derive(Serialize)]
struct Report {
    field: String,
    /// The network of a learned field and the diagnostics applied to it.
    #[serde(skip_serializing_if = "Option::is_none")]
    network: Option<super::NetworkReport>,
    on_collision: String,
    params: heatplan::params::SamplerParams,
    samples: Option<usize>,
    scenarios: Vec<ScenarioReport>,
    settings: Vec<SettingReport>,
    summary: Summary,
}

fn report(name: String, setting: &str, m: &RunMetrics) -> ScenarioReport {
    ScenarioReport {
        name,
        setting: setting.to_string(),
        success_rate: m.success_rate,
        collision_rate: m.collision_rate,
        refused_moves: m.refused_moves,
        stranded: m.stranded,
        kl: m.kl,
        mode_shares: m.mode_shares.clone(),
    }
}

/// Default random episodes per setting.
const EPISODES: usize = 100;
/// Default base seed of the random episodes.
const SEED: u64 = 2023;

pub fn run(a: &EvalArgs) -> Result<(), String> {
    if let Some(n) = a.samples {
        check_count("--samples", n)?;
    }
    if a.table {
        return run_table(a);
    }
    let table_only = [
        ("--methods", !a.methods.is_empty()),
        ("--out", a.out.is_some()),
        ("--weights-dir", a.weights_dir.is_some()),
        ("--picture-episode", a.picture_episode.is_some()),
    ];
    refuse_unused("without --table", &table_only)?;
    let field_kind = a.field.unwrap_or(FieldKind::Exact);
    let source = a.network.source(field_kind)?;
    let params = a.sampler.params()?;
    let mut scenarios = Vec::new();
    let mut groups: Vec<(String, Vec<RunMetrics>)> = Vec::new();
    if !a.scenarios.is_empty() {
        let random_only = [
            ("--episodes", a.episodes.is_some()),
            ("--seed", a.seed.is_some()),
            ("--settings", a.settings.is_some()),
            ("--families", a.families),
            ("--export-episodes", a.export_episodes.is_some()),
        ];
        refuse_unused("with scenario files (each file has its own seed)", &random_only)?;
        let loaded: Vec<_> = a.scenarios.iter().map(|p| load_scenario_with(p, a.radius).map(|l| (p, l))).collect::<Result<_, _>>()?;
        for (path, (sc, scene)) in &loaded {
            check_run_size(path, "--samples", a.samples.unwrap_or(sc.particles()), &params, scene.map.grid())?;
        }
        let pb = progress(loaded.len() as u64, "scenarios");
        let mut runs = Vec::new();
        for (path, (sc, scene)) in &loaded {
            let field = source.fields(scene, sc.seed());
            let m = run_scene(scene, &field, a.samples.unwrap_or(sc.particles()), params, sc.seed()).map_err(|e| format!("{path}: {e}"))?;
            scenarios.push(report(sc.name.clone(), "file", &m));
            runs.push(m);
            pb.inc(1);
        }
        pb.finish_and_clear();
        groups.push(("file".into(), runs));
    } else {
        refuse_unused("without scenario files (the random episodes have the paper's radius)", &[("--radius", a.radius.is_some())])?;
        let episodes = episodes(a)?;
        let seed = a.seed.unwrap_or(SEED);
        let samples = a.samples.unwrap_or(100);
        let mut suites = settings(a);
        if a.families {
            let given = suites.clone();
            suites.extend(Suite::families().into_iter().filter(|s| !given.contains(s)));
        }
        check_run_size(&format!("--settings {}", names(&suites)), "--samples", samples, &params, Grid::PAPER)?;
        if let Some(dir) = &a.export_episodes {
            check_exports(dir, &suites, episodes)?;
        }
        for &suite in &suites {
            let pb = progress(episodes as u64, suite.name());
            let mut runs = Vec::new();
            for e in 0..episodes {
                let ep = episode(suite, seed, e);
                if let Some(dir) = &a.export_episodes {
                    let sc = heatplan::io::scenario::Scenario::from_scene(&ep.name, &ep.scene, samples, ep.seed);
                    heatplan::files::write_atomic(&export_path(dir, &ep.name), sc.to_json().as_bytes())?;
                }
                let field = source.fields(&ep.scene, ep.seed);
                let m = run_scene(&ep.scene, &field, samples, params, ep.seed).map_err(|e| format!("{}: {e}", ep.name))?;
                scenarios.push(report(ep.name, suite.name(), &m));
                runs.push(m);
                pb.inc(1);
            }
            pb.finish_and_clear();
            groups.push((suite.name().into(), runs));
        }
    }
    let all: Vec<RunMetrics> = groups.iter().flat_map(|(_, r)| r.iter().cloned()).collect();
    let rep = Report {
        field: field_kind.name().into(),
        network: source.network_report(a.network.weights.as_deref()),
        on_collision: params.on_collision.name().into(),
        params,
        samples: a.samples,
        scenarios,
        settings: groups.iter().map(|(s, r)| SettingReport { setting: s.clone(), summary: summarise(r) }).collect(),
        summary: summarise(&all),
    };
    if a.json {
        println!("{}", serde_json::to_string(&rep).map_err(|e| e.to_string())?);
        return Ok(());
    }
    let opt = |v: Option<f32>| v.map_or("none".to_string(), |c| c.to_string());
    println!(
        "field {}  on-collision {}  drift clip {}{}  wall push {}  wall margin {}  k2 {}",
        rep.field,
        rep.on_collision,
        opt(params.drift_clip_px),
        if params.drift_clip_per_axis { " per axis" } else { "" },
        opt(params.wall_push),
        opt(params.wall_margin_px),
        params.k2
    );
    if let Some(n) = &rep.network {
        println!("{}", n.describe());
    }
    println!(
        "{:<12} {:>8} {:>10} {:>10} {:>10} {:>9} {:>8} {:>8}",
        "setting", "episodes", "success%", "+-95%", "worst%", "collide%", "strand", "kl"
    );
    let pct = |x: Option<f64>| x.map_or("n/a".to_string(), |v| format!("{:.2}", 100.0 * v));
    for s in rep.settings.iter().map(|s| (&s.setting, &s.summary)).chain(std::iter::once((&"all".to_string(), &rep.summary))) {
        let (name, m) = s;
        println!(
            "{:<12} {:>8} {:>10} {:>10} {:>10} {:>9.2} {:>8} {:>8.3}",
            name,
            m.episodes,
            pct(m.success_rate),
            pct(m.success_ci95),
            pct(m.min_success_rate),
            100.0 * m.collision_rate,
            m.stranded,
            m.kl
        );
    }
    Ok(())
}

/// --episodes, checked (default 100).
fn episodes(a: &EvalArgs) -> Result<usize, String> {
    match a.episodes.unwrap_or(EPISODES) {
        n if (1..=MAX_EPISODES).contains(&n) => Ok(n),
        n => Err(format!("--episodes: must be in 1..={MAX_EPISODES} (params::MAX_EPISODES), got {n}")),
    }
}

/// The settings' names, comma-separated.
fn names(suites: &[Suite]) -> String {
    suites.iter().map(|s| s.name()).collect::<Vec<_>>().join(",")
}

/// The file of an exported episode.
fn export_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.json"))
}

/// The directory of `--export-episodes` (created) and every file the run will write into it,
/// checked before the run: an existing file there must be a regular file, not a link or a
/// device.
fn check_exports(dir: &Path, suites: &[Suite], episodes: usize) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("--export-episodes {}: {e}", dir.display()))?;
    for suite in suites {
        for e in 0..episodes {
            // The name of `heatplan::evaluation::eval::episode(suite, seed, e)`.
            check_output("--export-episodes", &export_path(dir, &format!("{}-{e:03}", suite.name())), &[])?;
        }
    }
    Ok(())
}

/// --settings (default the paper's three).
fn settings(a: &EvalArgs) -> Vec<Suite> {
    a.settings.clone().unwrap_or_else(|| heatplan::learned::generate::Setting::ALL.map(Suite::Paper).to_vec())
}

fn run_table(a: &EvalArgs) -> Result<(), String> {
    if !a.scenarios.is_empty() {
        return Err("--table runs the paper's random episodes; it takes no scenario files".into());
    }
    // The table runs every method with its own recipe: only the collision rule is shared.
    let mut unused: Vec<(&str, bool)> = a.sampler.given().into_iter().map(|f| (f, true)).collect();
    unused.extend(a.network.given());
    unused.extend([
        ("--field", a.field.is_some()),
        ("--families", a.families),
        ("--export-episodes", a.export_episodes.is_some()),
        ("--radius", a.radius.is_some()),
    ]);
    refuse_unused("with --table (each method has its own recipe; only --on-collision is shared)", &unused)?;
    let episodes = episodes(a)?;
    let settings = settings(a)
        .iter()
        .map(|s| match s {
            Suite::Paper(p) => Ok(*p),
            Suite::Rich | Suite::Family(_) => {
                Err("--table: the paper's Table 1 has the settings uni, multi and unreachable only (not rich)".to_string())
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    let methods = if a.methods.is_empty() { heatplan::evaluation::table::Method::ALL.to_vec() } else { a.methods.clone() };
    let command = std::iter::once("heatplan".to_string()).chain(std::env::args().skip(1)).collect::<Vec<_>>().join(" ");
    super::table::run(&super::table::TableArgs {
        episodes,
        samples: a.samples.unwrap_or(100),
        seed: a.seed.unwrap_or(SEED),
        settings,
        methods,
        on_collision: a.sampler.on_collision,
        out: a.out.clone().unwrap_or_else(|| "docs".into()),
        weights_dir: a.weights_dir.clone(),
        picture_episode: a.picture_episode.unwrap_or(0),
        json: a.json,
        command,
    })
}
