//! Seeded random maps (`docs/method.md` §6): the paper's distribution (rectangles, one or two goals,
//! the settings uni / multi / unreachable) and a richer one for freehand drawing (discs, brush
//! strokes, L and U shapes, thin walls with doors, sealed rooms, covered goals, up to 4 goals).
//!
//! Everything is driven by the caller's RNG; [`episode`] and [`rich_episode`] derive a
//! [`StdRng`] (ChaCha12) from a seed. Only integer ranges of `u32`/`i32`, `f32` ranges,
//! additions, multiplications and square roots are used, so a seed gives the same map natively
//! and on wasm32.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use crate::method::map::{dist2, Grid, Map, Scene, Starts};
use crate::params::{CELLS, SIZE};

/// Goals are drawn uniformly in [6.4, 57.6]^2 px (normalised [-0.8, 0.8]^2).
pub const GOAL_MIN: f32 = 6.4;
/// Upper end of the goal range.
pub const GOAL_MAX: f32 = 57.6;
/// Two goals of one scene are at least this far apart (px), so that their modes are distinct.
pub const GOAL_SEPARATION: f32 = 10.0;
/// Paper maps: target obstacle coverage.
pub const PAPER_COVERAGE: f32 = 0.40;
/// Rich maps: obstacle coverage never exceeds this (about half the map).
pub const RICH_MAX_COVERAGE: f32 = 0.52;

/// The paper's three evaluation settings (serialised as "uni", "multi", "unreachable").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Setting {
    /// One goal.
    Uni,
    /// Two goals, both reachable from the largest free component.
    Multi,
    /// Two goals, one reachable, the other sealed in a room or covered by an obstacle.
    Unreachable,
}

impl Setting {
    /// All settings, in the paper's order.
    pub const ALL: [Setting; 3] = [Setting::Uni, Setting::Multi, Setting::Unreachable];
}

crate::named_enum!(Setting, "setting", { Uni => "uni", Multi => "multi", Unreachable => "unreachable" });

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A paper map of the given setting from a seed (deterministic on every platform).
pub fn episode(seed: u64, setting: Setting) -> Scene {
    paper(&mut StdRng::seed_from_u64(seed), setting)
}

/// A rich map with a random goal count from a seed.
pub fn rich_episode(seed: u64) -> Scene {
    rich_random(&mut StdRng::seed_from_u64(seed))
}

// ---------------------------------------------------------------------------------------------
// Obstacle masks
// ---------------------------------------------------------------------------------------------

/// Obstacle cells under construction. A cell belongs to a shape when its centre does.
#[derive(Clone, Debug, PartialEq)]
pub struct Mask(pub Vec<bool>);

impl Default for Mask {
    fn default() -> Self {
        Mask(vec![false; CELLS])
    }
}

impl Mask {
    /// Share of obstacle cells.
    pub fn coverage(&self) -> f32 {
        self.0.iter().filter(|&&b| b).count() as f32 / CELLS as f32
    }

    /// Mark the cells whose centre satisfies `inside`, within the px box [x0, x1] x [y0, y1].
    fn fill_where(&mut self, bbox: [f32; 4], inside: impl Fn([f32; 2]) -> bool) {
        let lo = |v: f32| (v.floor().max(0.0) as usize).min(SIZE);
        let hi = |v: f32| (v.ceil().max(0.0) as usize).min(SIZE);
        for y in lo(bbox[1])..hi(bbox[3]) {
            for x in lo(bbox[0])..hi(bbox[2]) {
                if inside([x as f32 + 0.5, y as f32 + 0.5]) {
                    self.0[Grid::PAPER.idx(x, y)] = true;
                }
            }
        }
    }

    /// Rect [x, y, w, h] in px, half-open like the scenario format.
    pub fn rect(&mut self, r: [f32; 4]) {
        let [x, y, w, h] = r;
        self.fill_where([x, y, x + w, y + h], |p| p[0] >= x && p[0] < x + w && p[1] >= y && p[1] < y + h);
    }

    /// Disc of radius `r` around `c`.
    pub fn disc(&mut self, c: [f32; 2], r: f32) {
        self.fill_where([c[0] - r, c[1] - r, c[0] + r, c[1] + r], |p| dist2(p, c) <= r * r);
    }

