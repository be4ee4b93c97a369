//! Warnings and errors that need the rasterised map: goals and start points.

use crate::method::map::{dist, Scene, Starts};
use crate::method::sampler::{start_lattice, start_problem};
use crate::params::{SamplerParams, CLEARANCE_PX};

use super::{ScenarioError, TRAINED_MAX_GOALS};

/// Warnings about goals: unreachable ones, too close to obstacles, more than were trained
/// ([`Scenario::to_scene`]'s warnings are these and those about the starts).
pub fn goal_warnings(scene: &Scene) -> Vec<String> {
    let map = &scene.map;
    let mut out = Vec::new();
    for (i, &g) in scene.goals.iter().enumerate() {
        let at = format!("goals[{i}] at ({:.1}, {:.1})", g[0], g[1]);
        if map.is_obstacle_at(g) {
            out.push(format!("{at} lies inside an obstacle: it is unreachable"));
        } else if map.goal_component(g).is_none() {
            let r = map.radius();
            let within = if r == 1 { "one cell".to_string() } else { format!("{r} cells") };
            out.push(format!("{at} lies in an insulator (within {within} of an obstacle, or in the 2-cell frame): it is unreachable"));
        } else if !map.has_clearance(g) {
            out.push(format!("{at} is closer than {CLEARANCE_PX} px to an obstacle (training goals keep at least {CLEARANCE_PX} px)"));
        }
    }
    let merge = map.scale().goals_merge_px();
    for (i, &a) in scene.goals.iter().enumerate() {
        for (j, &b) in scene.goals.iter().enumerate().skip(i + 1) {
            let d = dist(a, b);
            let same = map.goal_component(a).is_some_and(|c| map.goal_component(b) == Some(c));
            if d < merge && same && !map.segment_hits_obstacle(a, b) {
                out.push(format!(
                    "goals[{i}] and goals[{j}] are {d:.1} px apart: at the narrowest heat level (std {:.0} px) their peaks all but merge, \
                     and particles may settle between them, outside both success radii ({:.0} px); keep goals {merge:.0} px apart",
                    map.scale().sigma_px(0),
                    map.scale().success_radius_px()
                ));
            }
        }
    }
    if scene.goals.len() > TRAINED_MAX_GOALS {
        out.push(format!("goals: {} goals; the network was trained with at most {TRAINED_MAX_GOALS}", scene.goals.len()));
    }
    if scene.goal_components().iter().all(Option::is_none) {
        out.push("goals: no goal is reachable; every particle will be stranded".to_string());
    }
    out
}

/// Errors and warnings about the start region. The errors are the sampler's own
/// ([`start_problem`] with the default bound), so a scenario that validates always samples.
pub(super) fn start_checks(scene: &Scene) -> Result<Vec<String>, ScenarioError> {
    let map = &scene.map;
    if let Some((field, message)) = start_problem(map, &scene.starts, SamplerParams::default().bound) {
        return Err(ScenarioError::Field { field, message });
    }
    let mut out = Vec::new();
    match &scene.starts {
        Starts::Anywhere => {}
        Starts::Rect(r) => {
            let goal_comps: Vec<u32> = scene.reached_components();
            let [x, y, w, h] = *r;
            let clear = start_lattice(map, [x, y, x + w, y + h], SamplerParams::default().bound);
            let reaches = clear.iter().any(|&p| map.component_at(p).is_some_and(|c| goal_comps.contains(&c)));
            if !reaches && !goal_comps.is_empty() {
                out.push("starts: no goal is reachable from the start region".to_string());
            }
        }
        Starts::Points(points) => {
            let problems = start_point_problems(scene);
            let near = format!("closer than {CLEARANCE_PX} px to an obstacle");
            point_warnings(&mut out, points, &problems.near_walls, [&format!("is {near}"), &format!("are {near}")]);
            point_warnings(&mut out, points, &problems.stranded, ["cannot reach any goal"; 2]);
        }
    }
    Ok(out)
}

/// The given start points with a problem, by index (empty for a start region).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StartPointProblems {
    /// Closer than [`CLEARANCE_PX`] to an obstacle.
    pub near_walls: Vec<usize>,
    /// Clear of obstacles, but in no goal's component: their particles are stranded.
    pub stranded: Vec<usize>,
}

/// Which of the scene's start points are close to walls or reach no goal.
pub fn start_point_problems(scene: &Scene) -> StartPointProblems {
    let mut problems = StartPointProblems::default();
    let Starts::Points(points) = &scene.starts else { return problems };
    let goal_comps: Vec<u32> = scene.reached_components();
    for (i, &p) in points.iter().enumerate() {
        if !scene.map.has_clearance(p) {
            problems.near_walls.push(i);
        } else if !scene.map.component_at(p).is_some_and(|c| goal_comps.contains(&c)) {
            problems.stranded.push(i);
        }
    }
    problems
}

/// Points listed one per line up to this many; more are one line with the first few.
const LISTED_POINTS: usize = 3;

/// Warnings for the start points `which` that share a problem (`says`: its verb phrase for one
/// point and for several): one per point, or one in all when there are more than
/// [`LISTED_POINTS`] (an imported map has 64 starts).
fn point_warnings(out: &mut Vec<String>, points: &[[f32; 2]], which: &[usize], says: [&str; 2]) {
    let at = |i: usize| format!("starts[{i}] at ({:.1}, {:.1})", points[i][0], points[i][1]);
    if which.len() <= LISTED_POINTS {
        out.extend(which.iter().map(|&i| format!("{} {}", at(i), says[0])));
    } else {
        let first: Vec<String> = which[..LISTED_POINTS].iter().map(|&i| at(i)).collect();
        let (n, total, more) = (which.len(), points.len(), which.len() - LISTED_POINTS);
        out.push(format!("starts: {n} of the {total} start points {}: {}, and {more} more", says[1], first.join(", ")));
    }
}
