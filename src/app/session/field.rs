//! The session's score fields: choosing, computing, loading weights, exporting and drawing.

use std::rc::Rc;

use crate::app::inspect::{self};
use crate::learned::fields::{self, FieldKind, Resampling};
use crate::learned::model::LearnedField;
use crate::method::heat::{self, HeatLevels};
use crate::method::map::Grid;
use crate::method::score::ScoreGrid;
use crate::params::LEVELS;

use super::{level_index, normalised, Session, RENDER_SEED};

impl Session {
    /// Choose the field; drops the computed one if the kind changes.
    pub fn set_field(&mut self, kind: FieldKind) {
        if kind != self.kind {
            self.kind = kind;
            self.field = None;
        }
    }
    /// The chosen field.
    pub fn field_kind(&self) -> FieldKind {
        self.kind
    }

    /// Hand over burnpack weights for a learned field ("learned" replaces the embedded ones).
    pub fn load_weights(&mut self, kind: FieldKind, bytes: &[u8]) -> Result<(), String> {
        let target = kind
            .network()
            .ok_or_else(|| format!("load_weights: '{}' is not a learned field (expected learned or learned-gaussian)", kind.name()))?;
        let model = LearnedField::from_bytes_for(bytes, target).map_err(|e| format!("load_weights({}): {e}", kind.name()))?;
        match kind {
            FieldKind::Learned => self.learned = Some(model),
            _ => self.learned_gaussian = Some(model),
        }
        if self.kind == kind {
            self.field = None;
        }
        Ok(())
    }
    /// Are weights loaded for the learned Gaussian baseline?
    pub fn has_learned_gaussian(&self) -> bool {
        self.learned_gaussian.is_some()
    }
    /// Does this build embed trained weights for the learned heat-kernel field?
    pub fn has_learned() -> bool {
        !crate::learned::model::PRETRAINED_BPK.is_empty()
    }

    /// The exact heat kernel (for drawing) and the chosen score field.
    pub fn compute(&mut self) -> Result<(), String> {
        self.compute_heat();
        self.compute_field()
    }

    /// The exact insulator heat kernel of all levels.
    pub fn compute_heat(&mut self) {
        self.heat = Some(heat::solve(&self.scene.map, &self.scene.goals));
    }

    /// The chosen score field (the exact one reuses the heat of [`Session::compute_heat`]).
    pub fn compute_field(&mut self) -> Result<(), String> {
        let (grid, resampling) = self.field_for(self.kind)?;
        self.resampling = resampling;
        self.field = Some(Rc::new(grid));
        Ok(())
    }

    /// A field of the current scene and how a learned one resampled the map (the exact field
    /// reuses the heat of [`Session::compute_heat`] and keeps it).
    pub(super) fn field_for(&mut self, kind: FieldKind) -> Result<(ScoreGrid, Option<Resampling>), String> {
        Ok(match kind {
            FieldKind::Exact | FieldKind::ExactNeumann => {
                let h = match self.heat.take() {
                    Some(h) => h,
                    None => heat::solve(&self.scene.map, &self.scene.goals),
                };
                let (map, goals) = (&self.scene.map, &self.scene.goals);
                let g = if kind == FieldKind::Exact {
                    crate::learned::fields::field_of(map, goals, &h)
                } else {
                    crate::learned::fields::neumann_field_of(map, goals, &h)
                };
                self.heat = Some(h);
                (g, None)
            }
            FieldKind::Gaussian => (crate::learned::fields::gaussian_field(&self.scene), None),
            FieldKind::Learned => {
                self.load_learned()?;
                let model = self.learned.as_ref().ok_or("learned: no model")?;
                let out = fields::learned(model, &self.scene, RENDER_SEED);
                (out.field, out.resampling)
            }
            FieldKind::LearnedGaussian => {
                let model = self.learned_gaussian.as_ref().ok_or(
                    "learned-gaussian: no weights loaded (call load_weights(\"learned-gaussian\", bytes) with pretrained/gaussian.bpk)",
                )?;
                let out = fields::learned(model, &self.scene, RENDER_SEED);
                (out.field, out.resampling)
            }
        })
    }

    /// Load the embedded learned heat-kernel U-net once (unless other weights were handed over):
    /// a front end may load it ahead of the first learned field (the page's spare worker).
    pub fn load_learned(&mut self) -> Result<(), String> {
        if self.learned.is_none() {
            self.learned = Some(LearnedField::pretrained().map_err(|e| format!("learned: {e}"))?);
        }
        Ok(())
    }

