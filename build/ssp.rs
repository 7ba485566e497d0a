//! SSP 1.0 closed-loop packages, written by build.rs right after the FMUs are packaged.
//!
//! For every controller (every FMU other than the plant that has an input named like a plant output
//! and an output named like a plant input: found from the interface, nothing hard-coded) this
//! writes `ssp/<Controller>Loop.ssp`, a zip with
//! - `SystemStructure.ssd`: one system with the two components, connected by name: each plant
//!   output -> the controller input of the same name, each controller output -> the plant input of
//!   the same name (u1, u2); units from the same table as the FMUs' UnitDefinitions; a
//!   DefaultExperiment with the plant's stop time;
//! - the communication step, which SSP 1.0 has no attribute for, in the vendor annotations the
//!   importers read (SSP 1.0 section 2.x: `ssc:Annotation` holds any content): the controller's
//!   DefaultExperiment step (`src/interface/fmus.rs`) as libcosim's
//!   `osp:Algorithm/osp:FixedStepAlgorithm baseStepSize` on the DefaultExperiment, and as
//!   OMSimulator's `oms:SimulationInformation/oms:FixedStepMaster stepSize` on the system, which
//!   OMSimulator needs to open the system at all (without a master annotation it cannot tell the
//!   system's type: "[NewSystem] internal error");
//! - `resources/<Plant>.fmu`, `resources/<Controller>.fmu`: the FMUs just packaged in fmu/, copied
//!   byte for byte (stored, not recompressed).
//!
//! Connectors: every plant output (so an SSP tool can plot all of them), and only the *connected*
//! inputs of either component. An SSP may declare unconnected input connectors, but fmpy's SSP
//! master (fmpy.ssp.ssd.get_connections) then wires the unconnected input to whatever connection it
//! looked at last, so the references x_b_ref, phi_ref and the plant's road_front, road_rear are left
//! out: they keep their start values (0).

use crate::flat::{FlatFmu, FlatVariable};
use crate::interface::spec::Causality;
use crate::interface::units;
use serde::Serialize;
use std::collections::BTreeSet;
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

/// Namespaces of the vendor annotations (as the importers write them themselves; both match tags
/// by these prefixes).
const OSP_NAMESPACE: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";
const OMS_NAMESPACE: &str = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";

#[derive(Serialize)]
#[serde(rename = "ssd:SystemStructureDescription")]
struct SystemStructureDescription {
    #[serde(rename = "@xmlns:ssc")]
    xmlns_ssc: &'static str,
    #[serde(rename = "@xmlns:ssd")]
    xmlns_ssd: &'static str,
    #[serde(rename = "@xmlns:osp")]
    xmlns_osp: &'static str,
    #[serde(rename = "@xmlns:oms")]
    xmlns_oms: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@generationTool")]
    generation_tool: String,
    #[serde(rename = "ssd:System")]
    system: System,
    #[serde(rename = "ssd:Units")]
    units: Units,
    #[serde(rename = "ssd:DefaultExperiment")]
    default_experiment: DefaultExperiment,
}

#[derive(Serialize)]
struct System {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "ssd:Elements")]
    elements: Elements,
    #[serde(rename = "ssd:Connections")]
    connections: Connections,
    #[serde(rename = "ssd:Annotations")]
    annotations: SystemAnnotations,
}

#[derive(Serialize)]
struct SystemAnnotations {
    #[serde(rename = "ssc:Annotation")]
    annotation: OmsAnnotation,
}

/// OMSimulator's master: its fixed-step co-simulation master "oms-ma" (SystemWC.cpp).
#[derive(Serialize)]
struct OmsAnnotation {
    #[serde(rename = "@type")]
    kind: &'static str,
    #[serde(rename = "oms:Annotations")]
    annotations: OmsAnnotations,
}

#[derive(Serialize)]
struct OmsAnnotations {
    #[serde(rename = "oms:SimulationInformation")]
    simulation_information: OmsSimulationInformation,
}

#[derive(Serialize)]
struct OmsSimulationInformation {
    #[serde(rename = "oms:FixedStepMaster")]
    master: OmsFixedStepMaster,
}

#[derive(Serialize)]
struct OmsFixedStepMaster {
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@stepSize")]
    step_size: String,
}

#[derive(Serialize)]
struct ExperimentAnnotations {
    #[serde(rename = "ssc:Annotation")]
    annotation: OspAnnotation,
}

/// libcosim's algorithm: its fixed-step (parallel) algorithm (ssp_parser.cpp).
#[derive(Serialize)]
struct OspAnnotation {
    #[serde(rename = "@type")]
    kind: &'static str,
    #[serde(rename = "osp:Algorithm")]
    algorithm: OspAlgorithm,
}

