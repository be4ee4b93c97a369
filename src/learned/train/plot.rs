//! The loss plot of a run (`loss.png`): the training loss per step and smoothed, with the
//! validation MSE, drawn from the run's CSV logs.

use std::path::Path;

fn read_csv(path: &Path) -> Vec<Vec<f64>> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Vec::new();
    };
    text.lines().skip(1).map(|l| l.split(',').filter_map(|v| v.parse().ok()).collect()).collect()
}

/// The plot's size in px.
const PLOT_SIZE: (u32, u32) = (900, 540);

/// Loss curve (per step and smoothed, log scale) with the validation MSE, as a PNG written whole
/// or not at all ([`crate::files::write_atomic`]); nothing without a loss row.
pub fn plot_loss(loss_csv: &Path, val_csv: &Path, png: &Path) -> Result<(), String> {
    let rows = read_csv(loss_csv);
    if rows.is_empty() {
        return Ok(());
    }
    let (w, h) = PLOT_SIZE;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    draw(&rows, &read_csv(val_csv), &mut rgb)?;
    let img = image::RgbImage::from_raw(w, h, rgb).ok_or("the plot's buffer has the wrong size")?;
    let mut bytes = std::io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, image::ImageFormat::Png).map_err(|e| format!("{}: {e}", png.display()))?;
    crate::files::write_atomic(png, bytes.get_ref())
}

/// Draw the loss rows and the validation rows into an RGB buffer of [`PLOT_SIZE`].
fn draw(rows: &[Vec<f64>], val_rows: &[Vec<f64>], rgb: &mut [u8]) -> Result<(), String> {
    use plotters::prelude::*;
    let pts: Vec<(f64, f64)> = rows.iter().filter(|r| r.len() >= 2 && r[1] > 0.0).map(|r| (r[0], r[1])).collect();
    // Bias-corrected exponential moving average (like Adam's first moment).
    let mut smooth = Vec::with_capacity(pts.len());
    let (mut e, mut w) = (0.0, 0.0);
    for &(s, l) in &pts {
        e = 0.98 * e + 0.02 * l;
        w = 0.98 * w + 0.02;
        smooth.push((s, e / w));
    }
    let val: Vec<(f64, f64)> = val_rows.iter().filter(|r| r.len() >= 3 && r[2] > 0.0).map(|r| (r[0], r[2])).collect();
    let xmax = pts.last().map_or(1.0, |p| p.0).max(1.0);
    let ymin = pts.iter().chain(&val).map(|p| p.1).fold(f64::INFINITY, f64::min).max(1e-6) * 0.8;
    let ymax = pts.iter().chain(&val).map(|p| p.1).fold(0.0, f64::max) * 1.2;
    let root = BitMapBackend::with_buffer(rgb, PLOT_SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption("heatplan U-net: masked MSE over free cells (per-level normalised score)", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..xmax, (ymin..ymax.max(ymin * 2.0)).log_scale())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("step")
        .y_desc("loss")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.3}"))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(LineSeries::new(pts.iter().copied(), RGBColor(180, 200, 235)))
        .map_err(|e| e.to_string())?
        .label("train (per step)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(180, 200, 235)));
    chart
        .draw_series(LineSeries::new(smooth, BLUE.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label("train (EMA 0.98)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    if !val.is_empty() {
        chart
            .draw_series(LineSeries::new(val.iter().copied(), RED.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label("validation (held-out maps)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
        chart.draw_series(val.iter().map(|&p| Circle::new(p, 3, RED.filled()))).map_err(|e| e.to_string())?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}
