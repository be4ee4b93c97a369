//! What an import did: the report printed by `heatplan import` and returned to the page.

/// One goal of an imported scenario.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct GoalReport {
    /// Position in output cells (px of the output map).
    pub at: [f32; 2],
    /// Chosen by the import (no goal was given).
    pub automatic: bool,
    /// Its free-space component under the radius (None: in an obstacle or an insulator).
    pub component: Option<u32>,
    /// Can the particles reach it: is it in the starts' component?
    pub reachable: bool,
}

/// What an import did.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Report {
    /// The scenario's name.
    pub name: String,
    /// The map file (a ROS map's YAML), as given.
    pub file: Option<String>,
    /// The format it was read as: ros, movingai or image.
    pub format: Option<&'static str>,
    /// ROS maps: the image file read.
    pub image: Option<String>,
    /// The source's size, W x H px (before the crop).
    pub source_size: [usize; 2],
    /// The part kept, [x, y, w, h] px.
    pub crop: Option<[usize; 4]>,
    /// The scenario's map, W x H cells.
    pub output_size: [usize; 2],
    /// The pooling rule of the resampling.
    pub pool: &'static str,
    /// Metres per source pixel, when the file says (ROS maps).
    pub source_cell_m: Option<f32>,
    /// Metres per output cell, when known.
    pub cell_m: Option<f32>,
    /// Share of the output cells that are obstacles.
    pub obstacle_fraction: f64,
    /// Share of the source's free pixels that the resampling turned into obstacle cells.
    pub free_closed: f64,
    /// Share of the source's obstacle pixels that the resampling turned into free cells.
    pub obstacles_opened: f64,
    /// ROS maps: pixels between the thresholds (unknown space).
    pub unknown_pixels: Option<usize>,
    /// Robot radius, cells.
    pub radius: usize,
    /// Free-space components under the radius (4-connected cells outside the insulators).
    pub components: u32,
    /// Cells of the largest component.
    pub largest_component: usize,
    /// The component the starts (and the automatic goal) are in, and its cells.
    pub start_component: u32,
    pub start_component_cells: usize,
    pub goals: Vec<GoalReport>,
    /// Number of start points.
    pub starts: usize,
    /// The least distance, px, from the automatic goal or a start to an obstacle cell the robot
    /// may not enter (capped at 3, the clearance asked for).
    pub clearance: f32,
    pub particles: usize,
    /// The seed as a decimal string (exact beyond 2^53 in JavaScript).
    pub seed: String,
    /// What the user should know: unreachable goals, narrow passages, ignored options.
    pub warnings: Vec<String>,
}

/// The report as text, with the control characters of what comes from the files (names,
/// messages that quote them) escaped, so that a terminal shows them and does not obey them.
impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut text = String::new();
        self.write_text(&mut text)?;
        for line in text.lines() {
            writeln!(f, "{}", crate::io::scenario::escape_controls(line))?;
        }
        Ok(())
    }
}

impl Report {
    /// The report's lines, unescaped.
    fn write_text(&self, f: &mut String) -> std::fmt::Result {
        use std::fmt::Write as _;
        let [sw, sh] = self.source_size;
        let [w, h] = self.output_size;
        if let Some(file) = &self.file {
            let image = self.image.as_ref().map_or(String::new(), |i| format!(", image {i}"));
            writeln!(f, "file          {file} ({}{image})", self.format.unwrap_or("grid"))?;
        }
        let metres = |c: Option<f32>| c.map_or(String::new(), |c| format!(", {c:.3} m per cell"));
        writeln!(f, "source        {sw} x {sh} px{}", metres(self.source_cell_m))?;
        if let Some([x, y, cw, ch]) = self.crop {
            writeln!(f, "crop          {cw} x {ch} px at ({x}, {y})")?;
        }
        writeln!(f, "output        {w} x {h} cells, pool {}{}", self.pool, metres(self.cell_m))?;
        writeln!(f, "obstacles     {:.1}% of the cells", 100.0 * self.obstacle_fraction)?;
        writeln!(f, "closed        {:.2}% of the free space by resampling", 100.0 * self.free_closed)?;
        writeln!(f, "opened        {:.2}% of the obstacles by resampling", 100.0 * self.obstacles_opened)?;
        if let Some(u) = self.unknown_pixels {
            writeln!(f, "unknown       {u} px")?;
        }
        writeln!(
            f,
            "components    {} under radius {}; the largest {} cells, the starts' {} cells",
            self.components, self.radius, self.largest_component, self.start_component_cells
        )?;
        for (i, g) in self.goals.iter().enumerate() {
            let how = if g.automatic { "automatic" } else { "given" };
            let reach = if g.reachable { "reachable" } else { "NOT reachable from the starts" };
            writeln!(f, "goal {:<8} ({:.1}, {:.1}), {how}, {reach}", i + 1, g.at[0], g.at[1])?;
        }
        writeln!(f, "starts        {} points, clearance {:.1} px", self.starts, self.clearance)?;
        writeln!(f, "particles     {}  seed {}", self.particles, self.seed)?;
        for w in &self.warnings {
            writeln!(f, "warning       {w}")?;
        }
        Ok(())
    }
}
