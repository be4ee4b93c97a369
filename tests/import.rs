//! Map import (`src/io/import/`): the real sample maps of `tests/data/maps/` import with their
//! known sizes, bad files give errors that name the file and the problem, no input panics a
//! parser, and resampling keeps what it promises.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use heatplan::io::import::{
    self, compare_resampled, crop, detect_format, load_path, parse_image, parse_movingai, parse_ros_yaml, resample, ros_occupancy,
    target_size, Format, ImportError, ImportOptions, Occupancy, Pool, Target, Unknown,
};
use proptest::prelude::*;

mod common;
use common::png_header;

fn maps() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/maps")
}

fn load(rel: &str) -> import::Imported {
    load_path(&maps().join(rel), &ImportOptions::default()).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// A fresh scratch folder for this test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("heatplan-import-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn err_of(path: &Path) -> String {
    match load_path(path, &ImportOptions::default()) {
        Ok(i) => panic!("{}: imported as {} x {}, expected an error", path.display(), i.occupancy.width, i.occupancy.height),
        Err(e) => e.to_string(),
    }
}

/// 4-connected free components: a label per cell (0 for obstacles) and their number.
fn components(o: &Occupancy) -> (Vec<u32>, u32) {
    let mut label = vec![0u32; o.width * o.height];
    let mut n = 0;
    for start in 0..label.len() {
        if o.obstacle[start] || label[start] != 0 {
            continue;
        }
        n += 1;
        label[start] = n;
        let mut stack = vec![start];
        while let Some(c) = stack.pop() {
            let (x, y) = (c % o.width, c / o.width);
            let mut visit = |nb: usize| {
                if !o.obstacle[nb] && label[nb] == 0 {
                    label[nb] = n;
                    stack.push(nb);
                }
            };
            if x > 0 {
                visit(c - 1);
            }
            if x + 1 < o.width {
                visit(c + 1);
            }
            if y > 0 {
                visit(c - o.width);
            }
            if y + 1 < o.height {
                visit(c + o.width);
            }
        }
    }
    (label, n)
}

// ---------------------------------------------------------------------------------------------
// The real maps

#[test]
fn every_sample_map_imports_with_its_known_size() {
    // (file, W, H, obstacle fraction range); sizes from tests/data/maps/README.md, fractions
    // measured (the benchmark's random map is 20% obstacles by construction).
    let cases = [
        ("den101d.map", 73, 41, 0.50..0.60),
        ("AR0204SR.map", 260, 294, 0.75..0.83),
        ("AR0307SR.map", 320, 267, 0.78..0.86),
        ("16room_000.map", 512, 512, 0.10..0.13),
        ("maze512-4-0.map", 512, 512, 0.18..0.22),
        ("maze512-8-0.map", 512, 512, 0.10..0.13),
        ("random512-20-0.map", 512, 512, 0.19..0.21),
    ];
    for (file, w, h, frac) in cases {
        let imp = load(file);
        let o = &imp.occupancy;
        assert_eq!((imp.format, o.width, o.height, o.cell_m), (Format::MovingAi, w, h, None), "{file}");
        assert_eq!(o.obstacle.len(), w * h);
        assert!(frac.contains(&o.obstacle_fraction()), "{file}: obstacle fraction {}", o.obstacle_fraction());
    }
}

