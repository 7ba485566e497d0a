//! The FMI 2.0 modelDescription.xml of an FMU, serialized from typed structs that follow the
//! standard's schema (fmi2ModelDescription.xsd and the files it includes), element and attribute
//! order included.

use crate::flat::{FlatFmu, FlatVariable};
use crate::interface::spec::{Causality, StartValue, VarType, Variability};
use crate::interface::{units, LOG_CATEGORIES};
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, BTreeSet};

/// The dependencies of an FMU's unknowns measured on its model (build/model_structure.rs): for every
/// output and state derivative, by value reference, the continuous states and inputs it depends on
/// (FMI 2.0 section 2.2.8, the knowns of continuous-time and event mode).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Structure {
    pub continuous: BTreeMap<usize, Vec<usize>>,
}

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
struct FmiModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'static str,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: String,
    #[serde(rename = "@variableNamingConvention")]
    variable_naming_convention: &'static str,
    #[serde(rename = "@numberOfEventIndicators")]
    number_of_event_indicators: usize,
    #[serde(rename = "ModelExchange", skip_serializing_if = "Option::is_none")]
    model_exchange: Option<ModelExchange>,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions")]
    unit_definitions: UnitDefinitions,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
}

#[derive(Serialize)]
struct ModelExchange {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@completedIntegratorStepNotNeeded")]
    completed_integrator_step_not_needed: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: bool,
}

#[derive(Serialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@canInterpolateInputs")]
    can_interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    can_run_asynchronuously: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: bool,
}

#[derive(Serialize)]
struct UnitDefinitions {
    #[serde(rename = "Unit")]
    units: Vec<Unit>,
}

#[derive(Serialize)]
struct Unit {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "BaseUnit")]
    base_unit: BaseUnit,
}

/// The exponents of the SI base units (absent: 0).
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
struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<Category>,
}

#[derive(Serialize)]
struct Category {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: Number,
    #[serde(rename = "@stopTime")]
    stop_time: Number,
    #[serde(rename = "@stepSize")]
    step_size: Number,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<ScalarVariable>,
}

#[derive(Serialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: usize,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "@causality")]
    causality: &'static str,
    #[serde(rename = "@variability")]
    variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<&'static str>,
    #[serde(rename = "Real", skip_serializing_if = "Option::is_none")]
    real: Option<RealType>,
    #[serde(rename = "Integer", skip_serializing_if = "Option::is_none")]
    integer: Option<IntegerType>,
    #[serde(rename = "Boolean", skip_serializing_if = "Option::is_none")]
    boolean: Option<BooleanType>,
    #[serde(rename = "String", skip_serializing_if = "Option::is_none")]
    string: Option<StringType>,
}

#[derive(Serialize)]
struct RealType {
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<Number>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<Number>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<Number>,
    #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
    derivative: Option<usize>,
}

#[derive(Serialize)]
struct IntegerType {
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<i64>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<i64>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<i32>,
}

#[derive(Serialize)]
struct BooleanType {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<bool>,
}

#[derive(Serialize)]
struct StringType {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<&'static str>,
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs", skip_serializing_if = "Option::is_none")]
    outputs: Option<Unknowns>,
    #[serde(rename = "Derivatives", skip_serializing_if = "Option::is_none")]
    derivatives: Option<Unknowns>,
    #[serde(rename = "InitialUnknowns", skip_serializing_if = "Option::is_none")]
    initial_unknowns: Option<Unknowns>,
}

#[derive(Serialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    /// 1-based index into ModelVariables.
    #[serde(rename = "@index")]
    index: usize,
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// A Real attribute, written in Rust's shortest round-trip form (`1e-11`, not `0.00000000001`).
#[derive(Clone, Copy)]
struct Number(f64);

impl Serialize for Number {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&format!("{:?}", self.0))
    }
}

fn finite(x: f64) -> Option<Number> {
    x.is_finite().then_some(Number(x))
}

