//! `heatplan render`: the network's input image of a scenario.

use super::load_scenario;

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scenario JSON file.
    pub scenario: String,
    /// Output PNG.
    #[arg(short, long, default_value = "input.png")]
    pub output: String,
    /// Upscale factor for viewing (1 = the network's 64 x 64 input; a map of another size is shown
    /// pooled to 64, as the network sees it).
    #[arg(long, default_value_t = 1)]
    pub scale: u32,
    /// The goal markers over everything (on-top, the paper's and the input of the networks
    /// before session 14) or under the walls (under-walls, the input of a network trained with
    /// `train --goal-layer under-walls`). Default: the shipped network's layer, so that the image
    /// is what it sees.
    #[arg(long)]
    pub goal_layer: Option<heatplan::render::GoalLayer>,
}

pub fn run(a: &RenderArgs) -> Result<(), String> {
    let (sc, scene) = load_scenario(&a.scenario)?;
    if a.scale == 0 || a.scale > 64 {
        return Err(format!("--scale: must be in 1..=64, got {}", a.scale));
    }
    let layer = match a.goal_layer {
        Some(layer) => layer,
        None => {
            heatplan::model::weights::config_of(heatplan::model::PRETRAINED_BPK)
                .map_err(|e| format!("the shipped weights: {e}"))?
                .goal_layer
        }
    };
    let img = if scene.map.grid() == heatplan::map::Grid::PAPER {
        heatplan::render::render_with(&scene, sc.seed(), layer)
    } else {
        let (small, r) = heatplan::fields::paper_size_scene(&scene);
        eprintln!("{}", super::resampling_note(heatplan::fields::FieldKind::Learned, &scene, &r));
        heatplan::render::render_with(&small, sc.seed(), layer)
    };
    let img = image::imageops::resize(&img, 64 * a.scale, 64 * a.scale, image::imageops::FilterType::Nearest);
    img.save(&a.output).map_err(|e| format!("{}: cannot write: {e}", a.output))?;
    eprintln!("wrote {}", a.output);
    Ok(())
}