#[derive(Serialize)]
struct OspAlgorithm {
    #[serde(rename = "osp:FixedStepAlgorithm")]
    fixed_step: OspFixedStepAlgorithm,
}

#[derive(Serialize)]
struct OspFixedStepAlgorithm {
    #[serde(rename = "@baseStepSize")]
    base_step_size: String,
}

#[derive(Serialize)]
struct Elements {
    #[serde(rename = "ssd:Component")]
    components: Vec<Component>,
}

#[derive(Serialize)]
struct Component {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@source")]
    source: String,
    #[serde(rename = "@type")]
    kind: &'static str,
    #[serde(rename = "ssd:Connectors")]
    connectors: Connectors,
}

#[derive(Serialize)]
struct Connectors {
    #[serde(rename = "ssd:Connector")]
    connectors: Vec<Connector>,
}

#[derive(Serialize)]
struct Connector {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@kind")]
    kind: &'static str,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "ssc:Real")]
    real: RealConnector,
}

#[derive(Serialize)]
struct RealConnector {
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
}

#[derive(Serialize)]
struct Connections {
    #[serde(rename = "ssd:Connection")]
    connections: Vec<ConnectionXml>,
}

#[derive(Serialize)]
struct ConnectionXml {
    #[serde(rename = "@startElement")]
    start_element: String,
    #[serde(rename = "@startConnector")]
    start_connector: String,
    #[serde(rename = "@endElement")]
    end_element: String,
    #[serde(rename = "@endConnector")]
    end_connector: String,
}

#[derive(Serialize)]
struct Units {
    #[serde(rename = "ssc:Unit")]
    units: Vec<Unit>,
}

#[derive(Serialize)]
struct Unit {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "ssc:BaseUnit")]
    base_unit: BaseUnit,
}

#[derive(Serialize, Default)]
struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "Option::is_none")]
    kg: Option<i32>,
    #[serde(rename = "@m", skip_serializing_if = "Option::is_none")]
    m: Option<i32>,
    #[serde(rename = "@s", skip_serializing_if = "Option::is_none")]
    s: Option<i32>,
    #[serde(rename = "@rad", skip_serializing_if = "Option::is_none")]
    rad: Option<i32>,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: &'static str,
    #[serde(rename = "@stopTime")]
    stop_time: String,
    #[serde(rename = "ssd:Annotations")]
    annotations: ExperimentAnnotations,
}

fn variables(fmu: &FlatFmu, causality: Causality) -> impl Iterator<Item = &FlatVariable> {
    fmu.variables.iter().filter(move |v| v.causality == causality)
}

/// The connections by name between the plant and a controller; empty if `controller` is not one.
fn connections<'a>(plant: &'a FlatFmu, controller: &'a FlatFmu) -> Vec<Connection<'a>> {
    let plant_outputs: BTreeSet<&str> = variables(plant, Causality::Output).map(|v| v.name.as_str()).collect();
    let plant_inputs: BTreeSet<&str> = variables(plant, Causality::Input).map(|v| v.name.as_str()).collect();
    let measured: Vec<Connection> = variables(controller, Causality::Input)
        .filter(|v| plant_outputs.contains(v.name.as_str()))
        .map(|v| Connection { from: plant.id(), from_connector: &v.name, to: controller.id(), to_connector: &v.name })
        .collect();
    let actuated: Vec<Connection> = variables(controller, Causality::Output)
        .filter(|v| plant_inputs.contains(v.name.as_str()))
        .map(|v| Connection { from: controller.id(), from_connector: &v.name, to: plant.id(), to_connector: &v.name })
        .collect();
    if measured.is_empty() || actuated.is_empty() {
        return Vec::new();
    }
    measured.into_iter().chain(actuated).collect()
}

fn base_unit(unit: &str) -> BaseUnit {
    let mut base = BaseUnit::default();
    for (name, exponent) in units::base_units(unit).unwrap_or(&[]) {
        let slot = match *name {
            "kg" => &mut base.kg,
            "m" => &mut base.m,
            "s" => &mut base.s,
            "rad" => &mut base.rad,
            other => panic!("unit {unit}: base unit {other} is not handled"),
        };
        *slot = Some(*exponent);
    }
    base
}