#[test]
fn the_ros_warehouse_imports_with_its_resolution_and_unknown_space() {
    let imp = load("ros-small-warehouse/map.yaml");
    let o = &imp.occupancy;
    assert_eq!((imp.format, o.width, o.height, o.cell_m), (Format::Ros, 1536, 1504, Some(0.02)));
    assert_eq!(imp.origin, Some([-10.0, -20.24, 0.0]));
    // map_saver writes 0 (occupied), 254 (free) and 205 (unknown: p = 50/255 = 0.196..., just
    // above free_thresh 0.196); three quarters of the picture is unknown, outside the walls.
    assert_eq!(imp.unknown, 1_710_398);
    assert!((0.74..0.75).contains(&o.obstacle_fraction()), "{}", o.obstacle_fraction());
    let free = load_path(&maps().join("ros-small-warehouse/map.yaml"), &ImportOptions { unknown: Unknown::Free, ..Default::default() })
        .unwrap()
        .occupancy;
    assert_eq!(free.obstacles(), 14_173, "only the black pixels are walls when unknown counts as free");

    // 256 cells on the longer side: 256 x 251 cells of 0.12 m.
    let (w, h) = target_size(o, Target::Longest(256)).unwrap();
    assert_eq!((w, h), (256, 251));
    let small = resample(o, w, h, Pool::Any);
    assert!((small.cell_m.unwrap() - 0.12).abs() < 0.001, "{:?}", small.cell_m);
    assert!((0.74..0.78).contains(&small.obstacle_fraction()), "{}", small.obstacle_fraction());
    let closed = compare_resampled(o, &small);
    assert_eq!(closed.source_free, 1536 * 1504 - 1_710_398 - 14_173);
    assert!(closed.fraction > 0.0 && closed.fraction < 0.10, "any pooling closed {} of the free space", closed.fraction);
    // The same area at 0.1 m cells.
    assert_eq!(target_size(o, Target::CellM(0.1)).unwrap(), (307, 301));
    // ... and the free space is still one big room: the largest component holds most of it.
    let (label, n) = components(&small);
    let mut sizes = vec![0usize; n as usize + 1];
    label.iter().filter(|&&l| l > 0).for_each(|&l| sizes[l as usize] += 1);
    let free_cells = small.obstacle.iter().filter(|&&b| !b).count();
    assert!(*sizes.iter().max().unwrap() as f64 > 0.9 * free_cells as f64, "the warehouse floor broke up: {sizes:?}");
}

#[test]
fn the_warehouse_pgm_imports_fast() {
    let path = maps().join("ros-small-warehouse/map.yaml");
    let start = std::time::Instant::now();
    for _ in 0..5 {
        load_path(&path, &ImportOptions::default()).unwrap();
    }
    let each = start.elapsed() / 5;
    eprintln!("importing the 1536 x 1504 warehouse PGM (read, decode, classify): {:.1} ms", each.as_secs_f64() * 1e3);
    // About 10 ms in the release profile on this project's 2-core machine; the bound leaves
    // room for a loaded machine and the debug profile.
    assert!(each.as_secs_f64() < 2.0, "importing the 1536 x 1504 PGM took {each:?}");
}

#[test]
fn any_pooling_keeps_the_maze_walls_that_majority_loses() {
    let maze = load("maze512-4-0.map").occupancy;
    let any = resample(&maze, 128, 128, Pool::Any);
    let majority = resample(&maze, 128, 128, Pool::Majority);
    // Walls are 1 px thick: a majority of a 4 x 4 block is never wall, while any pooling keeps
    // every wall pixel under an obstacle cell.
    assert_eq!(majority.obstacles(), 0);
    for y in 0..512 {
        for x in 0..512 {
            if maze.at(x, y) {
                assert!(any.at(x / 4, y / 4), "wall pixel ({x}, {y}) lost");
            }
        }
    }
    // Some corridors stay open, separated by walls: free cells with an obstacle cell between
    // them on a row.
    let separated = (0..128).any(|y| (0..126).any(|x| !any.at(x, y) && any.at(x + 1, y) && !any.at(x + 2, y)));
    assert!(separated, "no wall between two open corridors at 128 x 128");
    assert!(compare_resampled(&maze, &any).fraction > 0.5, "4-px corridors at 4 px per cell mostly close");
    // ... and the comparison says so: any pooling opens no wall pixel, majority every one.
    assert_eq!(compare_resampled(&maze, &any).opened, 0);
    let lost = compare_resampled(&maze, &majority);
    assert_eq!((lost.opened, lost.opened_fraction), (maze.obstacles(), 1.0));
}

#[test]
fn any_pooling_opens_no_passage_through_a_wall() {
    // Two source components never merge: every free output cell lies over free pixels of one
    // source component, and neighbouring free cells over the same one.
    for file in ["random512-20-0.map", "16room_000.map", "AR0307SR.map", "den101d.map"] {
        let src = load(file).occupancy;
        let (src_label, _) = components(&src);
        for n in [32, 50, 128, 200] {
            let (w, h) = target_size(&src, Target::Longest(n)).unwrap();
            let out = resample(&src, w, h, Pool::Any);
            let (out_label, n_out) = components(&out);
            let mut seen = vec![0u32; n_out as usize + 1];
            for j in 0..h {
                for i in 0..w {
                    let l = out_label[j * w + i];
                    if l == 0 {
                        continue;
                    }
                    let (x, y) = (i * src.width / w, j * src.height / h);
                    let s = src_label[y * src.width + x];
                    assert!(s > 0, "{file} at {n}: free cell ({i}, {j}) over an obstacle pixel");
                    assert!(seen[l as usize] == 0 || seen[l as usize] == s, "{file} at {n}: output component {l} joins two rooms");
                    seen[l as usize] = s;
                }
            }
        }
    }
}