    /// Thick segment a -> b of radius `r` (a brush dab dragged along a line).
    pub fn capsule(&mut self, a: [f32; 2], b: [f32; 2], r: f32) {
        let bbox = [a[0].min(b[0]) - r, a[1].min(b[1]) - r, a[0].max(b[0]) + r, a[1].max(b[1]) + r];
        self.fill_where(bbox, |p| segment_dist2(p, a, b) <= r * r);
    }

    /// A closed rectangular ring of cells: outer cells [x0, x1] x [y0, y1] (inclusive, may
    /// leave the map), `t` cells thick.
    pub fn ring(&mut self, x0: i32, y0: i32, x1: i32, y1: i32, t: i32) {
        for y in y0..=y1 {
            for x in x0..=x1 {
                let edge = (x - x0).min(x1 - x).min(y - y0).min(y1 - y);
                if edge < t && (0..SIZE as i32).contains(&x) && (0..SIZE as i32).contains(&y) {
                    self.0[Grid::PAPER.idx(x as usize, y as usize)] = true;
                }
            }
        }
    }

    pub fn into_map(self) -> Map {
        Map::new(self.0)
    }
}

pub(crate) fn segment_dist2(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> f32 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    dist2(p, [a[0] + t * dx, a[1] + t * dy])
}

/// A uniformly random unit vector (rejection in the unit disc: no trigonometry).
pub(crate) fn unit_vector(rng: &mut impl Rng) -> [f32; 2] {
    loop {
        let (x, y) = (rng.random_range(-1.0f32..1.0), rng.random_range(-1.0f32..1.0));
        let n2 = x * x + y * y;
        if n2 > 0.01 && n2 <= 1.0 {
            let n = n2.sqrt();
            return [x / n, y / n];
        }
    }
}

/// Uniform integer in lo..=hi (as i32, portable between 32- and 64-bit targets).
pub(crate) fn int(rng: &mut impl Rng, lo: i32, hi: i32) -> i32 {
    rng.random_range(lo..=hi)
}

// ---------------------------------------------------------------------------------------------
// Components and goals
// ---------------------------------------------------------------------------------------------

/// The largest free component: (label, number of cells); None if the map has no free cell.
pub fn largest_component(map: &Map) -> Option<(u32, usize)> {
    let mut counts = vec![0usize; map.n_components() as usize + 1];
    for &c in map.components() {
        counts[c as usize] += 1;
    }
    (1..counts.len()).map(|c| (c as u32, counts[c])).max_by_key(|&(c, n)| (n, std::cmp::Reverse(c)))
}

/// Which component a new goal must be in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Where {
    Component(u32),
    AnyFree,
}

/// A goal uniform in [6.4, 57.6]^2, at least 3 px from obstacles, in a free cell of the wanted
/// component, and `GOAL_SEPARATION` from `others`. None after many tries.
pub(crate) fn sample_goal<R: Rng>(rng: &mut R, map: &Map, place: Where, others: &[[f32; 2]]) -> Option<[f32; 2]> {
    sample_goal_from(rng, map, place, others, |rng| [rng.random_range(GOAL_MIN..GOAL_MAX), rng.random_range(GOAL_MIN..GOAL_MAX)])
}

/// [`sample_goal`] with the candidate points drawn by `draw` (the same checks, the same 400
/// tries).
pub(crate) fn sample_goal_from<R: Rng>(
    rng: &mut R,
    map: &Map,
    place: Where,
    others: &[[f32; 2]],
    mut draw: impl FnMut(&mut R) -> [f32; 2],
) -> Option<[f32; 2]> {
    for _ in 0..400 {
        let p = draw(rng);
        let ok_comp = match (place, map.goal_component(p)) {
            (_, None) => false,
            (Where::AnyFree, Some(_)) => true,
            (Where::Component(c), Some(g)) => g == c,
        };
        if ok_comp && map.has_clearance(p) && far_from(p, others) {
            return Some(p);
        }
    }
    None
}

fn far_from(p: [f32; 2], others: &[[f32; 2]]) -> bool {
    others.iter().all(|&o| dist2(p, o) >= GOAL_SEPARATION * GOAL_SEPARATION)
}

/// A point anywhere in the goal range, `GOAL_SEPARATION` from `others`.
fn sample_point(rng: &mut impl Rng, others: &[[f32; 2]]) -> Option<[f32; 2]> {
    (0..200).map(|_| [rng.random_range(GOAL_MIN..GOAL_MAX), rng.random_range(GOAL_MIN..GOAL_MAX)]).find(|&p| far_from(p, others))
}