/// SystemStructure.ssd of the loop of `plant` and `controller`.
fn system_structure(plant: &FlatFmu, controller: &FlatFmu, links: &[Connection]) -> String {
    let name = format!("{}Loop", controller.id());
    let connected = |id: &str, var: &str| links.iter().any(|c| c.to == id && c.to_connector == var);
    let mut used_units = BTreeSet::new();
    let mut components = Vec::new();
    for fmu in [plant, controller] {
        let id = fmu.id();
        let mut connectors = Vec::new();
        for v in &fmu.variables {
            let kind = match v.causality {
                Causality::Input if connected(id, &v.name) => "input",
                Causality::Output
                    if id == PLANT || links.iter().any(|c| c.from == id && c.from_connector == v.name) =>
                {
                    "output"
                }
                _ => continue,
            };
            if !v.unit.is_empty() {
                used_units.insert(v.unit);
            }
            connectors.push(Connector {
                name: v.name.clone(),
                kind,
                description: v.description.clone(),
                real: RealConnector { unit: (!v.unit.is_empty()).then_some(v.unit) },
            });
        }
        components.push(Component {
            name: id,
            source: format!("resources/{id}.fmu"),
            kind: "application/x-fmu-sharedlibrary",
            connectors: Connectors { connectors },
        });
    }
    let driven: Vec<&str> = links.iter().filter(|c| c.to == plant.id()).map(|c| c.to_connector).collect();
    // The loop's step is the controller's (the plant's own is for the plant alone).
    let step = format!("{:?}", controller.fmu.default_experiment.step_size);
    let ssd = SystemStructureDescription {
        xmlns_ssc: "http://ssp-standard.org/SSP1/SystemStructureCommon",
        xmlns_ssd: "http://ssp-standard.org/SSP1/SystemStructureDescription",
        xmlns_osp: OSP_NAMESPACE,
        xmlns_oms: OMS_NAMESPACE,
        version: "1.0",
        name: name.clone(),
        generation_tool: format!("halfcar_fmu {} (build.rs)", env!("CARGO_PKG_VERSION")),
        system: System {
            name,
            description: format!(
                "Closed loop: {} measures the outputs of {} by name and drives its inputs {}",
                controller.id(),
                plant.id(),
                driven.join(", ")
            ),
            elements: Elements { components },
            connections: Connections {
                connections: links
                    .iter()
                    .map(|c| ConnectionXml {
                        start_element: c.from.to_string(),
                        start_connector: c.from_connector.to_string(),
                        end_element: c.to.to_string(),
                        end_connector: c.to_connector.to_string(),
                    })
                    .collect(),
            },
            annotations: SystemAnnotations {
                annotation: OmsAnnotation {
                    kind: "org.openmodelica",
                    annotations: OmsAnnotations {
                        simulation_information: OmsSimulationInformation {
                            master: OmsFixedStepMaster { description: "oms-ma", step_size: step.clone() },
                        },
                    },
                },
            },
        },
        units: Units { units: used_units.into_iter().map(|name| Unit { name, base_unit: base_unit(name) }).collect() },
        default_experiment: DefaultExperiment {
            start_time: "0",
            stop_time: format!("{}", plant.fmu.default_experiment.stop_time),
            annotations: ExperimentAnnotations {
                annotation: OspAnnotation {
                    kind: "com.opensimulationplatform",
                    algorithm: OspAlgorithm { fixed_step: OspFixedStepAlgorithm { base_step_size: step } },
                },
            },
        },
    };
    let mut text = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let mut serializer = quick_xml::se::Serializer::new(&mut text);
    serializer.indent(' ', 2);
    ssd.serialize(serializer).unwrap_or_else(|e| panic!("{}: SystemStructure.ssd: {e}", controller.id()));
    text.push('\n');
    text
}

/// Writes ssp/<Controller>Loop.ssp for every controller among `fmus`, from the FMUs in `fmu_dir`
/// (a package whose bytes would not change is left alone).
pub fn write_packages(ssp_dir: &Path, fmu_dir: &Path, fmus: &[FlatFmu]) {
    let plant = fmus.iter().find(|f| f.id() == PLANT).unwrap_or_else(|| panic!("no {PLANT} FMU declared"));
    std::fs::create_dir_all(ssp_dir).unwrap();
    for controller in fmus.iter().filter(|f| f.id() != PLANT) {
        let links = connections(plant, controller);
        if links.is_empty() {
            continue;
        }
        let ssd = system_structure(plant, controller, &links);
        let mut bytes = Vec::new();
        {
            let mut zip = zip::ZipWriter::new(std::io::Cursor::new(&mut bytes));
            let deflated = zip::write::SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Deflated)
                .last_modified_time(zip::DateTime::default());
            let stored = deflated.compression_method(zip::CompressionMethod::Stored);
            zip.start_file("SystemStructure.ssd", deflated).unwrap();
            zip.write_all(ssd.as_bytes()).unwrap();
            zip.add_directory("resources/", deflated).unwrap();
            for id in [plant.id(), controller.id()] {
                let fmu = std::fs::read(fmu_dir.join(format!("{id}.fmu"))).unwrap();
                zip.start_file(format!("resources/{id}.fmu"), stored).unwrap();
                zip.write_all(&fmu).unwrap();
            }
            zip.finish().unwrap();
        }
        crate::packaging::write_if_changed(&ssp_dir.join(format!("{}Loop.ssp", controller.id())), &bytes);
    }
}
