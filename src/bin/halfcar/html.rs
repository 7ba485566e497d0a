//! The report (`--report FILE`): one self-contained HTML page, every plot an inline SVG drawn
//! here, no script or style fetched from anywhere. It holds the bump tables, the bump traces, the
//! road tables of every class, ISO-road traces and the transmissibility of every loop from the
//! linear model (`RideModel`, rear road input wheelbase / speed later), each controller read off
//! its FMU's model at its declared defaults (`halfcar_fmu::linearize`).
//!
//! A short inline script at the end checks, in the browser that renders the page, that every SVG
//! has a non-empty box and that no table is wider than the page, and writes the outcome into the
//! element `#render-check` (tests/python/test_report.py reads it from chromium's DOM).

use super::paper;
use super::plots::{decimate, tick_text};
use super::report::{self, si, Row};
use super::roads::{self, RoadOutcome};
use super::vehicle::Vehicle;
use super::{plant_parameter, Options, Outcome};
use halfcar_fmu::design::ride::comfort::BANDS;
use halfcar_fmu::design::ride::metrics::static_loads;
use halfcar_fmu::design::ride::response::{log_frequencies, wheelbase_delay, RideModel, RideOutput, RideResponse};
use halfcar_fmu::halfcar::parameters::HalfCarParameters;
use halfcar_fmu::master::Trace;
use std::fmt::Write as _;
use std::path::Path;

/// Plot area in SVG user units.
const WIDTH: f64 = 960.0;
const HEIGHT: f64 = 420.0;
const LEFT: f64 = 84.0;
const RIGHT: f64 = 250.0;
const TOP: f64 = 34.0;
const BOTTOM: f64 = 52.0;
/// Points kept per series: the min and max of each of this many buckets.
const BUCKETS: usize = 700;
/// Frequencies of the transmissibility plots, Hz.
const BAND: (f64, f64, usize) = (0.5, 30.0, 240);

const COLOURS: [&str; 12] = [
    "#000000", "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22",
    "#17becf", "#3b3b98",
];
const DASHES: [&str; 3] = ["", "6 3", "2 2"];

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

struct Series {
    name: String,
    points: Vec<(f64, f64)>,
}

struct Plot {
    title: String,
    x_label: String,
    /// The quantity and its SI unit; the axis picks a prefix.
    y_label: String,
    y_unit: String,
    log_x: bool,
    log_y: bool,
    series: Vec<Series>,
}

impl Plot {
    /// A plot over time (linear axes) of the quantity `y_label` in `y_unit`.
    fn over_time(title: String, y_label: &str, y_unit: &str, series: Vec<Series>) -> Plot {
        Plot {
            title,
            x_label: "time (s)".into(),
            y_label: y_label.into(),
            y_unit: y_unit.into(),
            log_x: false,
            log_y: false,
            series,
        }
    }
}

/// Linear ticks at 1, 2 or 5 x 10^k covering [lo, hi].
fn linear_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) {
        return vec![lo];
    }
    let raw = span / 6.0;
    let power = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * power).find(|s| span / s <= 8.0).unwrap_or(10.0 * power);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A prefix for values up to `peak`: (scale, prefix).
fn prefix(peak: f64) -> (f64, &'static str) {
    for (scale, p) in [(1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, ""), (1e-3, "m"), (1e-6, "µ"), (1e-9, "n")] {
        if peak >= scale {
            return (scale, p);
        }
    }
    (1e-12, "p")
}