#[test]
fn crop_and_target_sizes() {
    let den = load("den101d.map").occupancy;
    let c = crop(&den, 10, 5, 30, 20).unwrap();
    assert_eq!((c.width, c.height), (30, 20));
    for y in 0..20 {
        for x in 0..30 {
            assert_eq!(c.at(x, y), den.at(x + 10, y + 5));
        }
    }
    assert_eq!(crop(&den, 0, 0, 73, 41).unwrap(), den);
    for (x, y, w, h) in [(60, 0, 20, 10), (0, 40, 5, 2), (0, 0, 0, 5), (usize::MAX, 0, 2, 2)] {
        let e = crop(&den, x, y, w, h).unwrap_err().to_string();
        assert!(e.starts_with("--crop: "), "{e}");
    }
    // Longest side with the aspect ratio kept, exact sizes, and their limits.
    assert_eq!(target_size(&den, Target::Longest(146)).unwrap(), (146, 82));
    assert_eq!(target_size(&den, Target::Cells(100, 20)).unwrap(), (100, 20));
    let e = target_size(&den, Target::Longest(600)).unwrap_err().to_string();
    assert_eq!(e, "--size: the map would be 600 x 337 cells; each side must be in 16..=512");
    let e = target_size(&den, Target::Longest(20)).unwrap_err().to_string();
    assert!(e.contains("20 x 11 cells"), "{e}");
    let e = target_size(&den, Target::CellM(0.5)).unwrap_err().to_string();
    assert!(e.starts_with("--cell-m: the map has no cell size in metres"), "{e}");
    let wh = Occupancy { width: 100, height: 80, obstacle: vec![false; 8000], cell_m: Some(0.05) };
    assert_eq!(target_size(&wh, Target::CellM(0.1)).unwrap(), (50, 40));
    assert!(target_size(&wh, Target::CellM(f32::NAN)).unwrap_err().to_string().starts_with("--cell-m: must be"));
    assert_eq!(target_size(&wh, Target::CellM(0.01)).unwrap(), (500, 400));
    assert!(target_size(&wh, Target::CellM(0.005)).unwrap_err().to_string().contains("1000 x 800"));
}

// ---------------------------------------------------------------------------------------------
// Bad files

#[test]
fn a_short_row_names_its_line() {
    let dir = scratch("short-row");
    let mut text = String::from("type octile\nheight 4\nwidth 64\nmap\n");
    for r in 0..4 {
        text.push_str(&".".repeat(if r == 2 { 60 } else { 64 }));
        text.push('\n');
    }
    let path = dir.join("room.map");
    std::fs::write(&path, &text).unwrap();
    let e = err_of(&path);
    assert_eq!(e, format!("{} line 7: row has 60 characters, the header says width 64", path.display()));
}

#[test]
fn movingai_errors_name_the_line() {
    let rows = |n: usize, w: usize| (0..n).map(|_| ".".repeat(w) + "\n").collect::<String>();
    let cases: Vec<(String, &str)> = vec![
        (format!("type octile\nheight 2\nwidth 3\nmap\n{}", rows(2, 4)), "room.map line 5: row has 4 characters, the header says width 3"),
        (
            format!("type octile\nheight 3\nwidth 3\nmap\n{}", rows(2, 3)),
            "room.map line 7: the file ends after 2 rows, the header says height 3",
        ),
        (format!("type octile\nheight 2\nwidth 3\nmap\n{}...\n", rows(2, 3)), "room.map line 7: more rows than the header's height 2"),
        (format!("type octile\nwidth 3\nmap\n{}", rows(2, 3)), "room.map line 3: the header has no \"height\" line before \"map\""),
        (format!("height 2\nwidth 3\nmap\n{}", rows(2, 3)), "room.map line 3: the header has no \"type\" line before \"map\""),
        ("type octile\nheight 2\nwidth 3\n".to_string(), "room.map line 4: the file ends before the header's \"map\" line"),
        ("type octile\nheight 2\nwidth 3\nmap\n..x\n...\n".to_string(), "room.map line 5: column 3: unknown character 'x'"),
        ("type octile\nheight 9000\nwidth 3\nmap\n".to_string(), "room.map line 2: height 9000 is larger than 8192"),
        ("type octile\nheight -1\nwidth 3\nmap\n".to_string(), "room.map line 2: height must be a whole number in 1..=8192, got \"-1\""),
        ("type octile\nheight 0\nwidth 3\nmap\n".to_string(), "room.map line 2: height must be a whole number"),
        ("tipe octile\n".to_string(), "room.map line 1: expected a header line"),
        (String::new(), "room.map line 2: the file ends before"),
    ];
    for (text, want) in cases {
        let e = parse_movingai("room.map", text.as_bytes()).unwrap_err().to_string();
        assert!(e.starts_with(want), "got {e:?}, want {want:?}");
    }
    // Windows line ends, trailing blank lines and every passable/blocked character are fine.
    let ok = parse_movingai("ok.map", b"type octile\r\nheight 2\r\nwidth 4\r\nmap\r\n.GS@\r\nOTW.\r\n\r\n").unwrap();
    assert_eq!(ok.obstacle, [false, false, false, true, true, true, true, false]);
}