/// Draw a closed room (a ring 1-2 cells thick, no door) around the goal `g`, leaving at least
/// 3 px between the goal and the walls.
fn seal_with_room(rng: &mut impl Rng, mask: &mut Mask, g: [f32; 2]) {
    let t = int(rng, 1, 2);
    let (gx, gy) = (g[0].floor() as i32, g[1].floor() as i32);
    let (ax, ay) = (int(rng, t + 3, t + 6), int(rng, t + 3, t + 6));
    mask.ring(gx - ax, gy - ay, gx + ax, gy + ay, t);
}

/// Cover the goal `g` with an added obstacle (a rect, or a disc when `discs`), the goal at least
/// 3.5 px inside it, large enough for the black to show around the 12 px marker.
fn cover_with_obstacle(rng: &mut impl Rng, mask: &mut Mask, g: [f32; 2], discs: bool) {
    if discs && rng.random_bool(0.5) {
        let r = rng.random_range(7.0f32..10.0);
        let off = rng.random_range(0.0..r - 3.5);
        let d = unit_vector(rng);
        mask.disc([g[0] + off * d[0], g[1] + off * d[1]], r);
    } else {
        let (w, h) = (rng.random_range(12.0f32..20.0), rng.random_range(12.0f32..20.0));
        let x = g[0] - rng.random_range(3.5..w - 3.5);
        let y = g[1] - rng.random_range(3.5..h - 3.5);
        mask.rect([x, y, w, h]);
    }
}

/// Shuffle in place (Fisher-Yates with u32 indices: portable).
pub(crate) fn shuffle<T>(rng: &mut impl Rng, v: &mut [T]) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i as u32) as usize;
        v.swap(i, j);
    }
}

// ---------------------------------------------------------------------------------------------
// The paper's distribution
// ---------------------------------------------------------------------------------------------

/// Euclidean gap between two integer rects [x, y, w, h] (0 if they touch or overlap).
fn rect_gap(a: [i32; 4], b: [i32; 4]) -> f32 {
    let dx = (b[0] - (a[0] + a[2])).max(a[0] - (b[0] + b[2])).max(0) as f32;
    let dy = (b[1] - (a[1] + a[3])).max(a[1] - (b[1] + b[3])).max(0) as f32;
    (dx * dx + dy * dy).sqrt()
}

/// 1 to 5 rects with sides 16..38 px, at least 12 px apart, covering about 40% of the map.
pub fn paper_rects(rng: &mut impl Rng) -> Vec<[i32; 4]> {
    let cells = CELLS as i32;
    let mut best: Vec<[i32; 4]> = Vec::new();
    let area = |rs: &[[i32; 4]]| rs.iter().map(|r| r[2] * r[3]).sum::<i32>();
    for _ in 0..100 {
        let target = (rng.random_range(0.36f32..0.44) * cells as f32) as i32;
        let mut rects: Vec<[i32; 4]> = Vec::new();
        for _ in 0..80 {
            let have = area(&rects);
            if rects.len() == 5 || target - have < 16 * 16 / 2 {
                break;
            }
            let (w, h) = (int(rng, 16, 38), int(rng, 16, 38));
            let r = [int(rng, 0, SIZE as i32 - w), int(rng, 0, SIZE as i32 - h), w, h];
            let fits = have + w * h <= target + target / 8;
            if fits && rects.iter().all(|&o| rect_gap(o, r) >= 12.0) {
                rects.push(r);
            }
        }
        let a = area(&rects) as f32 / cells as f32;
        if (0.34..=0.48).contains(&a) {
            return rects;
        }
        if area(&rects) > area(&best) {
            best = rects;
        }
    }
    best
}

fn paper_mask(rng: &mut impl Rng) -> Mask {
    let mut mask = Mask::default();
    for r in paper_rects(rng) {
        mask.rect([r[0] as f32, r[1] as f32, r[2] as f32, r[3] as f32]);
    }
    mask
}

/// A map of the paper's distribution for the setting. Goals are in the largest free component
/// (where most uniformly drawn starts are); with `Unreachable`, the second goal (in random
/// order) is sealed in a room or covered by an added rectangle.
pub fn paper(rng: &mut impl Rng, setting: Setting) -> Scene {
    for _ in 0..200 {
        if let Some(scene) = try_paper(rng, setting) {
            return scene;
        }
    }
    fallback_scene(setting)
}

