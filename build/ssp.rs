//! SSP 1.0 closed-loop packages, written by build.rs right after the FMUs are packaged.
//!
//! For every controller (every FMU source other than the plant that has an input named like a plant
//! output and an output named like a plant input: discovered from `modelDescription/*.xml`, nothing
//! hard-coded) this writes `ssp/<Controller>Loop.ssp`, a zip with
//! - `SystemStructure.ssd`: one system with the two components, connected by name: each plant
//!   output -> the controller input of the same name, each controller output -> the plant input of
//!   the same name (u1, u2); units from the same table as the FMUs' UnitDefinitions; a
//!   DefaultExperiment with the plant's stop time;
//! - `resources/<Plant>.fmu`, `resources/<Controller>.fmu`: the FMUs just packaged in fmu/, copied
//!   byte for byte (stored, not recompressed).
//!
//! Connectors: every plant output (so an SSP tool can plot all of them), and only the *connected*
//! inputs of either component. An SSP may declare unconnected input connectors, but fmpy's SSP
//! master (fmpy.ssp.ssd.get_connections) then wires the unconnected input to whatever connection it
//! looked at last, so the references x_b_ref, phi_ref and the plant's road_front, road_rear are left
//! out: they keep their start values (0).

use super::{base_unit, xml_escape, FmuSource};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::fs;
use std::io::Write as _;
use std::path::Path;

/// The plant's model identifier.
pub const PLANT: &str = "HalfCar";

struct Connection<'a> {
    from: &'a str,
    from_connector: &'a str,
    to: &'a str,
    to_connector: &'a str,
}

fn variables<'a>(source: &'a FmuSource, causality: &str) -> Vec<&'a super::VariableSource> {
    source.variables.iter().filter(|v| v.causality == causality).collect()
}

/// The connections by name between the plant and a controller; empty if `controller` is not one.
fn connections<'a>(plant: &'a FmuSource, controller: &'a FmuSource) -> Vec<Connection<'a>> {
    let plant_outputs: BTreeSet<&str> = variables(plant, "output").iter().map(|v| v.name.as_str()).collect();
    let plant_inputs: BTreeSet<&str> = variables(plant, "input").iter().map(|v| v.name.as_str()).collect();
    let measured: Vec<Connection> = variables(controller, "input")
        .into_iter()
        .filter(|v| plant_outputs.contains(v.name.as_str()))
        .map(|v| Connection { from: &plant.model_identifier, from_connector: &v.name, to: &controller.model_identifier, to_connector: &v.name })
        .collect();
    let actuated: Vec<Connection> = variables(controller, "output")
        .into_iter()
        .filter(|v| plant_inputs.contains(v.name.as_str()))
        .map(|v| Connection { from: &controller.model_identifier, from_connector: &v.name, to: &plant.model_identifier, to_connector: &v.name })
        .collect();
    if measured.is_empty() || actuated.is_empty() {
        return Vec::new();
    }
    measured.into_iter().chain(actuated).collect()
}

