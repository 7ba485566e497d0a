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
//!   importers read (an SSP 1.0 `ssc:Annotation` holds any content): the controller's `held_step`
//!   (`src/interface/fmus.rs`: the step for a master that holds the inputs and passes the
//!   feedthrough one step late, as these importers' masters do) as libcosim's
//!   `osp:Algorithm/osp:FixedStepAlgorithm baseStepSize` on the DefaultExperiment, and as
//!   OMSimulator's `oms:SimulationInformation/oms:FixedStepMaster stepSize` on the system, which
//!   OMSimulator needs to open the system at all (without a master annotation it cannot tell the
//!   system's type: "[NewSystem] internal error");
//! - `resources/<Plant>.fmu`, `resources/<Controller>.fmu`: the FMUs just packaged in fmu/, copied
//!   byte for byte (stored, not recompressed).
//!
//! And for every such controller `ssp/<Controller>RoadLoop.ssp`, the three-FMU system: the same
//! loop with the road an FMU of its own, `Road` -> `HalfCar` (road_front, road_rear by name) <->
//! controller, and a parameter binding that sets HalfCar's built-in `bump_height` to 0 (an inline
//! `ssv:ParameterSet`, which libcosim and OMSimulator apply). The Road FMU keeps its defaults, the
//! paper's bump (eq. 1, the same declarations as HalfCar's), so the package reproduces the two-FMU
//! bump loop with the bump coming from the road FMU: a loop a user can check against the paper's
//! scenario before giving the road another profile (ISO 8608, a table: docs/ROAD.md).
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
    #[serde(rename = "@xmlns:ssv")]
    xmlns_ssv: &'static str,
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
    #[serde(rename = "ssd:ParameterBindings", skip_serializing_if = "Option::is_none")]
    parameter_bindings: Option<ParameterBindings>,
}

/// Start values of a component's parameters, inline (SSP 1.0 section 5.3.6, SSV).
#[derive(Serialize)]
struct ParameterBindings {
    #[serde(rename = "ssd:ParameterBinding")]
    binding: ParameterBinding,
}

#[derive(Serialize)]
struct ParameterBinding {
    #[serde(rename = "ssd:ParameterValues")]
    values: ParameterValues,
}

#[derive(Serialize)]
struct ParameterValues {
    #[serde(rename = "ssv:ParameterSet")]
    set: ParameterSet,
}

#[derive(Serialize)]
struct ParameterSet {
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "ssv:Parameters")]
    parameters: Parameters,
}

#[derive(Serialize)]
struct Parameters {
    #[serde(rename = "ssv:Parameter")]
    parameters: Vec<ParameterXml>,
}

#[derive(Serialize)]
struct ParameterXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "ssv:Real")]
    real: RealValue,
}