fn try_paper(rng: &mut impl Rng, setting: Setting) -> Option<Scene> {
    let mut mask = paper_mask(rng);
    let map = mask.clone().into_map();
    let (big, _) = largest_component(&map)?;
    let first = sample_goal(rng, &map, Where::Component(big), &[])?;
    let mut goals = vec![first];
    match setting {
        Setting::Uni => return Some(Scene::new(map, goals)),
        Setting::Multi => {
            goals.push(sample_goal(rng, &map, Where::Component(big), &goals)?);
            return Some(Scene::new(map, goals));
        }
        Setting::Unreachable => {}
    }
    // The second goal starts as a regular goal, then gets sealed off.
    let second = sample_goal(rng, &map, Where::AnyFree, &goals)?;
    let room = rng.random_bool(0.5);
    if room {
        seal_with_room(rng, &mut mask, second);
    } else {
        cover_with_obstacle(rng, &mut mask, second, false);
    }
    goals.push(second);
    if rng.random_bool(0.5) {
        goals.swap(0, 1);
    }
    let scene = Scene::new(mask.into_map(), goals);
    check_unreachable(&scene, second, room).then_some(scene)
}

/// The unreachable setting's guarantee: exactly one goal reachable from the largest component,
/// and it (and a goal in a room) keep their clearance.
fn check_unreachable(scene: &Scene, sealed: [f32; 2], room: bool) -> bool {
    let Some((big, _)) = largest_component(&scene.map) else {
        return false;
    };
    let reachable = scene.goal_components().iter().filter(|c| **c == Some(big)).count();
    let clear = scene.goals.iter().all(|&g| (g == sealed && !room) || scene.map.has_clearance(g));
    let sealed_ok = if room { scene.map.goal_component(sealed) != Some(big) } else { scene.map.is_obstacle_at(sealed) };
    reachable == 1 && clear && sealed_ok
}

/// A fixed scene of the setting, used only if random generation keeps failing (it does not in
/// practice: this keeps the generator total).
fn fallback_scene(setting: Setting) -> Scene {
    let mut mask = Mask::default();
    mask.rect([24.0, 16.0, 16.0, 32.0]);
    let mut goals = vec![[12.5, 32.5]];
    match setting {
        Setting::Uni => {}
        Setting::Multi => goals.push([52.5, 32.5]),
        Setting::Unreachable => {
            mask.ring(46, 26, 58, 38, 1);
            goals.push([52.5, 32.5]);
        }
    }
    Scene::new(mask.into_map(), goals)
}

// ---------------------------------------------------------------------------------------------
// The rich distribution
// ---------------------------------------------------------------------------------------------

/// One kind of drawn element of a rich map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Element {
    PaperRect,
    SmallRect,
    Disc,
    Brush,
    LShape,
    UShape,
    Wall,
}

impl Element {
    const WEIGHTED: [(Element, u32); 7] = [
        (Element::PaperRect, 2),
        (Element::SmallRect, 2),
        (Element::Disc, 3),
        (Element::Brush, 4),
        (Element::LShape, 2),
        (Element::UShape, 2),
        (Element::Wall, 2),
    ];

    fn random(rng: &mut impl Rng) -> Element {
        let total: u32 = Self::WEIGHTED.iter().map(|w| w.1).sum();
        let mut k = rng.random_range(0..total);
        for (e, w) in Self::WEIGHTED {
            if k < w {
                return e;
            }
            k -= w;
        }
        Element::Disc
    }
}

/// Draw one element of the given kind at a random place.
pub fn draw_element(rng: &mut impl Rng, mask: &mut Mask, e: Element) {
    let m = SIZE as f32;
    match e {
        Element::PaperRect => {
            let (w, h) = (int(rng, 16, 38) as f32, int(rng, 16, 38) as f32);
            mask.rect([rng.random_range(0.0..m - w), rng.random_range(0.0..m - h), w, h]);
        }
        Element::SmallRect => {
            let (w, h) = (rng.random_range(5.0f32..16.0), rng.random_range(5.0f32..16.0));
            mask.rect([rng.random_range(-2.0..m - w + 2.0), rng.random_range(-2.0..m - h + 2.0), w, h]);
        }
        Element::Disc => {
            let r = rng.random_range(3.5f32..12.0);
            mask.disc([rng.random_range(0.0..m), rng.random_range(0.0..m)], r);
        }
        Element::Brush => brush_stroke(rng, mask),
        Element::LShape => l_shape(rng, mask),
        Element::UShape => u_shape(rng, mask),
        Element::Wall => wall_with_doors(rng, mask),
    }
}

