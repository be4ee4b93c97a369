//! The teaching views' numbers: a cross-section through a wall, the angle between two
//! fields, a run's history and its per-level snapshots.

use heatplan::app::inspect::{angle_error, summarise_angles};
use heatplan::app::session::Session;
use heatplan::learned::fields::FieldKind;
use heatplan::method::map::{Grid, Starts};
use heatplan::params::{CELLS, LEVELS};

/// A wall from top to bottom at x = 30..34 (sealing the right half), one goal on the left.
fn walled() -> Session {
    let mut s = Session::new();
    let g = Grid::PAPER;
    let mask = (0..CELLS).map(|c| (30..34).contains(&g.xy(c).0)).collect();
    s.set_map(mask, vec![[15.5, 32.5]], Starts::Rect([4.0, 4.0, 20.0, 56.0])).unwrap();
    s.compute().unwrap();
    s
}

#[test]
fn the_cross_section_drops_to_zero_behind_a_wall_and_the_gaussian_does_not() {
    let s = walled();
    for level in [3, 6, 10] {
        let p = s.cross_section(level, [5.5, 32.5], [60.5, 32.5], 111).unwrap();
        assert_eq!(p.distance.len(), 111);
        assert!((p.distance[110] - 55.0).abs() < 1e-4);
        let behind: Vec<usize> = (0..111).filter(|&k| p.distance[k] > 30.0).collect();
        assert!(behind.iter().all(|&k| p.insulator[k] == 0.0), "level {level}: heat behind the sealing wall");
        assert!(behind.iter().any(|&k| p.gaussian[k] > 0.0), "level {level}: the Gaussian kernel ignores the wall");
        assert!(p.obstacle.iter().any(|&o| o) && p.obstacle[0..40].iter().all(|&o| !o));
        let near = p.insulator[(10.0f32 / 0.5) as usize];
        assert!(near > 0.0, "level {level}: heat next to the goal");
    }
    assert!(s.cross_section(0, [0.0, 0.0], [1.0, 1.0], 10).unwrap_err().starts_with("level: must be 1..=10"));
    assert!(s.cross_section(1, [0.0, 0.0], [1.0, 1.0], 1).unwrap_err().starts_with("samples: must be in 2..=4096"));
    assert!(s.cross_section(1, [f32::NAN, 0.0], [1.0, 1.0], 10).unwrap_err().starts_with("a: non-finite"));
    // Points off the map are dropped, not clamped.
    assert!(s.cross_section(1, [-30.0, 32.0], [30.0, 32.0], 61).unwrap().distance.len() < 61);
}

#[test]
fn the_angle_error_is_zero_for_a_field_against_itself_and_large_for_the_gaussian_in_a_maze() {
    let mut s = Session::new();
    s.load_scenario(&std::fs::read("examples/maze.json").unwrap()).unwrap();
    let (same, sum) = s.compare(FieldKind::Exact, FieldKind::Exact, 5).unwrap();
    assert!(same.iter().all(|a| a.is_nan() || *a < 1e-2));
    assert!(sum.cells > 1000 && sum.mean < 1e-2);
    let (err, sum) = s.compare(FieldKind::Exact, FieldKind::Gaussian, 8).unwrap();
    assert_eq!(err.len(), CELLS);
    assert!(sum.mean > 45.0 && sum.within_30 < 0.6, "the Gaussian points through the maze's walls: {sum:?}");
    // Insulators are never compared.
    let ins = s.scene().map.insulators();
    assert!(err.iter().zip(ins).all(|(e, &i)| !i || e.is_nan()));
    // On an open map the two kernels agree away from the frame.
    let mut open = Session::new();
    open.set_map(vec![false; CELLS], vec![[32.5, 32.5]], Starts::Anywhere).unwrap();
    let (_, sum) = open.compare(FieldKind::Exact, FieldKind::Gaussian, 2).unwrap();
    assert!(sum.median < 5.0, "{sum:?}");
}

#[test]
fn angle_summary_of_known_angles() {
    let grid = Grid::PAPER;
    let mut a = heatplan::method::score::ScoreGrid::zeros(grid);
    let mut b = heatplan::method::score::ScoreGrid::zeros(grid);
    a.level_mut(0)[0] = [1.0, 0.0];
    b.level_mut(0)[0] = [0.0, 2.0];
    a.level_mut(0)[1] = [1.0, 1.0];
    b.level_mut(0)[1] = [-3.0, -3.0];
    let err = angle_error(&a, &b, 0, &vec![false; CELLS]);
    assert!((err[0] - 90.0).abs() < 1e-3 && (err[1] - 180.0).abs() < 1e-3 && err[2].is_nan());
    let s = summarise_angles(&err);
    assert_eq!((s.cells, s.within_30), (2, 0.0));
    assert!((s.mean - 135.0).abs() < 1e-3);
}

#[test]
fn the_history_and_the_level_snapshots_follow_the_run() {
    let mut s = walled();
    s.reset(300, 4).unwrap();
    assert_eq!(s.history().len(), 1, "the start is recorded");
    assert_eq!(s.history()[0].iterations, 0);
    assert!(s.snapshot(10).unwrap().is_none());
    // Uneven chunks across level boundaries.
    while !s.done() {
        s.step(37).unwrap();
    }
    let h = s.history();
    assert!(h.windows(2).all(|w| w[0].iterations < w[1].iterations));
    let last = h.last().unwrap();
    let c = s.counts();
    assert_eq!((last.reached, last.moving, last.collided, last.stranded), (c.reached, c.moving, c.collided, c.stranded));
    assert_eq!(last.per_goal, c.reached_per_goal);
    assert_eq!(last.iterations, s.total_iterations());
    assert!(last.reached >= 290, "{last:?}");
    for level in 1..=LEVELS {
        assert_eq!(s.snapshot(level).unwrap().unwrap().len(), 300, "level {level}");
    }
    assert_eq!(s.snapshot(1).unwrap().unwrap(), s.sampler().unwrap().positions(), "level 1 ends the run");
    assert_ne!(s.snapshot(10).unwrap(), s.snapshot(1).unwrap());
    assert!(s.snapshot(11).is_err());
}
