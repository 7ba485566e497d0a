//! The table of the main job: the paper's Tables III/IV figures and the physics beside them, as
//! text for the terminal, and as CSV, JSON and Markdown files.

use super::{Options, Outcome};
use halfcar_fmu::master::vehicle::VehicleSummary;
use halfcar_fmu::master::Summary;
use std::fmt::Write as _;

/// One row of the table: a run that finished (or diverged part way).
pub struct Row {
    pub name: String,
    pub controller: Option<String>,
    /// The controller's `controller_order`, if it reports one.
    pub order: Option<f64>,
    pub step: f64,
    pub step_source: &'static str,
    pub steps: usize,
    pub wall_seconds: f64,
    pub diverged_at: Option<f64>,
    /// Damping ratio of the closed-loop pole nearest 47.9j (`wheel_hop_damping`).
    pub zeta: Option<f64>,
    pub summary: Summary,
    /// What the honest vehicle did (the plant's vehicle outputs).
    pub vehicle: Option<VehicleSummary>,
}

pub fn rows(outcomes: &[Outcome], open_loop_zeta: Option<f64>) -> Vec<Row> {
    outcomes
        .iter()
        .filter_map(|o| {
            let run = o.result.as_ref().ok()?;
            Some(Row {
                name: o.name.clone(),
                controller: o.controller.clone(),
                order: run.controller_parameter("controller_order"),
                step: o.step,
                step_source: o.step_source,
                steps: run.steps,
                wall_seconds: o.wall_seconds,
                diverged_at: run.diverged_at,
                zeta: if o.controller.is_some() {
                    run.controller_parameter("wheel_hop_damping")
                } else {
                    open_loop_zeta
                },
                summary: run.summary.clone(),
                vehicle: run.vehicle.clone(),
            })
        })
        .collect()
}

pub fn file_stem(name: &str) -> String {
    name.replace(' ', "_")
}

pub fn progress_line(outcome: &Outcome) -> String {
    match &outcome.result {
        Ok(run) => format!(
            "{:<30} h = {:<7} {:>8} steps {:>6.2} s   peak |x_b| {}{}",
            outcome.name,
            format!("{:e}", outcome.step),
            run.steps,
            outcome.wall_seconds,
            si(run.summary.peak_x_b, "m"),
            match run.diverged_at {
                Some(t) => format!("   DIVERGED at t = {t:.4} s"),
                None => String::new(),
            }
        ),
        Err(e) => format!("{:<30} FAILED: {e}", outcome.name),
    }
}

/// 4 significant digits with an SI prefix: 148.2 µm, 8.592 kN; exponent form below 1e-12.
pub fn si(value: f64, unit: &str) -> String {
    if value == 0.0 {
        return format!("0 {unit}");
    }
    if !value.is_finite() {
        return format!("{value} {unit}");
    }
    let prefixes = [(1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, ""), (1e-3, "m"), (1e-6, "µ"), (1e-9, "n"), (1e-12, "p")];
    let magnitude = value.abs();
    for (scale, prefix) in prefixes {
        if magnitude >= scale * 0.99995 {
            let scaled = value / scale;
            let digits = if scaled.abs() >= 99.995 {
                1
            } else if scaled.abs() >= 9.9995 {
                2
            } else {
                3
            };
            return format!("{scaled:.digits$} {prefix}{unit}");
        }
    }
    format!("{value:.3e} {unit}")
}

fn order_text(row: &Row) -> String {
    match (row.controller.is_some(), row.order) {
        (false, _) => "-".into(),
        (true, Some(order)) => format!("{order}"),
        (true, None) => "?".into(),
    }
}

fn settling_text(row: &Row) -> String {
    let s = &row.summary;
    if s.peak_x_b == 0.0 {
        "-".into()
    } else if s.settled() {
        format!("{:.3} s", s.settling_time)
    } else {
        format!("> {} s", s.end_time)
    }
}

fn tyre_text(extension: f64, static_deflection: f64) -> String {
    let lifts = if extension > static_deflection { " LIFT-OFF" } else { "" };
    format!("{}{lifts}", si(extension, "m"))
}

fn zeta_text(row: &Row) -> String {
    match row.zeta {
        // A pole pair on the imaginary axis (to rounding): the cancelled transmission zero.
        Some(z) if z.abs() < 1e-9 => "0 (on axis)".into(),
        Some(z) => format!("{z:.4}"),
        None => "-".into(),
    }
}

fn name_text(row: &Row) -> String {
    match row.diverged_at {
        Some(t) => format!("{} (diverged at {t:.3} s)", row.name),
        None => row.name.clone(),
    }
}

