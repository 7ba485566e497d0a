//! PNG plots of the main job, drawn with plotters' bitmap backend. Text uses DejaVu Sans embedded
//! from the `dejavu` crate (plotters' ab_glyph feature), so no system font is needed.

use super::report::file_stem;
use super::Outcome;
use halfcar_fmu::master::Trace;
use plotters::chart::MeshStyle;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::Once;

const FONT: &str = "sans-serif";
const WIDTH: u32 = 1800;
const HEIGHT: u32 = 1300;

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font shipped by the crate; a failure would show as
        // missing text, never as a panic here.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

fn err(e: impl std::fmt::Display) -> String {
    format!("plot: {e}")
}

/// A scale and its prefix such that the largest |value| reads between 1 and 1000.
fn prefix_for(peak: f64) -> (f64, &'static str) {
    let prefixes = [(1e3, "k"), (1.0, ""), (1e-3, "m"), (1e-6, "µ"), (1e-9, "n"), (1e-12, "p")];
    for (scale, prefix) in prefixes {
        if peak >= scale {
            return (scale, prefix);
        }
    }
    (1e-15, "f")
}

const COLORS: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// A root drawing area of `size` pixels.
pub type Root<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Draws a white picture of `size` pixels with `draw` and writes it to `path` as an RGB PNG at
/// fast compression with the Sub filter (plots are mostly flat colour: a few percent larger than
/// the adaptive filter at the default level, several times faster).
pub fn save_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Root<'_>) -> Result<(), String>,
) -> Result<(), String> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    register_font();
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        draw(&root)?;
        root.present().map_err(err)?;
    }
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    PngEncoder::new_with_quality(std::io::BufWriter::new(file), CompressionType::Fast, FilterType::Sub)
        .write_image(&pixels, size.0, size.1, image::ColorType::Rgb8)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// At most two points per pixel column of a plot `columns` wide: the min and the max of each of
/// `columns` equal spans of x, in x order (what a line through every point would cover).
pub fn decimate(points: &[(f64, f64)], columns: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * columns || columns == 0 {
        return points.to_vec();
    }
    let (x0, x1) = (points[0].0, points[points.len() - 1].0);
    let width = (x1 - x0) / columns as f64;
    let mut out = Vec::with_capacity(2 * columns + 2);
    let mut span = &points[..0];
    let mut start = 0;
    let mut index = 0;
    let flush = |span: &[(f64, f64)], out: &mut Vec<(f64, f64)>| {
        let min = span.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1));
        let max = span.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1));
        if let (Some(a), Some(b)) = (min, max) {
            if a.0 <= b.0 {
                out.extend([a, b]);
            } else {
                out.extend([b, a]);
            }
        }
    };
    for (i, p) in points.iter().enumerate() {
        let k = (((p.0 - x0) / width) as usize).min(columns - 1);
        if k != index {
            flush(span, &mut out);
            (index, start) = (k, i);
        }
        span = &points[start..=i];
    }
    flush(span, &mut out);
    out
}

/// The plot `<run>.png` of one finished run (none for a failed run).
pub fn write_run(outcome: &Outcome, out: &Path, bump_time: f64) -> Result<(), String> {
    register_font();
    if let Ok(run) = &outcome.result {
        let title = format!("{} (step {:e} s)", outcome.name, outcome.step);
        per_run(&title, &run.trace, &out.join(format!("{}.png", file_stem(&outcome.name))), bump_time)?;
    }
    Ok(())
}

/// `overlay.png`: |x_b| and |phi| of every finished run.
pub fn write_overlay(outcomes: &[Outcome], out: &Path, bump_time: f64) -> Result<(), String> {
    register_font();
    let runs: Vec<(&str, &Trace)> =
        outcomes.iter().filter_map(|o| o.result.as_ref().ok().map(|r| (o.name.as_str(), &r.trace))).collect();
    overlay(&runs, &out.join("overlay.png"), bump_time)
}

/// A tick label of at most `digits` decimals without trailing zeros: 500, -2.5, 0.04.
pub fn tick_text(v: f64, digits: usize) -> String {
    let text = format!("{v:.digits$}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".into()
    } else {
        text.to_string()
    }
}