#[test]
fn a_pgm_with_a_wrong_header_is_not_an_image() {
    let dir = scratch("bad-pgm");
    let cases: [(&str, &[u8]); 3] = [("x.pgm", b"P5\n12 abc\n255\n\0\0\0"), ("y.pgm", b"P5 4 4 255\n\0\0"), ("z.pgm", b"Q5\n4 4\n255\n")];
    for (name, bytes) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let e = err_of(&path);
        assert!(e.starts_with(&format!("{}: not a PGM/PNG/JPEG image: ", path.display())), "{e}");
    }
    // The same through a ROS YAML: the message names the image.
    std::fs::write(dir.join("map.yaml"), "image: x.pgm\nresolution: 0.05\n").unwrap();
    let e = err_of(&dir.join("map.yaml"));
    assert!(e.starts_with(&format!("{}: not a PGM/PNG/JPEG image: ", dir.join("x.pgm").display())), "{e}");
}

#[test]
fn a_yaml_pointing_nowhere_says_so() {
    let dir = scratch("nowhere");
    let path = dir.join("map.yaml");
    std::fs::write(&path, "image: nowhere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n").unwrap();
    assert_eq!(err_of(&path), format!("{}: field \"image\": points to \"nowhere.pgm\", which does not exist", path.display()));
    // The real collection has one: map_rotated.yaml names a PNG that is not there.
    let real = maps().join("ros-small-warehouse/map_rotated.yaml");
    assert_eq!(err_of(&real), format!("{}: field \"image\": points to \"map_rotated.png\", which does not exist", real.display()));
    // A folder is not an image either.
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::write(&path, "image: sub\nresolution: 0.05\n").unwrap();
    assert!(err_of(&path).ends_with("field \"image\": points to \"sub\", which is not a file"));
}

#[test]
fn ros_yaml_field_errors() {
    let cases = [
        ("resolution: 0.05\n", "m.yaml: field \"image\": missing"),
        ("image: 5\nresolution: 0.05\n", "m.yaml: field \"image\": expected a file name, got 5"),
        ("image: a.pgm\n", "m.yaml: field \"resolution\": missing"),
        ("image: a.pgm\nresolution: fast\n", "m.yaml: field \"resolution\": expected a number, got \"fast\""),
        ("image: a.pgm\nresolution: -0.05\n", "m.yaml: field \"resolution\": must be positive"),
        ("image: a.pgm\nresolution: .nan\n", "m.yaml: field \"resolution\": expected a finite number"),
        ("image: a.pgm\nresolution: 0.05\nnegate: 2\n", "m.yaml: field \"negate\": expected 0 or 1, got 2"),
        ("image: a.pgm\nresolution: 0.05\noccupied_thresh: 1.5\n", "m.yaml: field \"occupied_thresh\": must be in 0..=1, got 1.5"),
        ("image: a.pgm\nresolution: 0.05\nfree_thresh: 0.9\n", "m.yaml: field \"free_thresh\": 0.9 is above occupied_thresh 0.65"),
        ("image: a.pgm\nresolution: 0.05\norigin: 3\n", "m.yaml: field \"origin\": expected [x, y, yaw], got 3"),
        ("image: a.pgm\nresolution: 0.05\nmode: fancy\n", "m.yaml: field \"mode\": expected trinary, scale or raw, got \"fancy\""),
        ("image: [a.pgm\n", "m.yaml: not a YAML file: line "),
        ("- just\n- a list\n", "m.yaml: not a YAML file: expected a map of fields"),
        ("", "m.yaml: not a YAML file: expected a map of fields"),
    ];
    for (text, want) in cases {
        let e = parse_ros_yaml("m.yaml", text.as_bytes()).unwrap_err().to_string();
        assert!(e.starts_with(want), "got {e:?}, want {want:?}");
    }
    let y = parse_ros_yaml("m.yaml", b"image: a.pgm\nresolution: 1\nnegate: true\nextra: [1, 2]\n").unwrap();
    assert_eq!((y.image.as_str(), y.resolution, y.negate, y.occupied_thresh, y.free_thresh), ("a.pgm", 1.0, true, 0.65, 0.196));
}