fn scalar_variable(index: usize, v: &FlatVariable) -> ScalarVariable {
    let initial = match v.causality {
        Causality::Parameter => Some("exact"),
        Causality::CalculatedParameter | Causality::Output => Some("calculated"),
        _ => None,
    };
    let unit = (!v.unit.is_empty()).then_some(v.unit);
    let mut sv = ScalarVariable {
        name: v.name.clone(),
        value_reference: index,
        description: v.description.clone(),
        causality: causality_name(v.causality),
        variability: variability_name(v.variability),
        initial,
        real: None,
        integer: None,
        boolean: None,
        string: None,
    };
    match v.var_type {
        VarType::Real => {
            let start = match v.start {
                Some(StartValue::Real(x)) => Some(Number(x)),
                _ => None,
            };
            sv.real = Some(RealType {
                unit,
                min: finite(v.min),
                max: finite(v.max),
                start,
                derivative: v.derivative_of.map(|x| x + 1),
            });
        }
        VarType::Integer => {
            let start = match v.start {
                Some(StartValue::Integer(i)) => Some(i),
                _ => None,
            };
            // Integer bounds are declared as whole numbers; the checks in flat.rs keep them in range.
            #[allow(clippy::cast_possible_truncation)]
            let bound = |x: f64| x.is_finite().then_some(x as i64);
            sv.integer = Some(IntegerType { min: bound(v.min), max: bound(v.max), start });
        }
        VarType::Boolean => {
            let start = match v.start {
                Some(StartValue::Boolean(b)) => Some(b),
                _ => None,
            };
            sv.boolean = Some(BooleanType { start });
        }
        VarType::String => {
            let start = match v.start {
                Some(StartValue::String(s)) => Some(s),
                _ => None,
            };
            sv.string = Some(StringType { start });
        }
    }
    sv
}

fn unknowns(indices: impl Iterator<Item = (usize, Option<String>)>) -> Option<Unknowns> {
    let unknowns: Vec<Unknown> = indices.map(|(i, dependencies)| Unknown { index: i + 1, dependencies }).collect();
    (!unknowns.is_empty()).then_some(Unknowns { unknowns })
}