    /// The learned heat-kernel field of the current scene; also the warm-up pass of the page.
    pub fn learned_field(&mut self) -> Result<ScoreGrid, String> {
        self.load_learned()?;
        let model = self.learned.as_ref().ok_or("learned: no model")?;
        let out = fields::learned(model, &self.scene, RENDER_SEED);
        self.resampling = out.resampling;
        Ok(out.field)
    }

    /// Has a field been computed (or imported) for the current scene?
    pub fn has_field(&self) -> bool {
        self.field.is_some()
    }

    pub(super) fn field_ref(&self) -> Result<&ScoreGrid, String> {
        self.field.as_deref().ok_or_else(|| "field: nothing computed yet (call compute() first)".into())
    }
    pub(super) fn heat_ref(&self) -> Result<&HeatLevels, String> {
        self.heat.as_ref().ok_or_else(|| "heat: nothing computed yet (call compute() or compute_heat() first)".into())
    }

    /// The score field, all levels: level-major, row-major cells, (dx, dy) in d log u / d px.
    pub fn export_field(&self) -> Result<Vec<f32>, String> {
        let f = self.field_ref()?;
        let mut out = Vec::with_capacity(LEVELS * 2 * f.grid().cells());
        for i in 0..LEVELS {
            out.extend_from_slice(f.level(i).as_flattened());
        }
        Ok(out)
    }

    /// Install a field computed elsewhere (a worker), in the layout of [`Session::export_field`].
    pub fn import_field(&mut self, data: &[f32]) -> Result<(), String> {
        let grid = self.scene.map.grid();
        let len = LEVELS * grid.cells() * 2;
        if data.len() != len {
            return Err(format!("field: expected {len} floats ({LEVELS} levels x {grid} x 2), got {}", data.len()));
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(format!("field: non-finite value at index {i}"));
        }
        let mut field = ScoreGrid::zeros(grid);
        for (i, level) in data.chunks_exact(grid.cells() * 2).enumerate() {
            field.level_mut(i).as_flattened_mut().copy_from_slice(level);
        }
        self.field = Some(Rc::new(field));
        Ok(())
    }

    /// The score field of one level (1-based): dx, dy per cell.
    pub fn score(&self, level: usize) -> Result<Vec<f32>, String> {
        let i = level_index(level)?;
        Ok(self.field_ref()?.level(i).iter().flat_map(|v| [v[0], v[1]]).collect())
    }

    /// The exact heat kernel of one level (1-based) after smoothing, normalised to sum 1.
    pub fn heat(&self, level: usize) -> Result<Vec<f32>, String> {
        let i = level_index(level)?;
        Ok(normalised(self.heat_ref()?.smoothed(i)))
    }

    /// All levels of [`Session::heat`], level-major.
    pub fn export_heat(&self) -> Result<Vec<f32>, String> {
        let h = self.heat_ref()?;
        let mut out = Vec::with_capacity(LEVELS * self.scene.map.grid().cells());
        for i in 0..LEVELS {
            out.extend(normalised(h.smoothed(i)));
        }
        Ok(out)
    }

    /// The plain Gaussian kernel (no insulators) of all levels for the side-by-side view: the
    /// equal-weight mixture of normals of std sigma_i at the goals, at cell centres, normalised
    /// per level.
    pub fn export_gaussian_heat(&self) -> Vec<f32> {
        let (grid, scale) = (self.scene.map.grid(), self.scene.map.scale());
        (0..LEVELS).flat_map(|i| inspect::gaussian_kernel(grid, scale, &self.scene.goals, i)).collect()
    }

    /// The network's input image as RGBA, 64 x 64 (exactly what the learned field sees: for a
    /// map of another size, the map pooled to 64, [`fields::paper_size_scene`]; the goal markers
    /// on the layer of the loaded network, [`crate::learned::render::GoalLayer`]).
    pub fn render_image(&self) -> Vec<u8> {
        let small;
        let scene = if self.scene.map.grid() == Grid::PAPER {
            &self.scene
        } else {
            small = fields::paper_size_scene(&self.scene).0;
            &small
        };
        let layer = self.learned.as_ref().map_or(crate::learned::render::GoalLayer::OnTop, |m| m.model().config().goal_layer);
        crate::learned::render::render_with(scene, RENDER_SEED, layer).pixels().flat_map(|p| [p[0], p[1], p[2], 255]).collect()
    }
}