/// Draws the mesh of a chart over time in the style of every plot here: the time axis' label,
/// the font sizes and the grid lines. The caller sets what differs (the y label, its format).
fn draw_mesh<X, Y>(mesh: &mut MeshStyle<'_, '_, X, Y, BitMapBackend<'_>>) -> Result<(), String>
where
    X: Ranged + ValueFormatter<X::ValueType>,
    Y: Ranged + ValueFormatter<Y::ValueType>,
{
    mesh.x_desc("t (s)")
        .label_style((FONT, 20))
        .axis_desc_style((FONT, 22))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(err)
}

/// One signal in one panel over [t0, t1], with its axis in a readable SI prefix.
fn panel(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    trace: &Trace,
    signal: &str,
    label: &str,
    unit: &str,
    (t0, t1): (f64, f64),
    color: RGBColor,
) -> Result<(), String> {
    let values = trace.column(signal).ok_or_else(|| format!("plot: the trace has no {signal}"))?;
    let points: Vec<(f64, f64)> =
        trace.time.iter().zip(&values).filter(|(t, _)| **t >= t0 && **t <= t1).map(|(t, v)| (*t, *v)).collect();
    let peak = points.iter().fold(0.0f64, |m, (_, v)| m.max(v.abs()));
    let (scale, prefix) = if peak > 0.0 { prefix_for(peak) } else { (1.0, "") };
    let (lo, hi) = points.iter().fold((0.0f64, 0.0f64), |(lo, hi), (_, v)| (lo.min(v / scale), hi.max(v / scale)));
    let pad = ((hi - lo) * 0.08).max(1e-9);
    let (lo, hi) = if hi - lo > 0.0 { (lo - pad, hi + pad) } else { (-1.0, 1.0) };
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(60)
        .y_label_area_size(95)
        .build_cartesian_2d(t0..t1, lo..hi)
        .map_err(err)?;
    draw_mesh(
        chart
            .configure_mesh()
            .y_desc(format!("{label} ({prefix}{unit})"))
            .x_labels(8)
            .y_labels(6)
            .y_label_formatter(&|v| tick_text(*v, 3)),
    )?;
    let columns = area.dim_in_pixel().0 as usize;
    chart
        .draw_series(LineSeries::new(
            decimate(&points, columns).iter().map(|(t, v)| (*t, v / scale)),
            color.stroke_width(2),
        ))
        .map_err(err)?;
    Ok(())
}

/// x_b, phi, u1, u2 of one run: the whole run on the left, the bump close up on the right.
fn per_run(name: &str, trace: &Trace, path: &Path, bump_time: f64) -> Result<(), String> {
    save_png(path, (WIDTH, HEIGHT), |root| per_run_on(root, name, trace, bump_time))
}

fn per_run_on(root: &Root<'_>, name: &str, trace: &Trace, bump_time: f64) -> Result<(), String> {
    let (title, body) = root.split_vertically(60);
    let end = trace.time.last().copied().unwrap_or(1.0);
    let zoom = ((bump_time - 0.05).max(0.0), (bump_time + 0.6).min(end));
    title
        .draw_text(
            &format!("{name}: bump response (left: 0 to {end} s; right: close-up {:.2} to {:.2} s)", zoom.0, zoom.1),
            &TextStyle::from((FONT, 30).into_font()).color(&BLACK),
            (20, 15),
        )
        .map_err(err)?;
    let areas = body.split_evenly((4, 2));
    let signals = [("x_b", "x_b", "m"), ("phi", "φ", "rad"), ("u1", "u1", "N"), ("u2", "u2", "N")];
    for (row, (signal, label, unit)) in signals.iter().enumerate() {
        let color = COLORS[1 + row % 4];
        panel(&areas[2 * row], trace, signal, label, unit, (0.0, end), color)?;
        if zoom.1 > zoom.0 {
            panel(&areas[2 * row + 1], trace, signal, label, unit, zoom, color)?;
        }
    }
    Ok(())
}

/// The overlay's window: longer than the wheel-hop period (0.13 s), so that the 7.6 Hz ringing of
/// the high-gain designs reads as a band's upper edge instead of a comb of dips to zero.
const ENVELOPE_WINDOW: f64 = 0.15;

/// max |v| over the trailing window [t - w, t] at every sample time within `range` (trailing, so
/// that nothing shows before the bump).
fn envelope(time: &[f64], values: &[f64], window: f64, range: (f64, f64)) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let (mut lo, mut hi) = (0, 0);
    for (i, t) in time.iter().enumerate() {
        while lo < time.len() && time[lo] < t - window {
            lo += 1;
        }
        hi = hi.max(i + 1);
        if *t >= range.0 && *t <= range.1 {
            let peak = values[lo.min(i)..hi.max(i + 1)].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            out.push((*t, peak));
        }
    }
    out
}