#[derive(Serialize)]
struct RealValue {
    #[serde(rename = "@value")]
    value: String,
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

/// The road's outputs -> the plant's inputs of the same name.
fn road_connections<'a>(road: &'a FlatFmu, plant: &'a FlatFmu) -> Vec<Connection<'a>> {
    let plant_inputs: BTreeSet<&str> = variables(plant, Causality::Input).map(|v| v.name.as_str()).collect();
    variables(road, Causality::Output)
        .filter(|v| plant_inputs.contains(v.name.as_str()))
        .map(|v| Connection { from: road.id(), from_connector: &v.name, to: plant.id(), to_connector: &v.name })
        .collect()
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

/// A system: its name, its components in order, its connections, and the Real parameters it
/// binds (component, name, value).
struct Loop<'a> {
    name: String,
    plant: &'a FlatFmu,
    controller: &'a FlatFmu,
    components: Vec<&'a FlatFmu>,
    links: Vec<Connection<'a>>,
    bindings: Vec<(&'a str, &'static str, f64)>,
}

/// SystemStructure.ssd of `system`.
fn system_structure(system: &Loop) -> String {
    let (plant, controller, links) = (system.plant, system.controller, &system.links);
    let name = system.name.clone();
    let connected = |id: &str, var: &str| links.iter().any(|c| c.to == id && c.to_connector == var);
    let mut used_units = BTreeSet::new();
    let mut components = Vec::new();
    for fmu in system.components.iter().copied() {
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
        let bound: Vec<ParameterXml> = system
            .bindings
            .iter()
            .filter(|(component, _, _)| *component == id)
            .map(|(_, name, value)| ParameterXml { name, real: RealValue { value: format!("{value:?}") } })
            .collect();
        components.push(Component {
            name: id,
            source: format!("resources/{id}.fmu"),
            kind: "application/x-fmu-sharedlibrary",
            connectors: Connectors { connectors },
            parameter_bindings: (!bound.is_empty()).then(|| ParameterBindings {
                binding: ParameterBinding {
                    values: ParameterValues {
                        set: ParameterSet {
                            version: "1.0",
                            name: format!("{}Parameters", id),
                            parameters: Parameters { parameters: bound },
                        },
                    },
                },
            }),
        });
    }
    // The plant inputs that `from` drives.
    let driven = |from: &str| -> Vec<&str> {
        links.iter().filter(|c| c.from == from && c.to == plant.id()).map(|c| c.to_connector).collect()
    };
    // The loop's step is the controller's step for the SSP masters, which hold the inputs and pass
    // the feedthrough one step late (the plant's own is for the plant alone).
    let step = format!("{:?}", controller.fmu.default_experiment.held_step);
    let ssd = SystemStructureDescription {
        xmlns_ssc: "http://ssp-standard.org/SSP1/SystemStructureCommon",
        xmlns_ssd: "http://ssp-standard.org/SSP1/SystemStructureDescription",
        xmlns_osp: OSP_NAMESPACE,
        xmlns_oms: OMS_NAMESPACE,
        xmlns_ssv: "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
        version: "1.0",
        name: name.clone(),
        generation_tool: format!("halfcar_fmu {} (build.rs)", env!("CARGO_PKG_VERSION")),
        system: System {
            name,
            description: format!(
                "Closed loop: {} measures the outputs of {} by name and drives its inputs {}{}",
                controller.id(),
                plant.id(),
                driven(controller.id()).join(", "),
                match system.components.iter().find(|c| c.id() != plant.id() && c.id() != controller.id()) {
                    Some(road) => format!(
                        "; {} drives {} (its built-in bump height bound to 0)",
                        road.id(),
                        driven(road.id()).join(", ")
                    ),
                    None => String::new(),
                }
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
    ssd.serialize(serializer).unwrap_or_else(|e| panic!("{}: SystemStructure.ssd: {e}", system.name));
    text.push('\n');
    text
}

/// Writes ssp/<Controller>Loop.ssp and ssp/<Controller>RoadLoop.ssp for every controller among
/// `fmus`, from the FMUs in `fmu_dir` (a package whose bytes would not change is left alone).
pub fn write_packages(ssp_dir: &Path, fmu_dir: &Path, fmus: &[FlatFmu], road: &FlatFmu) {
    let plant = fmus.iter().find(|f| f.id() == PLANT).unwrap_or_else(|| panic!("no {PLANT} FMU declared"));
    std::fs::create_dir_all(ssp_dir).unwrap();
    for controller in fmus.iter().filter(|f| f.id() != PLANT) {
        let links = connections(plant, controller);
        if links.is_empty() {
            continue;
        }
        let two = Loop {
            name: format!("{}Loop", controller.id()),
            plant,
            controller,
            components: vec![plant, controller],
            links: connections(plant, controller),
            bindings: Vec::new(),
        };
        let three = Loop {
            name: format!("{}RoadLoop", controller.id()),
            plant,
            controller,
            components: vec![road, plant, controller],
            links: road_connections(road, plant).into_iter().chain(links).collect(),
            bindings: vec![(plant.id(), "bump_height", 0.0)],
        };
        for system in [two, three] {
            write_package(ssp_dir, fmu_dir, &system);
        }
    }
}

fn write_package(ssp_dir: &Path, fmu_dir: &Path, system: &Loop) {
    let ssd = system_structure(system);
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
        for id in system.components.iter().map(|c| c.id()) {
            let fmu = std::fs::read(fmu_dir.join(format!("{id}.fmu"))).unwrap();
            zip.start_file(format!("resources/{id}.fmu"), stored).unwrap();
            zip.write_all(&fmu).unwrap();
        }
        zip.finish().unwrap();
    }
    crate::packaging::write_if_changed(&ssp_dir.join(format!("{}.ssp", system.name)), &bytes);
}
