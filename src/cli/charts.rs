//! Bar charts of the paper's Table 1 (Fig. 4): success rate and KL per method and setting.
//!
//! [`fig4`] draws two panels side by side, (a) success rate and (b) signed KL, with one bar
//! group per setting (in the order first seen) and one colour per method (order first seen),
//! 95% CI error bars, and the paper's Table 1 value as a black diamond on the bar of each
//! method the paper reports. The same drawing is written as PNG and as SVG.

use plotters::coord::combinators::BindKeyPoints;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// One bar group entry: a method on a setting.
#[derive(Clone, Debug)]
pub struct ChartRow {
    /// e.g. "BC", "Gaussian", "Gaussian + RRT*", "heat (learned)", "heat (exact)".
    pub method: String,
    /// "uni", "multi", "unreachable".
    pub setting: String,
    /// Percent 0..100 (None: not defined, no bar is drawn).
    pub success: Option<f64>,
    /// Half-width of the 95% CI, percent.
    pub success_ci: Option<f64>,
    /// Signed KL (our estimator: floor about -6.48 = all particles on goals, ceiling about
    /// +23.03 = none near).
    pub kl: f64,
    /// Half-width of the 95% CI of `kl`.
    pub kl_ci: f64,
    /// The paper's Table 1 value, if the paper has this method.
    pub paper_success: Option<f64>,
    /// The paper's value converted to our signed scale.
    pub paper_kl: Option<f64>,
}

/// Pixel size of the PNG (the SVG uses the same size).
const SIZE: (u32, u32) = (1400, 560);
/// Distinguishable colours (Tableau 10), cycled if there are more methods.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
];
/// Units of the x axis per setting group (integer coordinates, so the group labels can sit at
/// the group centres).
const UNIT: i32 = 1000;
const CI_COLOR: RGBColor = RGBColor(50, 50, 50);

/// Draw Fig. 4: (a) success rate, (b) KL, grouped by setting, one colour per method, with
/// 95% CI error bars and the paper's value as a black diamond. Writes `png` and `svg`.
pub fn fig4(rows: &[ChartRow], png: &Path, svg: &Path) -> Result<(), String> {
    if rows.is_empty() {
        return Err("fig4: no rows to chart".into());
    }
    draw(BitMapBackend::new(png, SIZE).into_drawing_area(), rows).map_err(|e| format!("{}: {e}", png.display()))?;
    draw(SVGBackend::new(svg, SIZE).into_drawing_area(), rows).map_err(|e| format!("{}: {e}", svg.display()))
}

/// The distinct values of `key` in the order first seen.
fn first_seen<'a>(rows: &'a [ChartRow], key: impl Fn(&'a ChartRow) -> &'a str) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for r in rows {
        if !out.contains(&key(r)) {
            out.push(key(r));
        }
    }
    out
}

/// One bar to draw: its value, CI half-width and the paper's value (all in axis units).
struct Bar {
    value: Option<f64>,
    ci: f64,
    paper: Option<f64>,
}

/// The paper's marker: a black diamond with a thin white rim, centred on `$c` (any coordinate).
macro_rules! diamond {
    ($c:expr, $r:expr) => {{
        let r: i32 = $r;
        EmptyElement::at($c)
            + Polygon::new(vec![(0, -r - 2), (r + 2, 0), (0, r + 2), (-r - 2, 0)], WHITE.filled())
            + Polygon::new(vec![(0, -r), (r, 0), (0, r), (-r, 0)], BLACK.filled())
    }};
}