/// The two tables: (header, cells) each.
pub fn tables(rows: &[Row]) -> [(Vec<&'static str>, Vec<Vec<String>>); 2] {
    let paper = rows
        .iter()
        .map(|r| {
            let s = &r.summary;
            vec![
                name_text(r),
                order_text(r),
                format!("{:e} s", r.step),
                si(s.peak_x_b, "m"),
                si(s.peak_phi, "rad"),
                si(s.rms_x_b, "m"),
                si(s.rms_phi, "rad"),
                si(s.peak_u1, "N"),
                si(s.peak_u2, "N"),
                si(s.peak_power, "W"),
                settling_text(r),
            ]
        })
        .collect();
    let physics = rows
        .iter()
        .map(|r| {
            let s = &r.summary;
            vec![
                name_text(r),
                si(s.peak_suspension_travel_front, "m"),
                si(s.peak_suspension_travel_rear, "m"),
                tyre_text(s.peak_tyre_extension_front, s.static_tyre_deflection_front),
                tyre_text(s.peak_tyre_extension_rear, s.static_tyre_deflection_rear),
                si(s.peak_a_b, "m/s²"),
                si(s.rms_a_b, "m/s²"),
                zeta_text(r),
                si(s.end_x_f, "m"),
                si(s.end_u1, "N"),
            ]
        })
        .collect();
    [
        (
            vec![
                "run",
                "order",
                "step",
                "peak |x_b|",
                "peak |phi|",
                "RMS x_b",
                "RMS phi",
                "peak |u1|",
                "peak |u2|",
                "power",
                "2% settling",
            ],
            paper,
        ),
        (
            vec![
                "run",
                "travel front",
                "travel rear",
                "tyre ext. front",
                "tyre ext. rear",
                "peak |a_b|",
                "RMS a_b",
                "zeta@47.9j",
                "end |x_f|",
                "end |u1|",
            ],
            physics,
        ),
    ]
}

pub fn text_tables(rows: &[Row]) -> String {
    let mut out = String::new();
    let titles = [
        "Like the paper's Tables III/IV (power: peak of |u1 s_f'| + |u2 s_r'|; RMS over the whole run)",
        "The physics beside it (tyre extension beyond its static compression: LIFT-OFF; end: max over the last second)",
    ];
    for ((header, cells), title) in tables(rows).iter().zip(titles) {
        let width =
            |c: usize| cells.iter().map(|r| r[c].chars().count()).chain([header[c].chars().count()]).max().unwrap_or(0);
        let widths: Vec<usize> = (0..header.len()).map(width).collect();
        writeln!(out, "{title}").unwrap();
        let line = |cells: Vec<String>| {
            let padded: Vec<String> = cells
                .iter()
                .zip(&widths)
                .enumerate()
                .map(|(i, (c, w))| {
                    let pad = w - c.chars().count();
                    if i == 0 {
                        format!("{c}{}", " ".repeat(pad))
                    } else {
                        format!("{}{c}", " ".repeat(pad))
                    }
                })
                .collect();
            padded.join("  ")
        };
        writeln!(out, "{}", line(header.iter().map(|h| h.to_string()).collect())).unwrap();
        writeln!(out, "{}", "-".repeat(widths.iter().sum::<usize>() + 2 * (widths.len() - 1))).unwrap();
        for row in cells {
            writeln!(out, "{}", line(row.clone())).unwrap();
        }
        writeln!(out).unwrap();
    }
    let s = rows.first().map(|r| &r.summary);
    if let Some(s) = s {
        writeln!(
            out,
            "static tyre compression: front {}, rear {}",
            si(s.static_tyre_deflection_front, "m"),
            si(s.static_tyre_deflection_rear, "m")
        )
        .unwrap();
    }
    out
}

pub fn markdown(rows: &[Row]) -> String {
    let mut out = String::new();
    for (header, cells) in tables(rows) {
        let escaped: Vec<String> = header.iter().map(|h| h.replace('|', "\\|")).collect();
        writeln!(out, "| {} |", escaped.join(" | ")).unwrap();
        writeln!(out, "|{}", " --- |".repeat(header.len())).unwrap();
        for row in cells {
            let escaped: Vec<String> = row.iter().map(|c| c.replace('|', "\\|")).collect();
            writeln!(out, "| {} |", escaped.join(" | ")).unwrap();
        }
        writeln!(out).unwrap();
    }
    out
}

/// Every figure of a row, by the column names of table.csv and table.json (SI units).
fn fields(row: &Row) -> Vec<(&'static str, f64)> {
    let s = &row.summary;
    let fields = vec![
        ("order", row.order.unwrap_or(f64::NAN)),
        ("step", row.step),
        ("steps", row.steps as f64),
        ("end_time", s.end_time),
        ("peak_x_b", s.peak_x_b),
        ("peak_x_b_time", s.peak_x_b_time),
        ("peak_phi", s.peak_phi),
        ("peak_phi_time", s.peak_phi_time),
        ("rms_x_b", s.rms_x_b),
        ("rms_phi", s.rms_phi),
        ("peak_u1", s.peak_u1),
        ("peak_u2", s.peak_u2),
        ("peak_power", s.peak_power),
        ("peak_power_time", s.peak_power_time),
        ("settling_time", s.settling_time),
        ("peak_suspension_travel_front", s.peak_suspension_travel_front),
        ("peak_suspension_travel_rear", s.peak_suspension_travel_rear),
        ("peak_tyre_extension_front", s.peak_tyre_extension_front),
        ("peak_tyre_extension_rear", s.peak_tyre_extension_rear),
        ("static_tyre_deflection_front", s.static_tyre_deflection_front),
        ("static_tyre_deflection_rear", s.static_tyre_deflection_rear),
        ("peak_a_b", s.peak_a_b),
        ("rms_a_b", s.rms_a_b),
        ("peak_x_f", s.peak_x_f),
        ("end_x_f", s.end_x_f),
        ("end_u1", s.end_u1),
        ("wheel_hop_damping", row.zeta.unwrap_or(f64::NAN)),
        ("wall_seconds", row.wall_seconds),
    ];
    let v = row.vehicle.clone().unwrap_or(VehicleSummary {
        airborne_time: [f64::NAN; 2],
        bump_stop_hits: [0; 2],
        peak_bump_stop_force: [f64::NAN; 2],
        saturated_time: [f64::NAN; 2],
        least_tyre_force: [f64::NAN; 2],
    });
    let mut fields = fields;
    fields.extend([
        ("airborne_time_front", v.airborne_time[0]),
        ("airborne_time_rear", v.airborne_time[1]),
        ("bump_stop_hits_front", v.bump_stop_hits[0] as f64),
        ("bump_stop_hits_rear", v.bump_stop_hits[1] as f64),
        ("peak_bump_stop_force_front", v.peak_bump_stop_force[0]),
        ("peak_bump_stop_force_rear", v.peak_bump_stop_force[1]),
        ("saturated_time_front", v.saturated_time[0]),
        ("saturated_time_rear", v.saturated_time[1]),
        ("least_tyre_force_front", v.least_tyre_force[0]),
        ("least_tyre_force_rear", v.least_tyre_force[1]),
    ]);
    fields
}

/// Shortest text that reads back to the same f64 ("NaN" where there is no value).
fn exact(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else {
        "NaN".into()
    }
}

pub fn csv(rows: &[Row]) -> String {
    let mut out = String::from("run,controller,step_source,settled,front_lift_off,rear_lift_off,diverged_at");
    if let Some(first) = rows.first() {
        for (name, _) in fields(first) {
            write!(out, ",{name}").unwrap();
        }
    }
    out.push('\n');
    for row in rows {
        let s = &row.summary;
        write!(
            out,
            "{},{},{},{},{},{},{}",
            row.name,
            row.controller.as_deref().unwrap_or(""),
            row.step_source,
            s.settled(),
            s.front_tyre_lifts_off(),
            s.rear_tyre_lifts_off(),
            row.diverged_at.map(exact).unwrap_or_default()
        )
        .unwrap();
        for (_, v) in fields(row) {
            write!(out, ",{}", exact(v)).unwrap();
        }
        out.push('\n');
    }
    out
}

fn json_string(text: &str) -> String {
    let mut out = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => write!(out, "\\u{:04x}", c as u32).unwrap(),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn json_number(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else {
        "null".into()
    }
}

pub fn json(rows: &[Row], options: &Options, total_seconds: f64) -> String {
    let mut out = String::from("{\n  \"scenario\": {");
    let scenario: Vec<String> = ["bump_height", "bump_length", "speed", "bump_time", "b1", "b2"]
        .iter()
        .map(|n| format!("{}: {}", json_string(n), json_number(super::plant_parameter(options, n))))
        .chain([format!("\"end_time\": {}", json_number(options.end))])
        .chain([format!("\"coupling\": {}", json_string(&format!("{:?}", options.coupling).to_lowercase()))])
        .collect();
    write!(out, "{}}},\n  \"wall_seconds\": {},\n  \"runs\": [\n", scenario.join(", "), json_number(total_seconds))
        .unwrap();
    let runs: Vec<String> = rows
        .iter()
        .map(|row| {
            let s = &row.summary;
            let mut items = vec![
                format!("\"run\": {}", json_string(&row.name)),
                format!("\"controller\": {}", row.controller.as_deref().map(json_string).unwrap_or("null".into())),
                format!("\"step_source\": {}", json_string(row.step_source)),
                format!("\"settled\": {}", s.settled()),
                format!("\"front_lift_off\": {}", s.front_tyre_lifts_off()),
                format!("\"rear_lift_off\": {}", s.rear_tyre_lifts_off()),
                format!("\"diverged_at\": {}", row.diverged_at.map(json_number).unwrap_or("null".into())),
            ];
            items.extend(fields(row).into_iter().map(|(n, v)| format!("{}: {}", json_string(n), json_number(v))));
            format!("    {{{}}}", items.join(", "))
        })
        .collect();
    write!(out, "{}\n  ]\n}}\n", runs.join(",\n")).unwrap();
    out
}
