//! The two vehicles of the main job: the paper's linear plant, and the physically honest one
//! (docs/VEHICLE.md: unilateral tyres, travel limits, actuator force limits at their defaults,
//! every controller limited to the same forces with its anti-windup), as the parameters the
//! master hands to the FMUs; the table of what the honest vehicle did; its plots.

use super::plots::{decimate, save_png, Root};
use super::report::{file_stem, si};
use super::Outcome;
use halfcar_fmu::master::Trace;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// Which vehicle a run drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Vehicle {
    /// The paper's linear plant, unlimited controllers.
    Paper,
    /// Unilateral tyres, travel limits, actuator saturation; controllers limited likewise.
    Physical,
}

impl Vehicle {
    /// `--vehicle paper|physical|both`.
    pub fn parse(text: &str) -> Result<Vec<Vehicle>, String> {
        match text {
            "paper" => Ok(vec![Vehicle::Paper]),
            "physical" => Ok(vec![Vehicle::Physical]),
            "both" => Ok(vec![Vehicle::Paper, Vehicle::Physical]),
            other => Err(format!("--vehicle: '{other}' is not paper, physical or both")),
        }
    }

    /// The HalfCar's honest options (Boolean parameters, 1 = true); the limits at their defaults.
    pub fn plant_parameters(self) -> Vec<(String, f64)> {
        match self {
            Vehicle::Paper => Vec::new(),
            Vehicle::Physical => ["unilateral_tyres", "travel_limits", "actuator_saturation"]
                .iter()
                .map(|n| (n.to_string(), 1.0))
                .collect(),
        }
    }

    /// The controller's output limits: the plant's force limits, with the default anti-windup.
    pub fn controller_parameters(self, plant_parameter: impl Fn(&str) -> f64) -> Vec<(String, f64)> {
        match self {
            Vehicle::Paper => Vec::new(),
            Vehicle::Physical => vec![
                ("limit_output".into(), 1.0),
                ("u1_max".into(), plant_parameter("force_limit_front")),
                ("u2_max".into(), plant_parameter("force_limit_rear")),
            ],
        }
    }

    /// Where its files go: `out` for the paper's, `out/physical` for the honest vehicle's.
    pub fn out_dir(self, out: &Path) -> std::path::PathBuf {
        match self {
            Vehicle::Paper => out.to_path_buf(),
            Vehicle::Physical => out.join("physical"),
        }
    }

    /// Where its HTML report goes: `path` for the paper's, `<stem>_physical.<ext>` beside it for
    /// the honest vehicle's.
    pub fn report_path(self, path: &Path) -> std::path::PathBuf {
        match self {
            Vehicle::Paper => path.to_path_buf(),
            Vehicle::Physical => {
                let stem = path.file_stem().map_or("report".into(), |s| s.to_string_lossy().into_owned());
                let extension = path.extension().map_or("html".into(), |e| e.to_string_lossy().into_owned());
                path.with_file_name(format!("{stem}_physical.{extension}"))
            }
        }
    }

    /// `paper` or `physical`, as `--vehicle` names it.
    pub fn name(self) -> &'static str {
        match self {
            Vehicle::Paper => "paper",
            Vehicle::Physical => "physical",
        }
    }

    pub fn title(self) -> &'static str {
        match self {
            Vehicle::Paper => "The paper's linear vehicle",
            Vehicle::Physical => {
                "The physically honest vehicle (unilateral tyres, bump and rebound stops, actuators limited to \
                 +-force_limit; every controller limited to the same forces, with back-calculation anti-windup)"
            }
        }
    }
}

/// What the honest vehicle did, one row per run.
pub fn text_table(outcomes: &[Outcome]) -> String {
    let header = [
        "run",
        "airborne front",
        "airborne rear",
        "stop hits front",
        "stop hits rear",
        "peak stop force f/r",
        "saturated front",
        "saturated rear",
        "least tyre force f/r",
    ];
    let rows: Vec<Vec<String>> = outcomes
        .iter()
        .filter_map(|o| {
            let v = o.result.as_ref().ok()?.vehicle.as_ref()?;
            Some(vec![
                o.name.clone(),
                si(v.airborne_time[0], "s"),
                si(v.airborne_time[1], "s"),
                v.bump_stop_hits[0].to_string(),
                v.bump_stop_hits[1].to_string(),
                format!("{} / {}", si(v.peak_bump_stop_force[0], "N"), si(v.peak_bump_stop_force[1], "N")),
                si(v.saturated_time[0], "s"),
                si(v.saturated_time[1], "s"),
                format!("{} / {}", si(v.least_tyre_force[0], "N"), si(v.least_tyre_force[1], "N")),
            ])
        })
        .collect();
    let widths: Vec<usize> = (0..header.len())
        .map(|c| rows.iter().map(|r| r[c].chars().count()).chain([header[c].chars().count()]).max().unwrap_or(0))
        .collect();
    let line = |cells: Vec<String>| {
        cells
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(i, (c, w))| {
                let pad = " ".repeat(w - c.chars().count());
                if i == 0 {
                    format!("{c}{pad}")
                } else {
                    format!("{pad}{c}")
                }
            })
            .collect::<Vec<_>>()
            .join("  ")
    };
    let mut out = String::from(
        "What the vehicle did (each figure to one communication step; stop hits: the stop force becoming non-zero)\n",
    );
    writeln!(out, "{}", line(header.iter().map(|h| h.to_string()).collect())).unwrap();
    writeln!(out, "{}", "-".repeat(widths.iter().sum::<usize>() + 2 * (widths.len() - 1))).unwrap();
    for row in rows {
        writeln!(out, "{}", line(row)).unwrap();
    }
    out
}

