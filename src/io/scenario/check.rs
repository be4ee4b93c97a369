//! The checks of a scenario's fields that need no map: limits, shapes, the mask's shape, goals,
//! starts and particles.

use crate::method::map::Grid;
use crate::params::MAX_RADIUS;

use super::mask::decode_mask_png;
use super::{MaskSpec, Scenario, ScenarioError, Shape, StartsSpec, MAX_GOALS, MAX_OBSTACLES, MAX_PARTICLES, MAX_START_POINTS, VERSION};

impl Scenario {
    /// Field checks that need no map: version, size, radius, shapes, mask shape, goals, starts,
    /// particles.
    pub(super) fn check_fields(&self) -> Result<(), ScenarioError> {
        self.check_counts()?;
        let grid = self.grid()?;
        self.check_obstacles(grid)?;
        self.check_points(grid)
    }

    /// The version, the radius and the counts of goals, shapes and start points.
    fn check_counts(&self) -> Result<(), ScenarioError> {
        if !(1..=VERSION).contains(&self.version()) {
            return Err(ScenarioError::field("version", format!("must be 1 or {VERSION}, got {}", self.version())));
        }
        self.grid()?;
        if let Some(r) = self.radius {
            if self.version() < 2 {
                return Err(ScenarioError::field("radius", "needs \"version\": 2"));
            }
            if r > MAX_RADIUS {
                return Err(ScenarioError::field("radius", format!("must be at most {MAX_RADIUS} cells, got {r}")));
            }
        }
        if self.goals.len() > MAX_GOALS {
            return Err(ScenarioError::field("goals", format!("at most {MAX_GOALS} goals, got {}", self.goals.len())));
        }
        if self.obstacles.len() > MAX_OBSTACLES {
            return Err(ScenarioError::field(
                "obstacles",
                format!("at most {MAX_OBSTACLES} shapes, got {} (draw finer obstacles with a mask)", self.obstacles.len()),
            ));
        }
        if let Some(StartsSpec::Points(p)) = &self.starts {
            if p.len() > MAX_START_POINTS {
                return Err(ScenarioError::field("starts", format!("at most {MAX_START_POINTS} start points, got {}", p.len())));
            }
        }
        Ok(())
    }

    /// The shapes on the map and the mask of the map's size.
    fn check_obstacles(&self, grid: Grid) -> Result<(), ScenarioError> {
        for (i, shape) in self.obstacles.iter().enumerate() {
            match shape {
                Shape::Rect(r) => check_rect(grid, &format!("obstacles[{i}].rect"), r)?,
                Shape::Disc(d) => check_disc(grid, &format!("obstacles[{i}].disc"), d)?,
            }
        }
        match &self.mask {
            None => {}
            Some(MaskSpec::Rows(rows)) => check_mask(grid, rows)?,
            Some(MaskSpec::Png(_)) if self.version() < 2 => return Err(ScenarioError::field("mask.png", "needs \"version\": 2")),
            Some(MaskSpec::Png(data)) => {
                decode_mask_png(grid, data)?;
            }
        }
        Ok(())
    }

    /// Goals, starts and particles.
    fn check_points(&self, grid: Grid) -> Result<(), ScenarioError> {
        if self.goals.is_empty() {
            return Err(ScenarioError::field("goals", "at least one goal is required"));
        }
        for (i, g) in self.goals.iter().enumerate() {
            check_point(grid, &format!("goals[{i}]"), g)?;
        }
        match &self.starts {
            None => {}
            Some(StartsSpec::Rect(r)) => check_rect(grid, "starts.rect", r)?,
            Some(StartsSpec::Points(p)) if p.is_empty() => return Err(ScenarioError::field("starts", "the list of start points is empty")),
            Some(StartsSpec::Points(p)) => {
                for (i, q) in p.iter().enumerate() {
                    check_point(grid, &format!("starts[{i}]"), q)?;
                }
            }
        }
        match self.particles {
            Some(0) => Err(ScenarioError::field("particles", "must be at least 1")),
            Some(n) if n > MAX_PARTICLES => {
                Err(ScenarioError::field("particles", format!("must be at most {MAX_PARTICLES} (params::MAX_PARTICLES), got {n}")))
            }
            _ => Ok(()),
        }
    }
}

fn check_finite(field: &str, values: &[f32]) -> Result<(), ScenarioError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ScenarioError::field(field, "non-finite number"))
    }
}

/// `name = value` must lie in [0, side] (closed: shapes may touch the far edge).
fn check_on_map(field: &str, name: &str, value: f32, side: usize) -> Result<(), ScenarioError> {
    if (0.0..=side as f32).contains(&value) {
        Ok(())
    } else {
        Err(ScenarioError::field(field, format!("{name} = {value} is outside the map (0..{side})")))
    }
}

fn check_positive(field: &str, name: &str, value: f32) -> Result<(), ScenarioError> {
    if value > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::field(field, format!("{name} must be positive, got {value}")))
    }
}

fn check_rect(grid: Grid, field: &str, r: &[f32; 4]) -> Result<(), ScenarioError> {
    check_finite(field, r)?;
    let [x, y, w, h] = *r;
    check_positive(field, "w", w)?;
    check_positive(field, "h", h)?;
    check_on_map(field, "x", x, grid.width)?;
    check_on_map(field, "y", y, grid.height)?;
    check_on_map(field, "x + w", x + w, grid.width)?;
    check_on_map(field, "y + h", y + h, grid.height)
}

fn check_disc(grid: Grid, field: &str, d: &[f32; 3]) -> Result<(), ScenarioError> {
    check_finite(field, d)?;
    check_positive(field, "r", d[2])?;
    check_on_map(field, "cx", d[0], grid.width)?;
    check_on_map(field, "cy", d[1], grid.height)
}

/// A point (goal or start) must lie on the map: x in [0, W), y in [0, H).
fn check_point(grid: Grid, field: &str, p: &[f32; 2]) -> Result<(), ScenarioError> {
    check_finite(field, p)?;
    for (name, v, side) in [("x", p[0], grid.width), ("y", p[1], grid.height)] {
        if !(0.0..side as f32).contains(&v) {
            return Err(ScenarioError::field(field, format!("{name} = {v} is outside the map (0..{side})")));
        }
    }
    Ok(())
}

fn check_mask(grid: Grid, rows: &[String]) -> Result<(), ScenarioError> {
    if rows.len() != grid.height {
        return Err(ScenarioError::field("mask", format!("expected {} rows, got {}", grid.height, rows.len())));
    }
    for (i, row) in rows.iter().enumerate() {
        let n = row.chars().count();
        if n != grid.width {
            return Err(ScenarioError::field(format!("mask[{i}]"), format!("expected {} characters, got {n}", grid.width)));
        }
    }
    Ok(())
}
