//! The options of an import, from the file to the scenario.

use super::{option, Format, ImportError, ImportOptions, Occupancy, Pool, Target, Unknown, OUT_SIDES};

/// Most start points an imported scenario gets (the particles are dealt to them in turn).
pub const IMPORT_STARTS: usize = 64;

/// Everything an import does, from the file to the scenario: how to read the file, what part
/// of it to keep and at what size, the robot and the planning problem. `Default` is what
/// `heatplan import FILE --out OUT.json` does without options.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioOptions {
    /// The scenario's name (default: the file's base name without its extension, or
    /// `imported` for a grid that has no file).
    pub name: Option<String>,
    /// The file's kind (default: told by the content).
    pub format: Format,
    /// ROS maps: what unknown pixels become (default obstacle; ignored with a warning for
    /// other maps, which have no unknown pixels).
    pub unknown: Option<Unknown>,
    /// Plain images: obstacle below this luminance (default 0.5; refused for ROS maps and
    /// `.map` files, whose files say what is blocked).
    pub threshold: Option<f32>,
    /// Plain images: dark is free (refused for ROS maps and `.map` files).
    pub negate: Option<bool>,
    /// The part of the source kept, `[x, y, w, h]` in source pixels (default: all).
    pub crop: Option<[usize; 4]>,
    /// The output size (default [`default_target`]).
    pub size: Option<Target>,
    /// How an output cell is decided from the source pixels under it.
    pub pool: Pool,
    /// Robot radius, cells (default 1, the paper's).
    pub radius: usize,
    /// Goals in output cells (px of the output map); none: one is chosen ([`to_scenario`]).
    pub goals: Vec<[f32; 2]>,
    /// Particles of the scenario (default 100).
    pub particles: usize,
    /// The scenario's seed, which also picks the automatic goal and the starts (default 0).
    pub seed: u64,
}

impl Default for ScenarioOptions {
    fn default() -> ScenarioOptions {
        ScenarioOptions {
            name: None,
            format: Format::Auto,
            unknown: None,
            threshold: None,
            negate: None,
            crop: None,
            size: None,
            pool: Pool::Any,
            radius: crate::params::DILATION,
            goals: Vec::new(),
            particles: crate::io::scenario::DEFAULT_PARTICLES,
            seed: 0,
        }
    }
}

impl ScenarioOptions {
    /// The reading part of the options.
    pub fn import_options(&self) -> ImportOptions {
        let d = ImportOptions::default();
        ImportOptions {
            format: self.format,
            unknown: self.unknown.unwrap_or(d.unknown),
            threshold: self.threshold.unwrap_or(d.threshold),
            negate: self.negate.unwrap_or(d.negate),
        }
    }

    /// Refuse the options that do not apply to a file of `format`; warnings for those that are
    /// merely ignored.
    pub(super) fn check_for(&self, file: &str, format: Format) -> Result<Vec<String>, ImportError> {
        let kind = match format {
            Format::Ros => Some("a ROS map, whose YAML sets occupied_thresh, free_thresh and negate"),
            Format::MovingAi => Some("a Moving AI .map, whose characters say what is blocked"),
            Format::Image | Format::Auto => None,
        };
        if let Some(kind) = kind {
            for (flag, given) in [("--threshold", self.threshold.is_some()), ("--negate", self.negate.is_some())] {
                if given {
                    return Err(option(flag, format!("applies to plain images only; {file} is {kind}")));
                }
            }
        }
        let mut notes = Vec::new();
        if format != Format::Ros && self.unknown.is_some() {
            notes.push(format!("--unknown: ignored, {file} is not a ROS map (only ROS maps have unknown pixels)"));
        }
        Ok(notes)
    }
}

/// The output size when none is asked for: the source's own if each side is in
/// [`OUT_SIDES`], else the longer side 256 cells for a larger map (the size whose exact field
/// a page computes in seconds) or 64 cells for a smaller one, the aspect ratio kept.
pub fn default_target(occ: &Occupancy) -> Target {
    if OUT_SIDES.contains(&occ.width) && OUT_SIDES.contains(&occ.height) {
        Target::Cells(occ.width, occ.height)
    } else if occ.width.max(occ.height) > *OUT_SIDES.end() {
        Target::Longest(256)
    } else {
        Target::Longest(64)
    }
}