/// The whole figure on any backend.
fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, rows: &[ChartRow]) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let methods = first_seen(rows, |r| r.method.as_str());
    let settings = first_seen(rows, |r| r.setting.as_str());
    root.fill(&WHITE).map_err(err)?;
    let font = TextStyle::from(("sans-serif", 17).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let lines = legend_lines(&root, &methods, &font);
    let (legend, body) = root.split_vertically(20 + LEG_LINE * lines.len() as i32);
    draw_legend(&legend, &lines, &font).map_err(err)?;
    let (left, right) = body.split_horizontally(SIZE.0 / 2);

    let place = |r: &ChartRow| {
        let s = settings.iter().position(|&s| s == r.setting).unwrap_or(0);
        let m = methods.iter().position(|&m| m == r.method).unwrap_or(0);
        (s, m)
    };
    let success: Vec<_> =
        rows.iter().map(|r| (place(r), Bar { value: r.success, ci: r.success_ci.unwrap_or(0.0), paper: r.paper_success })).collect();
    let kl: Vec<_> = rows.iter().map(|r| (place(r), Bar { value: Some(r.kl), ci: r.kl_ci, paper: r.paper_kl })).collect();

    let top = |bars: &[((usize, usize), Bar)]| {
        bars.iter()
            .flat_map(|(_, b)| [b.value.map(|v| v + b.ci.abs()), b.paper])
            .flatten()
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let bottom =
        kl.iter().flat_map(|(_, b)| [b.value.map(|v| v - b.ci.abs()), b.paper]).flatten().filter(|v| v.is_finite()).fold(-7.0, f64::min);
    let s_hi = top(&success).max(100.0) + 6.0;
    let k_hi = top(&kl).max(1.0);
    let k_range = (bottom - 0.5, k_hi + 0.06 * (k_hi - bottom));

    panel(&left, "(a) success rate (%)", "success rate (%)", &settings, methods.len(), (0.0, s_hi), &success, true).map_err(err)?;
    panel(&right, "(b) KL divergence (lower is better)", "signed KL", &settings, methods.len(), k_range, &kl, false).map_err(err)?;
    root.present().map_err(err)
}

/// Legend metrics: swatch width, swatch-text gap, gap between entries, line height.
const LEG_SWATCH: i32 = 22;
const LEG_GAP: i32 = 8;
const LEG_PAD: i32 = 30;
const LEG_LINE: i32 = 26;

/// The legend entries (method index, or None for the paper's marker) with their text width,
/// broken into centred lines that fit `width` pixels.
fn legend_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    methods: &[&str],
    font: &TextStyle,
) -> Vec<Vec<(Option<usize>, String, i32)>> {
    let width = area.dim_in_pixel().0 as i32 - 40;
    let entries = methods.iter().enumerate().map(|(i, m)| (Some(i), m.to_string())).chain([(None, "paper (Table 1)".to_string())]);
    let mut lines: Vec<Vec<(Option<usize>, String, i32)>> = vec![Vec::new()];
    let mut used = 0;
    for (i, t) in entries {
        let w = area.estimate_text_size(&t, font).map_or(9 * t.len() as i32, |s| s.0 as i32);
        let need = LEG_SWATCH + LEG_GAP + w;
        if used > 0 && used + LEG_PAD + need > width {
            lines.push(Vec::new());
            used = 0;
        }
        used += if used > 0 { LEG_PAD } else { 0 } + need;
        lines.last_mut().expect("a line").push((i, t, w));
    }
    lines
}

/// The legend strip: one swatch per method, then the paper's marker, in centred lines.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[Vec<(Option<usize>, String, i32)>],
    font: &TextStyle,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for (l, line) in lines.iter().enumerate() {
        let total: i32 = line.iter().map(|e| LEG_SWATCH + LEG_GAP + e.2 + LEG_PAD).sum::<i32>() - LEG_PAD;
        let mut x = (area.dim_in_pixel().0 as i32 - total).max(0) / 2;
        let y = 22 + l as i32 * LEG_LINE;
        for (i, text, w) in line {
            match i {
                Some(i) => area.draw(&Rectangle::new([(x, y - 7), (x + LEG_SWATCH, y + 7)], PALETTE[i % PALETTE.len()].filled()))?,
                None => area.draw(&diamond!((x + LEG_SWATCH / 2, y), 7))?,
            }
            area.draw(&Text::new(text.as_str(), (x + LEG_SWATCH + LEG_GAP, y), font.clone()))?;
            x += LEG_SWATCH + LEG_GAP + w + LEG_PAD;
        }
    }
    Ok(())
}