/// |x_b| and |phi| of every run on a log scale: the orders of magnitude between the designs.
fn overlay(runs: &[(&str, &Trace)], path: &Path, bump_time: f64) -> Result<(), String> {
    save_png(path, (WIDTH, HEIGHT), |root| overlay_on(root, runs, bump_time))
}

fn overlay_on(root: &Root<'_>, runs: &[(&str, &Trace)], bump_time: f64) -> Result<(), String> {
    let (title, body) = root.split_vertically(60);
    title
        .draw_text(
            "All runs: envelope of |x_b| and |φ| (max over the last 0.15 s), log scale",
            &TextStyle::from((FONT, 30).into_font()).color(&BLACK),
            (20, 15),
        )
        .map_err(err)?;
    let end = runs.iter().filter_map(|(_, t)| t.time.last().copied()).fold(0.0, f64::max);
    let t0 = (bump_time - 0.2).max(0.0).min(end);
    let t_range = if end > t0 { (t0, end) } else { (0.0, end.max(1e-3)) };
    let (plots, legend) = body.split_horizontally(WIDTH - 400);
    let (top, bottom) = plots.split_vertically((HEIGHT - 60) / 2);
    let style = TextStyle::from((FONT, 22).into_font()).color(&BLACK);
    legend
        .draw_text("runs", &TextStyle::from((FONT, 24).into_font().style(FontStyle::Bold)).color(&BLACK), (20, 40))
        .map_err(err)?;
    for (i, (name, _)) in runs.iter().enumerate() {
        let y = 80 + 36 * i as i32;
        let color = COLORS[i % COLORS.len()];
        legend.draw(&PathElement::new(vec![(20, y + 11), (70, y + 11)], color.stroke_width(5))).map_err(err)?;
        legend.draw_text(name, &style, (82, y)).map_err(err)?;
    }
    for (area, signal, label, unit) in [(&top, "x_b", "|x_b|", "m"), (&bottom, "phi", "|φ|", "rad")] {
        let series: Vec<(&str, Vec<(f64, f64)>)> = runs
            .iter()
            .filter_map(|(name, trace)| {
                let values = trace.column(signal)?;
                Some((*name, envelope(&trace.time, &values, ENVELOPE_WINDOW, t_range)))
            })
            .collect();
        let peak = series.iter().flat_map(|(_, p)| p.iter().map(|(_, v)| *v)).fold(0.0f64, f64::max);
        let hi = if peak > 0.0 { 10f64.powf(peak.log10().ceil() + 0.3) } else { 1.0 };
        // Down to a third of the smallest envelope after the bump (the state-feedback design's
        // sampling error or the inverse design's decay), at most twelve decades below the top.
        let smallest = series
            .iter()
            .flat_map(|(_, p)| p.iter().filter(|(t, _)| *t > bump_time + 0.05).map(|(_, v)| *v))
            .filter(|v| *v > 0.0)
            .fold(f64::INFINITY, f64::min);
        let floor = if smallest.is_finite() { (smallest / 3.0).max(hi * 1e-12).min(hi * 1e-2) } else { hi * 1e-10 };
        let mut chart = ChartBuilder::on(area)
            .margin(14)
            .x_label_area_size(60)
            .y_label_area_size(100)
            .build_cartesian_2d(t_range.0..t_range.1, (floor..hi).log_scale())
            .map_err(err)?;
        draw_mesh(
            chart.configure_mesh().y_desc(format!("{label} ({unit})")).y_label_formatter(&|v| format!("{v:.0e}")),
        )?;
        let columns = area.dim_in_pixel().0 as usize;
        for (i, (_, points)) in series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let points = decimate(points, columns);
            chart
                .draw_series(LineSeries::new(points.iter().map(|(t, v)| (*t, v.max(floor))), color.stroke_width(2)))
                .map_err(err)?;
        }
    }
    Ok(())
}