fn connector(out: &mut String, v: &super::VariableSource) {
    let unit = v.unit.as_deref().map(|u| format!(r#" unit="{}""#, xml_escape(u))).unwrap_or_default();
    writeln!(
        out,
        r#"          <ssd:Connector name="{}" kind="{}" description="{}"><ssc:{}{unit}/></ssd:Connector>"#,
        xml_escape(&v.name),
        v.causality,
        xml_escape(&v.description),
        v.var_type
    )
    .unwrap();
}

/// SystemStructure.ssd of the loop of `plant` and `controller`.
fn system_structure(plant: &FmuSource, controller: &FmuSource, links: &[Connection]) -> String {
    let name = format!("{}Loop", controller.model_identifier);
    let connected = |id: &str, var: &str| links.iter().any(|c| c.to == id && c.to_connector == var);
    let mut units = BTreeSet::new();
    let mut out = String::new();
    writeln!(
        out,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="{name}" generationTool="halfcar_fmu {} (build.rs)">
  <ssd:System name="{name}" description="Closed loop: {} measures the outputs of {} by name and drives its inputs {}">
    <ssd:Elements>"#,
        env!("CARGO_PKG_VERSION"),
        controller.model_identifier,
        plant.model_identifier,
        links.iter().filter(|c| c.to == plant.model_identifier).map(|c| c.to_connector).collect::<Vec<_>>().join(", ")
    )
    .unwrap();
    for source in [plant, controller] {
        let id = &source.model_identifier;
        writeln!(out, r#"      <ssd:Component name="{id}" source="resources/{id}.fmu" type="application/x-fmu-sharedlibrary">"#).unwrap();
        out.push_str("        <ssd:Connectors>\n");
        for v in &source.variables {
            let wanted = match v.causality.as_str() {
                "input" => connected(id, &v.name),
                "output" => id == PLANT || links.iter().any(|c| c.from == id && c.from_connector == v.name),
                _ => false,
            };
            if wanted {
                connector(&mut out, v);
                units.extend(v.unit.as_deref());
            }
        }
        out.push_str("        </ssd:Connectors>\n      </ssd:Component>\n");
    }
    out.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for c in links {
        writeln!(
            out,
            r#"      <ssd:Connection startElement="{}" startConnector="{}" endElement="{}" endConnector="{}"/>"#,
            c.from, c.from_connector, c.to, c.to_connector
        )
        .unwrap();
    }
    out.push_str("    </ssd:Connections>\n  </ssd:System>\n  <ssd:Units>\n");
    for unit in &units {
        let exponents = base_unit(unit).unwrap();
        writeln!(out, r#"    <ssc:Unit name="{}"><ssc:BaseUnit {exponents}/></ssc:Unit>"#, xml_escape(unit)).unwrap();
    }
    writeln!(
        out,
        "  </ssd:Units>\n  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"{}\"/>\n</ssd:SystemStructureDescription>",
        plant.stop_time
    )
    .unwrap();
    out
}

/// Writes ssp/<Controller>Loop.ssp for every controller among `sources`, from the FMUs in `fmu_dir`.
/// Returns the names of the packages written.
pub fn write_packages(ssp_dir: &Path, fmu_dir: &Path, sources: &[&FmuSource]) -> Vec<String> {
    let plant = sources
        .iter()
        .find(|s| s.model_identifier == PLANT)
        .unwrap_or_else(|| panic!("no modelDescription/{PLANT}.xml"));
    fs::create_dir_all(ssp_dir).unwrap();
    let mut written = Vec::new();
    for controller in sources.iter().filter(|s| s.model_identifier != PLANT) {
        let links = connections(plant, controller);
        if links.is_empty() {
            continue;
        }
        let name = format!("{}Loop", controller.model_identifier);
        let ssd = system_structure(plant, controller, &links);
        let temporary = ssp_dir.join(format!(".{name}.ssp.tmp"));
        {
            let mut zip = zip::ZipWriter::new(fs::File::create(&temporary).unwrap());
            let deflated = zip::write::SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Deflated)
                .last_modified_time(zip::DateTime::default());
            let stored = deflated.compression_method(zip::CompressionMethod::Stored);
            zip.start_file("SystemStructure.ssd", deflated).unwrap();
            zip.write_all(ssd.as_bytes()).unwrap();
            zip.add_directory("resources/", deflated).unwrap();
            for id in [&plant.model_identifier, &controller.model_identifier] {
                let fmu = fs::read(fmu_dir.join(format!("{id}.fmu"))).unwrap();
                zip.start_file(format!("resources/{id}.fmu"), stored).unwrap();
                zip.write_all(&fmu).unwrap();
            }
            zip.finish().unwrap();
        }
        fs::rename(&temporary, ssp_dir.join(format!("{name}.ssp"))).unwrap();
        written.push(name);
    }
    written
}