/// How a freehand stroke is drawn: its radius, start, number and length of segments, and how
/// sharply it may turn between them (the sideways share added to the direction).
pub(crate) struct Stroke {
    pub radius: std::ops::Range<f32>,
    pub start: std::ops::Range<f32>,
    pub segments: (i32, i32),
    pub length: std::ops::Range<f32>,
    pub turn: f32,
}

/// The rich distribution's strokes: 2-6 segments of 5-16 px, radius 1.5-3 px.
const RICH_STROKE: Stroke = Stroke { radius: 1.5..3.0, start: 4.0..60.0, segments: (2, 6), length: 5.0..16.0, turn: 0.9 };

/// A freehand stroke of the rich distribution.
fn brush_stroke(rng: &mut impl Rng, mask: &mut Mask) {
    draw_stroke(rng, mask, &RICH_STROKE);
}

/// A freehand stroke: a random polyline drawn as capsules.
pub(crate) fn draw_stroke(rng: &mut impl Rng, mask: &mut Mask, s: &Stroke) {
    let r = rng.random_range(s.radius.clone());
    let mut p = [rng.random_range(s.start.clone()), rng.random_range(s.start.clone())];
    let mut d = unit_vector(rng);
    for _ in 0..int(rng, s.segments.0, s.segments.1) {
        let len = rng.random_range(s.length.clone());
        let q = [p[0] + len * d[0], p[1] + len * d[1]];
        mask.capsule(p, q, r);
        p = q;
        // Turn smoothly: add a sideways component and renormalise.
        let turn = rng.random_range(-s.turn..s.turn);
        let nd = [d[0] - turn * d[1], d[1] + turn * d[0]];
        let n = (nd[0] * nd[0] + nd[1] * nd[1]).sqrt();
        d = [nd[0] / n, nd[1] / n];
    }
}

/// Rect from two corners in any order.
fn rect_between(mask: &mut Mask, a: [f32; 2], b: [f32; 2]) {
    mask.rect([a[0].min(b[0]), a[1].min(b[1]), (a[0] - b[0]).abs(), (a[1] - b[1]).abs()]);
}

/// An L: two perpendicular bars 3-8 px thick sharing a corner, in a random orientation.
fn l_shape(rng: &mut impl Rng, mask: &mut Mask) {
    let t = int(rng, 3, 8) as f32;
    let (a, b) = (int(rng, 12, 34) as f32, int(rng, 12, 34) as f32);
    let c = [int(rng, 6, 58) as f32, int(rng, 6, 58) as f32];
    let sx = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let sy = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    rect_between(mask, c, [c[0] + sx * a, c[1] + sy * t]);
    rect_between(mask, c, [c[0] + sx * t, c[1] + sy * b]);
}

/// A U: a base bar and two arms, 2-6 px thick, opening in a random direction.
fn u_shape(rng: &mut impl Rng, mask: &mut Mask) {
    let t = int(rng, 2, 6) as f32;
    let (w, d) = (int(rng, 14, 32) as f32, int(rng, 12, 28) as f32);
    let c = [int(rng, 8, 56) as f32, int(rng, 8, 56) as f32];
    // Local frame: u along the base, v along the arms (towards the opening).
    let horizontal = rng.random_bool(0.5);
    let s = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let to_xy = |u: f32, v: f32| {
        if horizontal {
            [c[0] + u, c[1] + s * v]
        } else {
            [c[0] + s * v, c[1] + u]
        }
    };
    let h = w / 2.0;
    rect_between(mask, to_xy(-h, 0.0), to_xy(h, t));
    rect_between(mask, to_xy(-h, 0.0), to_xy(-h + t, d));
    rect_between(mask, to_xy(h - t, 0.0), to_xy(h, d));
}