#[test]
fn a_huge_image_is_refused_before_decoding() {
    let dir = scratch("huge");
    for (name, bytes) in [
        ("huge.png", png_header(10_000, 10_000, false)),
        ("huge2.png", png_header(10_000, 10_000, true)),
        ("wide.png", png_header(9000, 16, true)),
        ("huge.pgm", b"P5\n10000 10000\n255\n".to_vec()),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, &bytes).unwrap();
        let e = err_of(&path);
        let size = if name == "wide.png" { "9000 x 16" } else { "10000 x 10000" };
        assert_eq!(e, format!("{}: {size} px is too large to import (at most 8192 px a side and 64 M pixels)", path.display()));
    }
    // A YAML naming a huge image names the image.
    std::fs::write(dir.join("map.yaml"), "image: huge.pgm\nresolution: 0.05\n").unwrap();
    assert!(err_of(&dir.join("map.yaml")).starts_with(&format!("{}: 10000 x 10000 px is too large", dir.join("huge.pgm").display())));
}

#[test]
fn unknown_formats_and_missing_files() {
    let dir = scratch("formats");
    let path = dir.join("notes.txt");
    std::fs::write(&path, "hello\n").unwrap();
    assert!(err_of(&path).ends_with("cannot tell the format (not a PNG/JPEG/PGM image, a Moving AI .map or a ROS map YAML); give --format"));
    assert!(err_of(&dir.join("missing.map")).starts_with(&format!("{}: cannot read: ", dir.join("missing.map").display())));
    // Content wins over a misleading extension; the extension decides for broken content.
    assert_eq!(detect_format("a.yaml", &png_header(4, 4, true)).unwrap(), Format::Image);
    assert_eq!(detect_format("a.txt", b"type octile\nheight 1\n").unwrap(), Format::MovingAi);
    assert_eq!(detect_format("a.map", b"garbage").unwrap(), Format::MovingAi);
    assert_eq!(detect_format("a.YML", b"garbage").unwrap(), Format::Ros);
    assert_eq!(detect_format("a.jpg", b"garbage").unwrap(), Format::Image);
    assert_eq!(detect_format("a", b"# a map\nimage: m.pgm\n").unwrap(), Format::Ros);
    for (s, f) in [("auto", Format::Auto), ("ros", Format::Ros), ("movingai", Format::MovingAi), ("image", Format::Image)] {
        assert_eq!(s.parse::<Format>().unwrap(), f);
        assert_eq!(f.name(), s);
    }
    assert!("png".parse::<Format>().is_err());
    assert_eq!("majority".parse::<Pool>().unwrap(), Pool::Majority);
    assert_eq!("free".parse::<Unknown>().unwrap(), Unknown::Free);
}

// ---------------------------------------------------------------------------------------------
// Images and ROS pixel rules

fn encode(img: image::DynamicImage, format: image::ImageFormat) -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    img.write_to(&mut out, format).unwrap();
    out.into_inner()
}

