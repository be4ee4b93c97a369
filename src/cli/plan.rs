//! `heatplan plan`: plan one scenario, draw it and print its metrics.

use heatplan::learned::fields::FieldKind;
use heatplan::method::metrics::evaluate;
use heatplan::method::sampler::Sampler;

use std::path::{Path, PathBuf};

use super::{
    check_count, check_picture, check_run_size, escape_controls, load_scenario_with, whole, write_picture, NetworkArgs, SamplerArgs,
};

#[derive(clap::Args)]
pub struct PlanArgs {
    /// Scenario JSON file.
    pub scenario: String,
    /// Output PNG of the plan (checked before the run; written whole or not at all, never
    /// through a link or over an input).
    #[arg(short, long, default_value = "plan.png")]
    pub output: PathBuf,
    /// Score field: exact, exact-neumann (the exact heat with the Neumann score, for corridors
    /// two free cells wide), learned, gaussian (analytic) or learned-gaussian (the baseline's
    /// U-net).
    #[arg(long, default_value = "exact")]
    pub field: FieldKind,
    #[command(flatten)]
    pub network: NetworkArgs,
    /// Number of particles (default: the scenario's, or 100; at most 100000, and particles x
    /// iterations at most 10^8).
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub particles: Option<usize>,
    /// Sampler seed (default: the scenario's, or 0).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u64>)]
    pub seed: Option<u64>,
    /// Robot radius in cells, instead of the scenario's (0..=8; 1 is the paper's).
    #[arg(long, value_name = "R", allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub radius: Option<usize>,
    /// Print the metrics as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub sampler: SamplerArgs,
}

pub fn run(a: &PlanArgs) -> Result<(), String> {
    let params = a.sampler.params()?;
    if let Some(n) = a.particles {
        check_count("--particles", n)?;
    }
    let inputs: Vec<&Path> = [Some(Path::new(&a.scenario)), a.network.weights.as_deref()].into_iter().flatten().collect();
    let format = check_picture("-o", &a.output, &inputs)?;
    let (sc, scene) = load_scenario_with(&a.scenario, a.radius)?;
    let n = a.particles.unwrap_or(sc.particles());
    check_run_size(&a.scenario, "--particles", n, &params, scene.map.grid())?;
    let seed = a.seed.unwrap_or(sc.seed());
    let source = a.network.source(a.field)?;
    let computed = source.fields(&scene, sc.seed());
    let field = heatplan::evaluation::eval::planning_field(&computed, &scene, &params);
    let mut sampler = Sampler::new(&scene, n, params, seed).map_err(|e| format!("{}: {e}", a.scenario))?.record_paths();
    sampler.run(field.as_ref(), &scene.map);
    let m = evaluate(&scene, &sampler);
    let picture = super::draw::plan_picture(&scene, sc.seed(), &sampler)?;
    write_picture(&a.output, &picture, format)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&m).map_err(|e| e.to_string())?);
    } else {
        println!("scenario      {}", escape_controls(&sc.name));
        println!("field         {}  on-collision {}  particles {n}", a.field.name(), a.sampler.on_collision.name());
        match m.success_rate {
            Some(s) => println!("success rate  {:.2}%", 100.0 * s),
            None => println!("success rate  n/a (no particle has a reachable goal)"),
        }
        println!("collision     {:.2}%  ({} refused moves)", 100.0 * m.collision_rate, m.refused_moves);
        println!("stranded      {}", m.stranded);
        println!("kl            {:.3}", m.kl);
        let shares: Vec<String> = m.mode_shares.iter().enumerate().map(|(k, s)| format!("goal {}: {:.1}%", k + 1, 100.0 * s)).collect();
        println!("mode shares   {}", shares.join(", "));
        for g in &m.unreachable_goals {
            println!("note          goal {} lies inside an obstacle: unreachable", g + 1);
        }
        eprintln!("wrote {}", a.output.display());
    }
    Ok(())
}