/// One panel: bar groups per setting, CI whiskers, paper diamonds; zero line if the range
/// crosses zero. `note_missing` writes "n/a" where a bar is undefined.
#[allow(clippy::too_many_arguments)]
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    y_desc: &str,
    settings: &[&str],
    n_methods: usize,
    (lo, hi): (f64, f64),
    bars: &[((usize, usize), Bar)],
    note_missing: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let ng = settings.len() as i32 * UNIT;
    let centres: Vec<i32> = (0..settings.len() as i32).map(|g| g * UNIT + UNIT / 2).collect();
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(34)
        .y_label_area_size(62)
        .build_cartesian_2d((0..ng).with_key_points(centres), lo..hi)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(225, 225, 225))
        .x_label_formatter(&|v| settings.get((*v / UNIT).max(0) as usize).map_or(String::new(), |s| s.to_string()))
        .x_label_style(("sans-serif", 18))
        .y_label_style(("sans-serif", 15))
        .y_labels(10)
        .y_label_formatter(&|v| {
            if v.fract().abs() < 1e-9 {
                format!("{v:.0}")
            } else {
                format!("{v:.1}")
            }
        })
        .y_desc(y_desc)
        .axis_desc_style(("sans-serif", 16))
        .draw()?;

    let slot = UNIT as f64 * 0.8 / n_methods.max(1) as f64;
    let span = |g: usize, m: usize| {
        let x0 = (g as f64 + 0.1) * UNIT as f64 + m as f64 * slot;
        let at = |f: f64| (x0 + f * slot).round() as i32;
        (at(0.06), at(0.94), at(0.5))
    };
    if lo < 0.0 && hi > 0.0 {
        chart.draw_series(std::iter::once(PathElement::new(vec![(0, 0.0), (ng, 0.0)], BLACK.stroke_width(1))))?;
    }
    // Bars first, then whiskers and diamonds on top of every bar.
    for &((g, m), ref b) in bars {
        let (x0, x1, xc) = span(g, m);
        let color = PALETTE[m % PALETTE.len()];
        match b.value.filter(|v| v.is_finite()) {
            Some(v) => {
                let base = 0.0f64.clamp(lo, hi);
                chart.draw_series(std::iter::once(Rectangle::new([(x0, base), (x1, v.clamp(lo, hi))], color.filled())))?;
            }
            None if note_missing => {
                let y = lo + 0.02 * (hi - lo);
                let style = ("sans-serif", 12).into_font().color(&RGBColor(110, 110, 110)).pos(Pos::new(HPos::Center, VPos::Bottom));
                chart.draw_series(std::iter::once(Text::new("n/a", (xc, y), style)))?;
            }
            None => {}
        }
    }
    for &((g, m), ref b) in bars {
        let (x0, x1, xc) = span(g, m);
        if let Some(v) = b.value.filter(|v| v.is_finite()) {
            if b.ci > 0.0 && b.ci.is_finite() {
                let (y0, y1) = ((v - b.ci).max(lo), (v + b.ci).min(hi));
                let cap = (x1 - x0) / 4;
                let style = CI_COLOR.stroke_width(2);
                chart.draw_series([
                    PathElement::new(vec![(xc, y0), (xc, y1)], style),
                    PathElement::new(vec![(xc - cap, y0), (xc + cap, y0)], style),
                    PathElement::new(vec![(xc - cap, y1), (xc + cap, y1)], style),
                ])?;
            }
        }
        if let Some(p) = b.paper.filter(|p| p.is_finite()) {
            chart.draw_series(std::iter::once(diamond!((xc, p.clamp(lo, hi)), 6)))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(method: &str, setting: &str, success: Option<f64>, kl: f64, paper: Option<(f64, f64)>) -> ChartRow {
        ChartRow {
            method: method.into(),
            setting: setting.into(),
            success,
            success_ci: success.map(|_| 4.0),
            kl,
            kl_ci: 0.8,
            paper_success: paper.map(|p| p.0),
            paper_kl: paper.map(|p| p.1),
        }
    }

    #[test]
    fn fig4_writes_png_and_svg() {
        let methods = ["BC", "Gaussian", "Gaussian + RRT*", "heat (learned)", "heat (exact)"];
        let mut rows = Vec::new();
        for (g, setting) in ["uni", "multi", "unreachable"].iter().enumerate() {
            for (m, method) in methods.iter().enumerate() {
                let success = if *setting == "unreachable" && m == 0 { None } else { Some(30.0 + 15.0 * m as f64 - 5.0 * g as f64) };
                let kl = 20.0 - 6.0 * m as f64 - g as f64;
                let paper = (m != 2).then(|| (success.unwrap_or(0.0) + 3.0, kl + 1.0));
                rows.push(row(method, setting, success, kl, paper));
            }
        }
        let dir = std::env::temp_dir();
        let png = dir.join(format!("heatplan-fig4-test-{}.png", std::process::id()));
        let svg = png.with_extension("svg");
        fig4(&rows, &png, &svg).expect("fig4");
        assert!(png.exists() && svg.exists());
        let img = image::open(&png).expect("decode png");
        assert_eq!((img.width(), img.height()), SIZE);
        let text = std::fs::read_to_string(&svg).expect("read svg");
        assert!(text.contains("<svg"));
        for m in methods {
            let escaped = m.replace('&', "&amp;");
            assert!(text.contains(m) || text.contains(&escaped), "svg lacks {m}");
        }
        assert!(text.contains("paper (Table 1)"));
        assert!(fig4(&[], &png, &svg).is_err());
        let _ = std::fs::remove_file(&png);
        let _ = std::fs::remove_file(&svg);
    }
}