fn svg(plot: &Plot) -> String {
    let finite = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
    let points: Vec<(f64, f64)> = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|(x, y)| finite(*x, plot.log_x) && finite(*y, plot.log_y))
        .collect();
    let mut out = String::new();
    let (w, h) = (WIDTH + LEFT + RIGHT, HEIGHT + TOP + BOTTOM);
    let _ = write!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" role=\"img\" \
         font-family=\"sans-serif\" font-size=\"13\"><title>{}</title>",
        escape(&plot.title)
    );
    let _ = write!(
        out,
        "<text x=\"{}\" y=\"20\" font-size=\"15\" font-weight=\"bold\">{}</text>",
        LEFT,
        escape(&plot.title)
    );
    if points.is_empty() {
        let _ = write!(out, "<text x=\"{LEFT}\" y=\"{}\">no data</text></svg>", TOP + HEIGHT / 2.0);
        return out;
    }
    let fold =
        |f: fn(f64, f64) -> f64, start: f64, pick: fn(&(f64, f64)) -> f64| points.iter().map(pick).fold(start, f);
    let (mut x0, mut x1) = (fold(f64::min, f64::INFINITY, |p| p.0), fold(f64::max, f64::NEG_INFINITY, |p| p.0));
    let (mut y0, mut y1) = (fold(f64::min, f64::INFINITY, |p| p.1), fold(f64::max, f64::NEG_INFINITY, |p| p.1));
    let map = |v: f64, log: bool| if log { v.log10() } else { v };
    if plot.log_y {
        (y0, y1) = (y0.log10().floor(), y1.log10().ceil());
        if y1 - y0 > 12.0 {
            y0 = y1 - 12.0;
        }
    } else {
        if y0 == y1 {
            (y0, y1) = (y0 - 1.0, y1 + 1.0);
        }
        let pad = 0.05 * (y1 - y0);
        (y0, y1) = (y0 - pad, y1 + pad);
    }
    if plot.log_x {
        (x0, x1) = (x0.log10(), x1.log10());
    }
    if x0 == x1 {
        x1 = x0 + 1.0;
    }
    let sx = |x: f64| LEFT + (map(x, plot.log_x) - x0) / (x1 - x0) * WIDTH;
    let sy = |y: f64| TOP + HEIGHT - (map(y, plot.log_y) - y0) / (y1 - y0) * HEIGHT;
    let inside = |y: f64| !plot.log_y || (y0..=y1).contains(&y.log10());
    let _ = write!(
        out,
        "<rect x=\"{LEFT}\" y=\"{TOP}\" width=\"{WIDTH}\" height=\"{HEIGHT}\" fill=\"none\" stroke=\"#444\"/>"
    );
    // x ticks
    let x_ticks: Vec<f64> = if plot.log_x {
        let mut t = Vec::new();
        for k in x0.floor() as i32..=x1.ceil() as i32 {
            for m in [1.0, 2.0, 5.0] {
                let v = m * 10f64.powi(k);
                if v.log10() >= x0 - 1e-12 && v.log10() <= x1 + 1e-12 {
                    t.push(v);
                }
            }
        }
        t
    } else {
        linear_ticks(x0, x1)
    };
    for v in x_ticks {
        let x = sx(v);
        let _ = write!(
            out,
            "<line x1=\"{x:.1}\" y1=\"{TOP}\" x2=\"{x:.1}\" y2=\"{}\" stroke=\"#ddd\"/><text x=\"{x:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            TOP + HEIGHT,
            TOP + HEIGHT + 18.0,
            tick_text(v, 6)
        );
    }
    // y ticks and the unit
    let y_unit = if plot.log_y {
        for k in y0 as i32..=y1 as i32 {
            let y = sy(10f64.powi(k));
            let _ = write!(
                out,
                "<line x1=\"{LEFT}\" y1=\"{y:.1}\" x2=\"{}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">1e{k}</text>",
                LEFT + WIDTH,
                LEFT - 6.0,
                y + 4.0
            );
        }
        plot.y_unit.clone()
    } else {
        let (scale, p) = prefix(y0.abs().max(y1.abs()));
        for v in linear_ticks(y0 / scale, y1 / scale) {
            let y = sy(v * scale);
            let _ = write!(
                out,
                "<line x1=\"{LEFT}\" y1=\"{y:.1}\" x2=\"{}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
                LEFT + WIDTH,
                LEFT - 6.0,
                y + 4.0,
                tick_text(v, 6)
            );
        }
        format!("{p}{}", plot.y_unit)
    };
    let _ = write!(
        out,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
        LEFT + WIDTH / 2.0,
        TOP + HEIGHT + 42.0,
        escape(&plot.x_label)
    );
    let _ = write!(
        out,
        "<text transform=\"translate(18 {}) rotate(-90)\" text-anchor=\"middle\">{} ({})</text>",
        TOP + HEIGHT / 2.0,
        escape(&plot.y_label),
        escape(&y_unit)
    );
    for (i, s) in plot.series.iter().enumerate() {
        let mut path = String::new();
        let mut pen = false;
        for &(x, y) in &decimate(&s.points, BUCKETS) {
            // Below a log axis of 12 decades: left out, not drawn at the edge.
            if !(finite(x, plot.log_x) && finite(y, plot.log_y) && inside(y)) {
                pen = false;
                continue;
            }
            let _ = write!(path, "{}{:.1} {:.1}", if pen { " L" } else { " M" }, sx(x), sy(y));
            pen = true;
        }
        let (colour, dash) = (COLOURS[i % COLOURS.len()], DASHES[(i / COLOURS.len()) % DASHES.len()]);
        let _ = write!(
            out,
            "<path d=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.4\" stroke-dasharray=\"{dash}\"><title>{}</title></path>",
            path.trim(),
            escape(&s.name)
        );
        let y = TOP + 8.0 + 18.0 * i as f64;
        let x = LEFT + WIDTH + 14.0;
        let _ = write!(
            out,
            "<line x1=\"{x}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{colour}\" stroke-width=\"2\" stroke-dasharray=\"{dash}\"/><text x=\"{}\" y=\"{}\">{}</text>",
            x + 24.0,
            x + 30.0,
            y + 4.0,
            escape(&s.name)
        );
    }
    out.push_str("</svg>");
    out
}