/// The ModelStructure (FMI 2.0 section 2.2.8). With the measured `structure`:
/// - Outputs and Derivatives: the continuous states and inputs each depends on;
/// - InitialUnknowns (outputs, calculated parameters, states, derivatives): the knowns of
///   initialization mode are the inputs and the variables with initial="exact", here the parameters.
///   Every state starts at 0 (initial="calculated", independent of any known), so at the start an
///   unknown is its continuous-time dependence on the inputs: it depends on those inputs and, through
///   their coefficients and the built-in road, on the parameters (declared for all of them: the
///   models read every parameter of their FMU into those coefficients); an unknown that depends on
///   no input is identically 0 at the start (a state, x_b - b1 phi - x_f, a controller output
///   without feedthrough) and depends on nothing. A calculated parameter depends on the parameters.
///
/// Without it (the GUID's text, the member package's tables): the declared input dependencies of
/// the outputs only.
fn model_structure(fmu: &FlatFmu, structure: Option<&Structure>) -> ModelStructure {
    let list = |deps: &[usize]| deps.iter().map(|d| (d + 1).to_string()).collect::<Vec<_>>().join(" ");
    let measured = |i: usize| -> Vec<usize> {
        let deps = structure
            .and_then(|s| s.continuous.get(&i))
            .unwrap_or_else(|| panic!("{}: {} not measured", fmu.id(), fmu.variables[i].name));
        let mut deps = deps.clone();
        deps.sort_unstable();
        deps
    };
    let outputs = fmu.with_causality(Causality::Output).into_iter().map(|i| match structure {
        Some(_) => (i, Some(list(&measured(i)))),
        None => (i, Some(list(&fmu.variables[i].depends_on))),
    });
    let derivatives = fmu.derivatives().into_iter().map(|i| (i, structure.map(|_| list(&measured(i)))));
    let parameters = fmu.with_causality(Causality::Parameter);
    let inputs: BTreeSet<usize> = fmu.with_causality(Causality::Input).into_iter().collect();
    let initial = (0..fmu.variables.len())
        .filter(|i| {
            let v = &fmu.variables[*i];
            matches!(v.causality, Causality::Output | Causality::CalculatedParameter)
                || v.state
                || v.derivative_of.is_some()
        })
        .map(|i| {
            let v = &fmu.variables[i];
            let deps = structure.map(|_| {
                if v.causality == Causality::CalculatedParameter {
                    return list(&parameters);
                }
                if v.state {
                    return String::new();
                }
                let on_inputs: Vec<usize> = measured(i).into_iter().filter(|k| inputs.contains(k)).collect();
                if on_inputs.is_empty() {
                    return String::new();
                }
                let mut all: Vec<usize> = on_inputs.into_iter().chain(parameters.iter().copied()).collect();
                all.sort_unstable();
                list(&all)
            });
            (i, deps)
        });
    ModelStructure {
        outputs: unknowns(outputs),
        derivatives: unknowns(derivatives),
        initial_unknowns: unknowns(initial),
    }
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

/// The text of the modelDescription.xml and its GUID.
pub struct ModelDescriptionXml {
    pub guid: String,
    pub text: String,
}

/// The modelDescription.xml of one FMU, with the measured `structure` in its ModelStructure. Its
/// GUID is a hash of its text with the GUID left empty and without the measured structure (which
/// the member package, building the binary, cannot know yet), so it changes whenever the
/// interface does.
pub fn model_description(fmu: &FlatFmu, version: &str, structure: Option<&Structure>) -> ModelDescriptionXml {
    let id = fmu.id();
    let used_units: BTreeSet<&'static str> = fmu.variables.iter().map(|v| v.unit).filter(|u| !u.is_empty()).collect();
    let mut description = FmiModelDescription {
        fmi_version: "2.0",
        model_name: id,
        guid: String::new(),
        description: fmu.fmu.description,
        generation_tool: format!("halfcar_fmu {version} (build.rs)"),
        variable_naming_convention: "flat",
        number_of_event_indicators: fmu.fmu.event_indicators,
        model_exchange: fmu.fmu.model_exchange.then_some(ModelExchange {
            model_identifier: id,
            completed_integrator_step_not_needed: true,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        }),
        co_simulation: CoSimulation {
            model_identifier: id,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: true,
            max_output_derivative_order: 1,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        },
        unit_definitions: UnitDefinitions {
            units: used_units.into_iter().map(|name| Unit { name, base_unit: base_unit(name) }).collect(),
        },
        log_categories: LogCategories {
            categories: LOG_CATEGORIES.iter().map(|(name, description)| Category { name, description }).collect(),
        },
        default_experiment: DefaultExperiment {
            start_time: Number(0.0),
            stop_time: Number(fmu.fmu.default_experiment.stop_time),
            step_size: Number(fmu.fmu.default_experiment.step_size),
        },
        model_variables: ModelVariables {
            variables: fmu.variables.iter().enumerate().map(|(i, v)| scalar_variable(i, v)).collect(),
        },
        model_structure: model_structure(fmu, None),
    };
    let serialize = |d: &FmiModelDescription| {
        let mut text = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let mut serializer = quick_xml::se::Serializer::new(&mut text);
        serializer.indent(' ', 2);
        d.serialize(serializer).unwrap_or_else(|e| panic!("{id}: modelDescription.xml: {e}"));
        text.push('\n');
        text
    };
    let digest = Sha256::digest(serialize(&description).as_bytes());
    let hex: String = digest.iter().take(16).map(|b| format!("{b:02x}")).collect();
    description.guid = format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32]);
    description.model_structure = model_structure(fmu, structure);
    ModelDescriptionXml { guid: description.guid.clone(), text: serialize(&description) }
}