/// A thin wall (1-2 px) across part or all of the map, with 1-3 doors of 4-8 px.
fn wall_with_doors(rng: &mut impl Rng, mask: &mut Mask) {
    let t = int(rng, 1, 2);
    let at = int(rng, 8, 56);
    let (start, end) = if rng.random_bool(0.5) {
        (0, SIZE as i32)
    } else {
        let len = int(rng, 24, 56);
        let s = int(rng, 0, SIZE as i32 - len);
        (s, s + len)
    };
    let doors: Vec<(i32, i32)> = (0..int(rng, 1, 3))
        .map(|_| {
            let w = int(rng, 4, 8);
            let s = int(rng, start, end - w);
            (s, s + w)
        })
        .collect();
    let vertical = rng.random_bool(0.5);
    for k in start..end {
        if doors.iter().any(|&(a, b)| k >= a && k < b) {
            continue;
        }
        for j in at..at + t {
            let (x, y) = if vertical { (j, k) } else { (k, j) };
            if (0..SIZE as i32).contains(&x) && (0..SIZE as i32).contains(&y) {
                mask.0[Grid::PAPER.idx(x as usize, y as usize)] = true;
            }
        }
    }
}

/// Clutter of random elements up to a random coverage in [0.08, 0.45].
fn rich_mask(rng: &mut impl Rng) -> Mask {
    let target = rng.random_range(0.08f32..0.45);
    let mut mask = Mask::default();
    for _ in 0..16 {
        if mask.coverage() >= target {
            break;
        }
        let mut next = mask.clone();
        let element = Element::random(rng);
        draw_element(rng, &mut next, element);
        if next.coverage() <= 0.46 {
            mask = next;
        }
    }
    mask
}

/// What a goal of a rich map is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum GoalKind {
    /// Free, in the largest component.
    Main,
    /// Free, in any component.
    AnyFree,
    /// Free, but enclosed by a closed room.
    Sealed,
    /// Inside an added obstacle.
    Covered,
}

fn goal_kind(rng: &mut impl Rng) -> GoalKind {
    match rng.random_range(0..100u32) {
        0..65 => GoalKind::Main,
        65..75 => GoalKind::AnyFree,
        75..90 => GoalKind::Sealed,
        _ => GoalKind::Covered,
    }
}

/// A rich map with `goals` goals (clamped to 1..=4). The first goal drawn is always free and
/// in the largest component; the others may be free elsewhere, sealed in a room, or covered.
/// Goal order is shuffled.
pub fn rich(rng: &mut impl Rng, goals: usize) -> Scene {
    let n = goals.clamp(1, 4);
    for _ in 0..200 {
        if let Some(scene) = try_rich(rng, n) {
            return scene;
        }
    }
    fallback_scene(Setting::Uni)
}

/// A rich map with a random number of goals (1..=4).
pub fn rich_random(rng: &mut impl Rng) -> Scene {
    let n = int(rng, 1, 4) as usize;
    rich(rng, n)
}

fn try_rich(rng: &mut impl Rng, n: usize) -> Option<Scene> {
    let mut mask = rich_mask(rng);
    let kinds: Vec<GoalKind> = std::iter::once(GoalKind::Main).chain((1..n).map(|_| goal_kind(rng))).collect();
    // First the goals that change the map (rooms, covers), then the free ones on the final map.
    let mut goals: Vec<[f32; 2]> = Vec::new();
    let mut special: Vec<([f32; 2], GoalKind)> = Vec::new();
    for &k in kinds.iter().filter(|k| matches!(k, GoalKind::Sealed | GoalKind::Covered)) {
        let g = if k == GoalKind::Sealed {
            let g = sample_goal(rng, &mask.clone().into_map(), Where::AnyFree, &goals)?;
            seal_with_room(rng, &mut mask, g);
            g
        } else {
            let g = sample_point(rng, &goals)?;
            cover_with_obstacle(rng, &mut mask, g, true);
            g
        };
        goals.push(g);
        special.push((g, k));
    }
    if mask.coverage() > RICH_MAX_COVERAGE {
        return None;
    }
    let map = mask.into_map();
    let (big, big_cells) = largest_component(&map)?;
    if big_cells < 300 {
        return None;
    }
    for &k in kinds.iter().filter(|k| matches!(k, GoalKind::Main | GoalKind::AnyFree)) {
        let place = if k == GoalKind::Main { Where::Component(big) } else { Where::AnyFree };
        goals.push(sample_goal(rng, &map, place, &goals)?);
    }
    let specials_ok = special.iter().all(|&(g, k)| match k {
        GoalKind::Sealed => map.has_clearance(g) && map.goal_component(g).is_some_and(|c| c != big),
        _ => map.is_obstacle_at(g),
    });
    if !specials_ok {
        return None;
    }
    shuffle(rng, &mut goals);
    Some(Scene { map, goals, starts: Starts::Anywhere })
}