/// "RMS / peak" on two lines, and a figure's share in brackets, "896.5 N (8.18 %)", below it.
fn two_lines(text: &str) -> String {
    let text = text.replace(" / ", "<br>");
    let mut out = String::with_capacity(text.len());
    let mut rest = text.as_str();
    while let Some(i) = rest.find(" (") {
        let digit = rest[i + 2..].starts_with(|c: char| c.is_ascii_digit());
        out.push_str(&rest[..i]);
        out.push_str(if digit { "<br>(" } else { " (" });
        rest = &rest[i + 2..];
    }
    out.push_str(rest);
    out
}

fn table(out: &mut String, header: &[&str], rows: &[Result<Vec<String>, String>]) {
    out.push_str("<div class=\"wide\"><table><thead><tr>");
    for h in header {
        let _ = write!(out, "<th>{}</th>", escape(h));
    }
    out.push_str("</tr></thead><tbody>");
    for row in rows {
        match row {
            Ok(cells) => {
                let _ = write!(out, "<tr data-run=\"{}\">", escape(cells.first().map_or("", String::as_str)));
                for (i, c) in cells.iter().enumerate() {
                    // Words (the comfort reactions) may wrap; figures do not.
                    let words = c.chars().filter(|ch| ch.is_alphabetic()).count() > 12;
                    let tag = if i == 0 {
                        "th"
                    } else if words {
                        "td class=\"text\""
                    } else {
                        "td"
                    };
                    // "RMS / peak" and "load (share)" on two lines, so that the widest table fits a page.
                    let text = two_lines(&escape(c));
                    let _ = write!(out, "<{tag}>{text}</{}>", &tag[..2]);
                }
                out.push_str("</tr>");
            }
            Err(e) => {
                let _ = write!(out, "<tr class=\"failed\"><td colspan=\"{}\">{}</td></tr>", header.len(), escape(e));
            }
        }
    }
    out.push_str("</tbody></table></div>");
}

/// The columns of the paper's claims in the bump table.
const PAPER_HEADER: [&str; 4] = [
    "the paper: peak |x_b|",
    "the paper: Table IV RMS x_b / phi (units assumed)",
    "ours / the paper",
    "the paper: order, effort",
];