#[test]
fn plain_images_threshold_their_luminance() {
    let gray = image::GrayImage::from_raw(4, 1, vec![0, 100, 160, 255]).unwrap();
    let png = encode(gray.clone().into(), image::ImageFormat::Png);
    assert_eq!(parse_image("g.png", &png, 0.5, false).unwrap().obstacle, [true, true, false, false]);
    assert_eq!(parse_image("g.png", &png, 0.5, true).unwrap().obstacle, [false, false, true, true]);
    assert_eq!(parse_image("g.png", &png, 0.0, false).unwrap().obstacles(), 0);
    assert!(parse_image("g.png", &png, 1.5, false).unwrap_err().to_string().starts_with("--threshold: must be in 0..=1"));
    // Colour by luminance: pure blue is dark (0.07), pure green light (0.72).
    let rgb = image::RgbImage::from_raw(2, 1, vec![0, 0, 255, 0, 255, 0]).unwrap();
    assert_eq!(parse_image("c.png", &encode(rgb.into(), image::ImageFormat::Png), 0.5, false).unwrap().obstacle, [true, false]);
    // Transparent pixels are composited over white: free.
    let rgba = image::RgbaImage::from_raw(2, 1, vec![0, 0, 0, 0, 0, 0, 0, 255]).unwrap();
    assert_eq!(parse_image("a.png", &encode(rgba.into(), image::ImageFormat::Png), 0.5, false).unwrap().obstacle, [false, true]);
    // JPEG and PGM, through load_path and format detection.
    let dir = scratch("images");
    let big = image::GrayImage::from_fn(32, 24, |x, _| image::Luma([if x < 16 { 0 } else { 255 }]));
    std::fs::write(dir.join("a.jpg"), encode(big.clone().into(), image::ImageFormat::Jpeg)).unwrap();
    std::fs::write(dir.join("a.pgm"), encode(big.into(), image::ImageFormat::Pnm)).unwrap();
    for name in ["a.jpg", "a.pgm"] {
        let imp = load_path(&dir.join(name), &ImportOptions::default()).unwrap();
        assert_eq!((imp.format, imp.occupancy.width, imp.occupancy.height), (Format::Image, 32, 24));
        assert!((0..24).all(|y| imp.occupancy.at(2, y) && !imp.occupancy.at(29, y)), "{name}");
    }
}

#[test]
fn ros_pixels_follow_map_server() {
    let pgm = encode(image::GrayImage::from_raw(5, 1, vec![0, 100, 205, 230, 254]).unwrap().into(), image::ImageFormat::Pnm);
    let yaml = |extra: &str| parse_ros_yaml("m.yaml", format!("image: m.pgm\nresolution: 0.05\n{extra}").as_bytes()).unwrap();
    // p = (255 - v) / 255: 1.0 and 0.61 (unknown), 0.196 (unknown, above 0.196), 0.098 and 0.004 free.
    let imp = ros_occupancy(&yaml(""), "m.pgm", &pgm, Unknown::Obstacle).unwrap();
    assert_eq!((imp.occupancy.obstacle.as_slice(), imp.unknown), ([true, true, true, false, false].as_slice(), 2));
    let imp = ros_occupancy(&yaml(""), "m.pgm", &pgm, Unknown::Free).unwrap();
    assert_eq!(imp.occupancy.obstacle, [true, false, false, false, false]);
    // negate: p = v / 255.
    let imp = ros_occupancy(&yaml("negate: 1\n"), "m.pgm", &pgm, Unknown::Free).unwrap();
    assert_eq!(imp.occupancy.obstacle, [false, false, true, true, true]);
    // raw: v is the occupancy in percent, above 100 unknown.
    let imp = ros_occupancy(&yaml("mode: raw\n"), "m.pgm", &pgm, Unknown::Free).unwrap();
    assert_eq!((imp.occupancy.obstacle.as_slice(), imp.unknown), ([false, true, false, false, false].as_slice(), 3));
    assert_eq!(imp.occupancy.cell_m, Some(0.05));
}

// ---------------------------------------------------------------------------------------------
// Properties