fn err(e: impl std::fmt::Display) -> String {
    format!("plot: {e}")
}

/// The tyre forces against zero and the suspension travel against its clearances, front and
/// rear, over the bump: where a tyre leaves the road and where a stop is hit.
fn plot(name: &str, trace: &Trace, path: &Path, window: (f64, f64), clearances: [[f64; 2]; 2]) -> Result<(), String> {
    save_png(path, (1800, 1100), |root| plot_on(root, name, trace, window, clearances))
}

fn plot_on(
    root: &Root<'_>,
    name: &str,
    trace: &Trace,
    window: (f64, f64),
    clearances: [[f64; 2]; 2],
) -> Result<(), String> {
    let (title, body) = root.split_vertically(60);
    title
        .draw_text(
            &format!("{name}: tyre forces (0: airborne) and suspension travel (dashed: the stops' clearances)"),
            &TextStyle::from(("sans-serif", 28).into_font()).color(&BLACK),
            (20, 15),
        )
        .map_err(err)?;
    let areas = body.split_evenly((2, 2));
    let colors = [RGBColor(31, 119, 180), RGBColor(214, 39, 40)];
    for (axle, label) in ["front", "rear"].iter().enumerate() {
        let series = |signal: &str| -> Result<Vec<(f64, f64)>, String> {
            let values = trace.column(signal).ok_or_else(|| format!("plot: the trace has no {signal}"))?;
            Ok(trace
                .time
                .iter()
                .zip(values)
                .filter(|(t, _)| **t >= window.0 && **t <= window.1)
                .map(|(t, v)| (*t, v))
                .collect())
        };
        let force: Vec<(f64, f64)> =
            series(&format!("tyre_force_{label}"))?.into_iter().map(|(t, v)| (t, v * 1e-3)).collect();
        let travel: Vec<(f64, f64)> =
            series(&format!("suspension_deflection_{label}"))?.into_iter().map(|(t, v)| (t, v * 1e3)).collect();
        let range = |points: &[(f64, f64)], extra: &[f64]| {
            let (lo, hi) = points
                .iter()
                .map(|(_, v)| *v)
                .chain(extra.iter().copied())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
            let pad = ((hi - lo) * 0.08).max(1e-6);
            (lo - pad, hi + pad)
        };
        let [compression, extension] = clearances[axle];
        let panels = [
            (&areas[axle], force, format!("tyre force {label} (kN)"), vec![0.0]),
            (
                &areas[2 + axle],
                travel,
                format!("suspension travel {label} (mm, + extension)"),
                vec![-compression * 1e3, extension * 1e3],
            ),
        ];
        for (area, points, y_label, levels) in panels {
            let (lo, hi) = range(&points, &levels);
            let mut chart = ChartBuilder::on(area)
                .margin(14)
                .x_label_area_size(60)
                .y_label_area_size(95)
                .build_cartesian_2d(window.0..window.1, lo..hi)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(y_label)
                .label_style(("sans-serif", 20))
                .axis_desc_style(("sans-serif", 22))
                .light_line_style(WHITE)
                .bold_line_style(RGBColor(225, 225, 225))
                .draw()
                .map_err(err)?;
            for level in levels {
                let dashes: Vec<f64> = (0..200)
                    .filter(|i| i % 2 == 0)
                    .map(|i| window.0 + (window.1 - window.0) * i as f64 / 200.0)
                    .collect();
                for start in dashes {
                    let end = (start + (window.1 - window.0) / 200.0).min(window.1);
                    chart
                        .draw_series(LineSeries::new([(start, level), (end, level)], BLACK.stroke_width(1)))
                        .map_err(err)?;
                }
            }
            let points = decimate(&points, area.dim_in_pixel().0 as usize);
            chart.draw_series(LineSeries::new(points, colors[axle].stroke_width(2))).map_err(err)?;
        }
    }
    Ok(())
}

/// `<run>_vehicle.png` of every run in `out`, over the bump (from 0.05 s before the front wheel
/// meets it to 1 s after).
pub fn write_plots(
    outcomes: &[Outcome],
    out: &Path,
    bump_time: f64,
    plant_parameter: impl Fn(&str) -> f64,
) -> Result<(), String> {
    let clearances = [
        [plant_parameter("clearance_compression_front"), plant_parameter("clearance_extension_front")],
        [plant_parameter("clearance_compression_rear"), plant_parameter("clearance_extension_rear")],
    ];
    for outcome in outcomes {
        if let Ok(run) = &outcome.result {
            let end = run.trace.time.last().copied().unwrap_or(1.0);
            let window = ((bump_time - 0.05).max(0.0), (bump_time + 1.0).min(end));
            if window.1 > window.0 {
                let path = out.join(format!("{}_vehicle.png", file_stem(&outcome.name)));
                plot(&outcome.name, &run.trace, &path, window, clearances)?;
            }
        }
    }
    Ok(())
}