/// The paper's claims for one row ([`paper::CLAIMS`]) and our figures over its numbers.
fn paper_cells(row: &Row) -> [String; 4] {
    let Some(claim) = paper::claim(&row.name) else {
        return ["not in the paper (a baseline of this project)".into(), String::new(), String::new(), String::new()];
    };
    let s = &row.summary;
    let mut ratios = Vec::new();
    if let Some(peak) = claim.peak_x_b {
        ratios.push(format!("peak x_b {:.4}", s.peak_x_b / peak));
    }
    if let Some((x_b, phi)) = claim.rms {
        ratios.push(format!("RMS x_b {:.3e}", s.rms_x_b / x_b));
        ratios.push(format!("RMS phi {:.3e}", s.rms_phi / phi));
    }
    [
        claim.displacement.to_string(),
        claim.rms.map_or(String::new(), |(x_b, phi)| format!("{x_b:e} m / {phi:e} rad")),
        ratios.join(" / "),
        claim.effort.to_string(),
    ]
}

fn figure(out: &mut String, plot: &Plot, caption: &str) {
    let _ = write!(out, "<figure>{}<figcaption>{}</figcaption></figure>", svg(plot), escape(caption));
}

fn trace_series(name: &str, trace: &Trace, column: &str, scale: f64, window: (f64, f64)) -> Option<Series> {
    let values = trace.column(column)?;
    let points = trace
        .time
        .iter()
        .zip(values)
        .filter(|(t, _)| **t >= window.0 && **t <= window.1)
        .map(|(t, v)| (*t, scale * v))
        .collect();
    Some(Series { name: name.to_string(), points })
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em;max-width:1500px;color:#111}\
h1{font-size:1.6em}h2{margin-top:2em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;font-size:12px;margin:0.5em 0}th,td{border:1px solid #ccc;padding:2px 4px;text-align:right;white-space:nowrap}\
thead th{background:#f0f0f0;text-align:center;white-space:normal}td.text{white-space:normal;text-align:left}tbody th{text-align:left}tr.failed td{text-align:left;color:#a00}\
.wide{overflow-x:auto;max-width:100%}figure{margin:1em 0}svg{max-width:100%;height:auto}figcaption{font-size:13px;color:#333;max-width:1000px}\
p.note{max-width:1000px}";

/// The check the test reads: every SVG laid out with a non-empty box, no table wider than the page.
const CHECK: &str = "<script>(function(){var svgs=document.querySelectorAll('svg');var bad=[];\
svgs.forEach(function(s,i){var r=s.getBoundingClientRect();if(!(r.width>0&&r.height>0))bad.push('svg '+i);});\
var w=document.documentElement.clientWidth;document.querySelectorAll('table').forEach(function(t,i){\
var c=t.parentElement;if(c.getBoundingClientRect().right>w+1||c.scrollWidth>c.clientWidth+1)bad.push('table '+i+' clipped');});\
var e=document.getElementById('render-check');e.setAttribute('data-svgs',svgs.length);\
e.setAttribute('data-tables',document.querySelectorAll('table').length);\
e.textContent=bad.length?'render check failed: '+bad.join(', '):'render check passed';})();</script>";

/// The frequency responses of every loop that has a linear model (name, responses at
/// [`frequencies`]), and one line for each that has none.
pub type Responses = (Vec<(String, Vec<RideResponse>)>, Vec<String>);

/// The frequency response of the loop of `job` (None: the open loop) at [`frequencies`].
pub fn response(options: &Options, job: Option<&str>) -> Result<Vec<RideResponse>, String> {
    let p = HalfCarParameters::default();
    let delay = wheelbase_delay(&p, roads::speed(options));
    let model = match job {
        None => RideModel::open_loop(&p),
        Some(id) => halfcar_fmu::linearize::controller_of(id).and_then(|c| RideModel::closed_loop(&p, &c)),
    };
    model.and_then(|m| m.sweep(&frequencies(), delay))
}

/// [`Responses`] from the result of [`response`] for every job.
pub fn responses(jobs: &[Option<String>], results: Vec<Result<Vec<RideResponse>, String>>) -> Responses {
    let mut notes = Vec::new();
    let mut responses = Vec::new();
    for (job, result) in jobs.iter().zip(results) {
        let name = job.as_deref().unwrap_or("open loop");
        match result {
            Ok(r) => responses.push((name.to_string(), r)),
            Err(e) => notes.push(format!("{name}: {e}")),
        }
    }
    (responses, notes)
}

/// The frequencies of the transmissibility, Hz.
pub fn frequencies() -> Vec<f64> {
    log_frequencies(BAND.0, BAND.1, BAND.2)
}

/// `transmissibility.json`: `{"speed", "delay", "frequencies": [Hz], "runs": {name: {output: [|H|]}},
/// "none": [why a loop has none]}`, every [`RideOutput`] by its name.
pub fn write_responses(options: &Options, (responses, notes): &Responses, folder: &Path) -> Result<(), String> {
    let list = |values: &mut dyn Iterator<Item = f64>| -> String {
        values.map(|v| if v.is_finite() { format!("{v:?}") } else { "null".into() }).collect::<Vec<_>>().join(", ")
    };
    let speed = roads::speed(options);
    let mut out = format!(
        "{{\n  \"speed\": {speed:?},\n  \"delay\": {:?},\n  \"frequencies\": [{}],\n  \"runs\": {{",
        wheelbase_delay(&HalfCarParameters::default(), speed),
        list(&mut frequencies().into_iter())
    );
    for (i, (name, r)) in responses.iter().enumerate() {
        let _ = write!(out, "{}\n    \"{}\": {{", if i == 0 { "" } else { "," }, name);
        for (j, output) in RideOutput::ALL.iter().enumerate() {
            let _ = write!(
                out,
                "{}\"{}\": [{}]",
                if j == 0 { "" } else { ", " },
                output.name(),
                list(&mut r.iter().map(|x| x.get(*output).norm()))
            );
        }
        out.push('}');
    }
    let notes: Vec<String> =
        notes.iter().map(|n| format!("\"{}\"", n.replace('\\', "\\\\").replace('"', "\\\""))).collect();
    let _ = write!(out, "\n  }},\n  \"none\": [{}]\n}}\n", notes.join(", "));
    let path = folder.join("transmissibility.json");
    std::fs::write(&path, out).map_err(|e| format!("{}: {e}", path.display()))
}

/// The transmissibility of every loop that has a linear model, per quantity.
fn transmissibility(out: &mut String, options: &Options, (responses, notes): &Responses) {
    let p = HalfCarParameters::default();
    let speed = roads::speed(options);
    let delay = wheelbase_delay(&p, speed);
    let quantities = [
        (RideOutput::BodyAcceleration, "|a_b / road|", "(m/s²)/m", "body heave acceleration at the centre of mass"),
        (RideOutput::BodyHeave, "|x_b / road|", "m/m", "body heave"),
        (RideOutput::TyreLoadFront, "|F_dyn,f / road|", "N/m", "front dynamic tyre load"),
        (RideOutput::TyreLoadRear, "|F_dyn,r / road|", "N/m", "rear dynamic tyre load"),
        (RideOutput::SuspensionFront, "|s_f / road|", "m/m", "front suspension deflection"),
    ];
    for (output, label, unit, what) in quantities {
        let series = responses
            .iter()
            .map(|(name, r)| Series {
                name: name.clone(),
                points: r.iter().map(|x| (x.frequency, x.get(output).norm())).collect(),
            })
            .collect();
        let plot = Plot {
            title: format!("Transmissibility: {what}"),
            x_label: "frequency (Hz)".into(),
            y_label: label.into(),
            y_unit: unit.into(),
            log_x: true,
            log_y: true,
            series,
        };
        figure(
            out,
            &plot,
            &format!(
                "{label} of the linear closed loops, {:.1} .. {:.0} Hz: both wheels driven by the same road, the rear one {:.4} s later ({:.1} km/h).",
                BAND.0,
                BAND.1,
                delay,
                speed * 3.6
            ),
        );
    }
    for note in notes {
        let _ = write!(out, "<p class=\"note\">No frequency response for {}</p>", escape(note));
    }
}

#[allow(clippy::too_many_arguments)]
pub fn write(
    path: &Path,
    vehicle: Vehicle,
    options: &Options,
    jobs: &[Option<String>],
    rows: &[Row],
    outcomes: &[Outcome],
    road_outcomes: &[RoadOutcome],
    responses: &Responses,
) -> Result<(), String> {
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>halfcar_fmu: controllers on the paper's bump and on ISO 8608 roads</title><style>{STYLE}</style></head><body>"
    );
    let _ = write!(
        out,
        "<h1>Active half-car suspension: {} loops on the paper's bump and on ISO 8608 roads</h1><p class=\"note\"><b>{}.</b></p>",
        jobs.len(),
        escape(vehicle.title())
    );
    let v = plant_parameter(options, "speed");
    let _ = write!(
        out,
        "<p class=\"note\">Every loop co-simulated through the FMUs' C ABI by the main job (<code>halfcar --report</code>): \
         HalfCar.fmu with each controller FMU, inputs interpolated, each at its controller's DefaultExperiment step. \
         Bump: eq. (1) of the paper, H = {} m, L = {} m, {:.1} km/h, front wheel at t = {} s. \
         The paper's Fig. 3 speaks of about 7 cm of open-loop body displacement; its own model gives the peak |x_b| of the table (docs/REPRODUCTION.md).</p>",
        plant_parameter(options, "bump_height"),
        plant_parameter(options, "bump_length"),
        v * 3.6,
        plant_parameter(options, "bump_time"),
    );

    out.push_str("<h2 id=\"bump\">The paper's bump</h2>");
    let titles = [
        "Like the paper's Tables III/IV (power: peak of |u1 s_f'| + |u2 s_r'|; RMS over the whole run), the paper's own claims beside ours (docs/REPRODUCTION.md)",
        "The physics beside it (tyre extension beyond its static compression: LIFT-OFF; end: max over the last second)",
    ];
    for (k, ((header, cells), title)) in report::tables(rows).into_iter().zip(titles).enumerate() {
        let _ = write!(out, "<h3>{}</h3>", escape(title));
        let mut header = header;
        let mut cells = cells;
        if k == 0 {
            header.extend(PAPER_HEADER);
            for (row, cells) in rows.iter().zip(&mut cells) {
                cells.extend(paper_cells(row));
            }
        }
        let rows: Vec<Result<Vec<String>, String>> = cells.into_iter().map(Ok).collect();
        table(&mut out, &header, &rows);
    }
    for o in outcomes {
        if let Err(e) = &o.result {
            let _ = write!(out, "<p class=\"note\">{}: failed: {}</p>", escape(&o.name), escape(e));
        }
    }
    let bump_time = plant_parameter(options, "bump_time");
    let window = (bump_time - 0.5, (bump_time + 3.0).min(options.end));
    for (column, label, unit, scale) in
        [("x_b", "x_b", "m", 1.0), ("phi", "phi", "rad", 1.0), ("u1", "u1", "N", 1.0), ("u2", "u2", "N", 1.0)]
    {
        let series = outcomes
            .iter()
            .filter_map(|o| {
                let run = o.result.as_ref().ok()?;
                trace_series(&o.name, &run.trace, column, scale, window)
            })
            .collect();
        let plot = Plot::over_time(format!("Bump: {label}(t)"), label, unit, series);
        figure(
            &mut out,
            &plot,
            &format!("{label} of every loop over the paper's bump, {} .. {} s.", window.0, window.1),
        );
    }

    out.push_str("<h2 id=\"roads\">ISO 8608 roads</h2>");
    let loads = static_loads(&HalfCarParameters::default());
    let bands: Vec<String> = BANDS
        .iter()
        .map(|b| {
            if b.high.is_finite() {
                format!("{} .. {} m/s² {}", b.low, b.high, b.name)
            } else {
                format!("above {} m/s² {}", b.low, b.name)
            }
        })
        .collect();
    let _ = write!(
        out,
        "<p class=\"note\">Road.fmu (ISO 8608 random road, seed {}) drives HalfCar.fmu (its built-in bump height 0), closed with each controller. \
         a_w: ISO 2631-1 Wk-weighted RMS acceleration, at the centre of mass and at a seat {} m ahead of it; comfort: the reactions of ISO 2631-1 Annex C.2.3 \
         ({}). Tyre load: RMS dynamic tyre load, in % of the static load (front {}, rear {}). SWS: suspension working space. \
         Tyre off road: share of the time the linear tyre is extended beyond its static compression (a real one would leave the road). \
         RMS growth above {}: NOT SETTLED, the response still grows at the end of the run (a lightly damped or undamped mode driven by the road), so its figures depend on the run's length.</p>",
        options.road.seed,
        options.road.seat,
        escape(&bands.join("; ")),
        si(loads.front, "N"),
        si(loads.rear, "N"),
        roads::GROWTH_LIMIT
    );
    for road in options.road.roads() {
        let _ = write!(out, "<h3>{}</h3>", escape(&roads::title(options, &road)));
        let rows: Vec<Result<Vec<String>, String>> =
            roads::of_road(road_outcomes, &road).into_iter().map(roads::cells).collect();
        table(&mut out, &roads::HEADER, &rows);
    }
    // Traces of one class: C if it was run, else the first.
    let all = options.road.roads();
    let shown = all.iter().find(|r| r.key() == "C").or(all.first());
    if let Some(road) = shown {
        let window = (options.road.warmup, options.road.warmup + options.road.duration.min(10.0));
        let runs: Vec<(&str, &Trace)> = roads::of_road(road_outcomes, road)
            .into_iter()
            .filter_map(|o| o.result.as_ref().ok().map(|(run, _)| (o.name.as_str(), &run.trace)))
            .collect();
        if let Some((_, first)) = runs.first() {
            let series = ["road_height_front", "road_height_rear"]
                .iter()
                .filter_map(|c| trace_series(c, first, c, 1.0, window))
                .collect();
            let plot =
                Plot::over_time(format!("The {} road under the wheels", road.label()), "road height", "m", series);
            figure(
                &mut out,
                &plot,
                "The road height under the front and the rear wheel (the same profile, a wheelbase later).",
            );
        }
        let p = HalfCarParameters::default();
        for (column, label, unit, scale) in [
            ("a_b", "a_b", "m/s²", 1.0),
            ("tyre_deflection_front", "F_dyn,f", "N", -p.k_tf),
            ("suspension_deflection_front", "s_f", "m", 1.0),
        ] {
            let series =
                runs.iter().filter_map(|(name, trace)| trace_series(name, trace, column, scale, window)).collect();
            let plot = Plot::over_time(format!("The {} road: {label}(t)", road.label()), label, unit, series);
            figure(
                &mut out,
                &plot,
                &format!(
                    "{label} of every loop on the {} road, {} .. {} s (min and max per pixel column).",
                    road.label(),
                    window.0,
                    window.1
                ),
            );
        }
    }

    out.push_str("<h2 id=\"transmissibility\">Transmissibility</h2>");
    if vehicle == Vehicle::Physical {
        out.push_str(
            "<p class=\"note\">Of the linear model: the honest vehicle's contact, stops and force limits are not in it.</p>",
        );
    }
    transmissibility(&mut out, options, responses);
    out.push_str("<p id=\"render-check\">render check not run</p>");
    out.push_str(CHECK);
    out.push_str("</body></html>\n");
    if let Some(folder) = path.parent().filter(|f| !f.as_os_str().is_empty()) {
        std::fs::create_dir_all(folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    }
    std::fs::write(path, out).map_err(|e| format!("{}: {e}", path.display()))
}
