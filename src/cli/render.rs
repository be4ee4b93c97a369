//! `heatplan render`: the network's input image of a scenario.

use std::path::{Path, PathBuf};

use super::{check_picture, load_scenario, whole, write_picture};

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scenario JSON file.
    pub scenario: String,
    /// Output PNG (checked before the run; written whole or not at all, never through a link
    /// or over an input).
    #[arg(short, long, default_value = "input.png")]
    pub output: PathBuf,
    /// Upscale factor for viewing (1 = the network's 64 x 64 input; a map of another size is shown
    /// pooled to 64, as the network sees it).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = whole::<u32>)]
    pub scale: u32,
    /// The goal markers over everything (on-top, the paper's rendering) or under the walls
    /// (under-walls, the input of a network trained with `train --goal-layer under-walls`).
    /// Default: the shipped network's layer, so that the image is what it sees.
    #[arg(long)]
    pub goal_layer: Option<heatplan::learned::render::GoalLayer>,
}

pub fn run(a: &RenderArgs) -> Result<(), String> {
    if a.scale == 0 || a.scale > 64 {
        return Err(format!("--scale: must be in 1..=64, got {}", a.scale));
    }
    let format = check_picture("-o", &a.output, &[Path::new(&a.scenario)])?;
    let (sc, scene) = load_scenario(&a.scenario)?;
    let layer = match a.goal_layer {
        Some(layer) => layer,
        None => {
            heatplan::learned::model::weights::config_of(heatplan::learned::model::PRETRAINED_BPK)
                .map_err(|e| format!("the shipped weights: {e}"))?
                .goal_layer
        }
    };
    let img = if scene.map.grid() == heatplan::method::map::Grid::PAPER {
        heatplan::learned::render::render_with(&scene, sc.seed(), layer)
    } else {
        let (small, r) = heatplan::learned::fields::paper_size_scene(&scene);
        eprintln!("{}", super::resampling_note(heatplan::learned::fields::FieldKind::Learned, &scene, &r));
        heatplan::learned::render::render_with(&small, sc.seed(), layer)
    };
    let img = image::imageops::resize(&img, 64 * a.scale, 64 * a.scale, image::imageops::FilterType::Nearest);
    write_picture(&a.output, &img, format)?;
    eprintln!("wrote {}", a.output.display());
    Ok(())
}