fn occupancy() -> impl Strategy<Value = Occupancy> {
    (1usize..70, 1usize..70, 0.0f64..1.0).prop_flat_map(|(w, h, p)| {
        proptest::collection::vec(proptest::bool::weighted(p), w * h).prop_map(move |obstacle| Occupancy {
            width: w,
            height: h,
            obstacle,
            cell_m: Some(0.05),
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn no_parser_panics_on_any_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = parse_movingai("f.map", &bytes);
        let _ = parse_ros_yaml("f.yaml", &bytes);
        let _ = parse_image("f.png", &bytes, 0.5, false);
        let _ = parse_image("f.pgm", &bytes, 0.5, true);
        let _ = parse_image("f", &bytes, 0.5, false);
        let _ = detect_format("f", &bytes);
        let yaml = parse_ros_yaml("m.yaml", b"image: m.pgm\nresolution: 0.05\n").unwrap();
        let _ = ros_occupancy(&yaml, "m.pgm", &bytes, Unknown::Obstacle);
    }

    #[test]
    fn no_parser_panics_on_damaged_files(
        kind in 0usize..4,
        cuts in proptest::collection::vec((any::<proptest::sample::Index>(), any::<u8>()), 0..8),
        keep in any::<proptest::sample::Index>(),
    ) {
        let good: Vec<u8> = match kind {
            0 => b"type octile\nheight 3\nwidth 4\nmap\n..@.\nG.TW\n.SO.\n".to_vec(),
            1 => b"image: m.pgm\nresolution: 0.050000\norigin: [-1.0, 2.5, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n".to_vec(),
            2 => encode(image::GrayImage::from_fn(9, 7, |x, y| image::Luma([(x * 30 + y * 7) as u8])).into(), image::ImageFormat::Png),
            _ => encode(image::GrayImage::from_fn(9, 7, |x, y| image::Luma([(x * 30 + y * 7) as u8])).into(), image::ImageFormat::Pnm),
        };
        let mut bytes = good.clone();
        for (at, b) in cuts {
            let i = at.index(bytes.len());
            bytes[i] = b;
        }
        bytes.truncate(keep.index(bytes.len() + 1));
        match kind {
            0 => { let _ = parse_movingai("f.map", &bytes); }
            1 => { let _ = parse_ros_yaml("f.yaml", &bytes); }
            _ => { let _ = parse_image("f.png", &bytes, 0.5, false); let _ = import::image_dimensions("f.pgm", &bytes); }
        }
    }

    #[test]
    fn any_pooling_never_loses_an_obstacle(src in occupancy(), ow in 1usize..90, oh in 1usize..90) {
        let out = resample(&src, ow, oh, Pool::Any);
        prop_assert_eq!((out.width, out.height, out.obstacle.len()), (ow, oh, ow * oh));
        for y in 0..src.height {
            for x in 0..src.width {
                if src.at(x, y) {
                    // The cell whose area holds the pixel's centre.
                    let (i, j) = ((2 * x + 1) * ow / (2 * src.width), (2 * y + 1) * oh / (2 * src.height));
                    prop_assert!(out.at(i, j), "source obstacle ({}, {}) not under obstacle cell ({}, {})", x, y, i, j);
                }
            }
        }
        // So any pooling closes exactly the free pixels it pools with obstacles, never opens any,
        // and has at least the other rules' obstacles.
        let change = compare_resampled(&src, &out);
        prop_assert!(change.fraction >= 0.0);
        prop_assert_eq!(change.opened, 0);
        prop_assert_eq!(change.source_obstacles, src.obstacles());
        for pool in [Pool::Majority, Pool::Nearest] {
            let other = resample(&src, ow, oh, pool);
            prop_assert!(other.obstacle.iter().zip(&out.obstacle).all(|(&o, &a)| a || !o), "{:?} has an obstacle that any lacks", pool);
        }
    }

    #[test]
    fn resampling_to_the_same_size_is_the_identity(src in occupancy()) {
        for pool in [Pool::Any, Pool::Majority, Pool::Nearest] {
            let out = resample(&src, src.width, src.height, pool);
            prop_assert_eq!(&out, &src);
            let change = compare_resampled(&src, &out);
            prop_assert_eq!((change.closed, change.opened), (0, 0));
        }
    }

    #[test]
    fn crop_then_resample_never_panics(src in occupancy(), x in 0usize..80, y in 0usize..80, w in 0usize..80, h in 0usize..80, n in 0usize..600) {
        if let Ok(c) = crop(&src, x, y, w, h) {
            prop_assert_eq!((c.width, c.height), (w, h));
            if let Ok((ow, oh)) = target_size(&c, Target::Longest(n)) {
                prop_assert!((16..=512).contains(&ow) && (16..=512).contains(&oh));
                let _ = resample(&c, ow, oh, Pool::Majority);
            }
        }
        let _ = target_size(&src, Target::CellM(n as f32 / 100.0));
    }
}

#[test]
fn inconsistent_grids_do_not_panic() {
    let bad = Occupancy { width: 10, height: 10, obstacle: vec![true; 7], cell_m: None };
    let out = resample(&bad, 20, 20, Pool::Any);
    assert_eq!(out.obstacle.len(), 400);
    assert_eq!(compare_resampled(&bad, &out).source_free, 0);
    assert!(crop(&bad, 0, 0, 2, 2).is_err());
    assert_eq!(resample(&bad, 0, 5, Pool::Nearest).obstacle.len(), 0);
    let _ = ImportError::Io { file: "f".into(), message: "m".into() }.to_string();
}

/// Nine lists of nine aliases of the list before: 474 bytes that a loader expanding aliases
/// turns into 9^9 (387 million) strings.
fn billion_laughs() -> String {
    let mut lines = vec![r#"a0: &a0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]"#.to_string()];
    for i in 1..9 {
        let refs = vec![format!("*a{}", i - 1); 9].join(",");
        lines.push(format!("a{i}: &a{i} [{refs}]"));
    }
    lines.extend(["image: map.pgm".to_string(), "resolution: 0.05".to_string(), "origin: *a8".to_string()]);
    lines.join("\n") + "\n"
}

#[test]
fn a_yaml_of_nested_aliases_is_refused_at_once() {
    let yaml = billion_laughs();
    assert!(yaml.len() < 1024);
    let start = std::time::Instant::now();
    let e = parse_ros_yaml("laughs.yaml", yaml.as_bytes()).unwrap_err().to_string();
    assert!(start.elapsed() < std::time::Duration::from_secs(1), "took {:?}", start.elapsed());
    assert_eq!(
        e,
        "laughs.yaml: not a YAML file: line 2 column 10: an alias (*name); a map YAML does not use aliases, and they are not read"
    );
    // A plain anchor is harmless, but the alias that uses it is refused all the same.
    let one = "base: &b 0.05\nimage: map.pgm\nresolution: *b\n";
    assert!(parse_ros_yaml("one.yaml", one.as_bytes()).unwrap_err().to_string().contains("an alias"));
}

#[test]
fn a_yaml_nested_too_deep_or_with_too_many_values_names_the_limit() {
    use heatplan::params::{MAX_YAML_DEPTH, MAX_YAML_EVENTS};
    let deep = format!("image: map.pgm\nresolution: 0.05\nx: {}{}\n", "[".repeat(MAX_YAML_DEPTH + 1), "]".repeat(MAX_YAML_DEPTH + 1));
    let e = parse_ros_yaml("deep.yaml", deep.as_bytes()).unwrap_err().to_string();
    assert!(e.contains(&format!("nested deeper than {MAX_YAML_DEPTH} levels (params::MAX_YAML_DEPTH)")), "{e}");
    let many = format!("image: map.pgm\nresolution: 0.05\nx: [{}]\n", vec!["1"; MAX_YAML_EVENTS].join(","));
    let e = parse_ros_yaml("many.yaml", many.as_bytes()).unwrap_err().to_string();
    assert!(e.contains(&format!("more than {MAX_YAML_EVENTS} values (params::MAX_YAML_EVENTS)")), "{e}");
    // The real map_server files stay well inside both limits.
    let ok = "image: map.pgm\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    assert_eq!(parse_ros_yaml("ok.yaml", ok.as_bytes()).unwrap().origin, [-1.0, -2.0, 0.0]);
}

#[test]
fn an_oversized_file_is_refused_naming_the_limit() {
    use heatplan::params::MAX_MAP_YAML_BYTES;
    let dir = scratch("oversized");
    let yaml = dir.join("big.yaml");
    let mut text = "image: map.pgm\nresolution: 0.05\n".to_string();
    text.push_str(&"# padding\n".repeat(MAX_MAP_YAML_BYTES as usize / 10 + 1));
    std::fs::write(&yaml, &text).unwrap();
    assert_eq!(
        err_of(&yaml),
        format!(
            "{}: larger than {MAX_MAP_YAML_BYTES} bytes, too large to import (the limit is params::MAX_MAP_YAML_BYTES)",
            yaml.display()
        )
    );
    // A device that never ends is read only up to the limit, then refused.
    #[cfg(unix)]
    {
        let opts = ImportOptions { format: Format::Ros, ..ImportOptions::default() };
        let start = std::time::Instant::now();
        let e = load_path(Path::new("/dev/zero"), &opts).unwrap_err().to_string();
        assert!(e.contains("too large to import (the limit is params::MAX_MAP_YAML_BYTES)"), "{e}");
        assert!(start.elapsed() < std::time::Duration::from_secs(2));
    }
}
