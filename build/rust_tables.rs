//! The Rust side of the interface (`$OUT_DIR/model_tables.rs`, included as `crate::generated`):
//! - `blocks::<RustName>`: one typed struct per block, with `read`/`write` at a base value
//!   reference and, where every variable has a start value, `Default` from those values;
//! - per FMU a module with one constant per value reference (upper-cased name), one constant per
//!   block (its first value reference), `<block>(values)` / `set_<block>(values, &block)` typed
//!   accessors, the runtime's variable table `VARIABLES` and `INFO`.

use crate::flat::{FlatFmu, FlatVariable};
use crate::interface::spec::{Block, Causality, StartValue, VarType, Variability};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

/// `der(x_f)` -> `DER_X_F`, `PlantParameters` -> `PLANT_PARAMETERS`.
pub fn constant_name(name: &str) -> String {
    let mut out = String::new();
    let mut previous_lower = false;
    for c in name.chars() {
        if c.is_ascii_uppercase() && previous_lower {
            out.push('_');
        }
        previous_lower = c.is_ascii_lowercase() || c.is_ascii_digit();
        out.push(if c.is_ascii_alphanumeric() { c.to_ascii_uppercase() } else { '_' });
    }
    out.trim_matches('_').to_string()
}

/// The upper-cased variable name as the value-reference constant (`I_pitch` -> `I_PITCH`,
/// `ws_omega_B` -> `WS_OMEGA_B`).
fn variable_constant(name: &str) -> String {
    let mapped: String =
        name.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_uppercase() } else { '_' }).collect();
    mapped.trim_matches('_').to_string()
}

fn snake_name(rust_name: &str) -> String {
    constant_name(rust_name).to_ascii_lowercase()
}

fn rust_f64(x: f64) -> String {
    if x == f64::INFINITY {
        "f64::INFINITY".into()
    } else if x == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else {
        format!("{x:?}")
    }
}

fn field_type(t: VarType) -> &'static str {
    match t {
        VarType::Real => "f64",
        VarType::Integer => "i32",
        VarType::Boolean => "bool",
        VarType::String => "String",
    }
}

fn start_literal(start: &Option<StartValue>) -> String {
    match start {
        None => "None".into(),
        Some(StartValue::Real(x)) => format!("Some(StartValue::Real({}))", rust_f64(*x)),
        Some(StartValue::Integer(i)) => format!("Some(StartValue::Integer({i}))"),
        Some(StartValue::Boolean(b)) => format!("Some(StartValue::Boolean({b}))"),
        Some(StartValue::String(s)) => format!("Some(StartValue::String({s:?}))"),
    }
}

/// `base + i` as generated code (`base` alone for the first variable).
fn offset(i: usize) -> String {
    if i == 0 {
        "base".into()
    } else {
        format!("base + {i}")
    }
}

fn block_struct(out: &mut String, block: &Block) {
    let name = block.rust_name;
    writeln!(out, "    /// The `{name}` block (declared in `src/interface`): one field per variable, in order.")
        .unwrap();
    writeln!(out, "    #[derive(Clone, Debug, PartialEq)]\n    pub struct {name} {{").unwrap();
    for v in block.variables {
        let unit = if v.unit.is_empty() { String::new() } else { format!(" ({})", v.unit) };
        writeln!(out, "        /// `{}`: {}{unit}", v.name, v.description.replace('\n', " ")).unwrap();
        writeln!(out, "        pub {}: {},", v.field_name(), field_type(v.var_type)).unwrap();
    }
    writeln!(out, "    }}\n\n    impl {name} {{").unwrap();
    writeln!(
        out,
        "        /// Number of variables in the block.\n        pub const LEN: usize = {};",
        block.variables.len()
    )
    .unwrap();
    writeln!(out, "        /// The variable names, in order.").unwrap();
    let names: Vec<String> = block.variables.iter().map(|v| format!("{:?}", v.name)).collect();
    writeln!(out, "        pub const NAMES: [&'static str; {}] = [{}];", names.len(), names.join(", ")).unwrap();
    writeln!(out, "        /// The block's values in `values`, the block starting at value reference `base`.").unwrap();
    writeln!(
        out,
        "        #[must_use]\n        pub fn read(values: &Values, base: usize) -> {name} {{\n            {name} {{"
    )
    .unwrap();
    for (i, v) in block.variables.iter().enumerate() {
        let getter = match v.var_type {
            VarType::Real => "real",
            VarType::Integer => "integer",
            VarType::Boolean => "boolean",
            VarType::String => "string",
        };
        let suffix = if v.var_type == VarType::String { ".to_string()" } else { "" };
        writeln!(out, "                {}: values.{getter}({}){suffix},", v.field_name(), offset(i)).unwrap();
    }
    writeln!(out, "            }}\n        }}").unwrap();
    writeln!(out, "        /// Writes the block into `values` at value reference `base`.").unwrap();
    writeln!(out, "        pub fn write(&self, values: &mut Values, base: usize) {{").unwrap();
    for (i, v) in block.variables.iter().enumerate() {
        let value = match v.var_type {
            VarType::Real => format!("Value::Real(self.{})", v.field_name()),
            VarType::Integer => format!("Value::Integer(self.{})", v.field_name()),
            VarType::Boolean => format!("Value::Boolean(self.{})", v.field_name()),
            VarType::String => format!("Value::String(self.{}.clone())", v.field_name()),
        };
        writeln!(out, "            values.set({}, {value});", offset(i)).unwrap();
    }
    writeln!(out, "        }}").unwrap();
    writeln!(out, "        /// Checks every Real and Integer field against its declared range.").unwrap();
    writeln!(out, "        pub fn check(&self) -> Result<(), String> {{").unwrap();
    for v in block.variables {
        let value = match v.var_type {
            VarType::Real => format!("self.{}", v.field_name()),
            VarType::Integer => format!("f64::from(self.{})", v.field_name()),
            _ => continue,
        };
        writeln!(
            out,
            "            crate::fmi2::variables::check_range({:?}, {value}, {}, {}, {:?})?;",
            v.name,
            rust_f64(v.min),
            rust_f64(v.max),
            v.unit
        )
        .unwrap();
    }
    writeln!(out, "            Ok(())\n        }}\n    }}\n").unwrap();
    if block.variables.iter().all(|v| v.start.is_some()) {
        writeln!(out, "    impl Default for {name} {{\n        /// The declared start values.\n        fn default() -> {name} {{\n            {name} {{").unwrap();
        for v in block.variables {
            let value = match v.start {
                Some(StartValue::Real(x)) => rust_f64(x),
                Some(StartValue::Integer(i)) => i.to_string(),
                Some(StartValue::Boolean(b)) => b.to_string(),
                Some(StartValue::String(s)) => format!("{s:?}.to_string()"),
                None => unreachable!(),
            };
            writeln!(out, "                {}: {value},", v.field_name()).unwrap();
        }
        writeln!(out, "            }}\n        }}\n    }}\n").unwrap();
    }
}

fn variable_row(v: &FlatVariable) -> String {
    let causality = match v.causality {
        Causality::Parameter => "Parameter",
        Causality::CalculatedParameter => "CalculatedParameter",
        Causality::Input => "Input",
        Causality::Output => "Output",
        Causality::Local => "Local",
    };
    let variability = match v.variability {
        Variability::Constant => "Constant",
        Variability::Fixed => "Fixed",
        Variability::Tunable => "Tunable",
        Variability::Discrete => "Discrete",
        Variability::Continuous => "Continuous",
    };
    format!(
        "        VariableInfo {{ name: {:?}, var_type: VarType::{:?}, causality: Causality::{causality}, variability: Variability::{variability}, start: {}, min: {}, max: {}, unit: {:?}, description: {:?} }},",
        v.name,
        v.var_type,
        start_literal(&v.start),
        rust_f64(v.min),
        rust_f64(v.max),
        v.unit,
        v.description,
    )
}

fn list(indices: &[usize]) -> String {
    indices.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")
}

fn fmu_module(out: &mut String, fmu: &FlatFmu, guid: &str) {
    let id = fmu.id();
    let module = id.to_lowercase();
    writeln!(out, "/// The interface of the `{id}` FMU (declared in `src/interface/fmus.rs`).").unwrap();
    writeln!(out, "pub mod {module} {{\n    #[allow(unused_imports)]\n    use super::blocks;\n    use crate::fmi2::variables::*;\n").unwrap();
    let mut constants = BTreeSet::new();
    for (index, v) in fmu.variables.iter().enumerate() {
        let name = variable_constant(&v.name);
        assert!(constants.insert(name.clone()), "{id}: two variables give the constant {name}");
        writeln!(out, "    /// `{}`: {}", v.name, v.description.replace('\n', " ")).unwrap();
        writeln!(out, "    pub const {name}: usize = {index};").unwrap();
    }
    for placed in &fmu.blocks {
        let rust_name = placed.block.rust_name;
        let name = constant_name(rust_name);
        let snake = snake_name(rust_name);
        // Two parts of one FMU may use the same block struct only once.
        assert!(constants.insert(name.clone()), "{id}: the block constant {name} clashes with another name");
        writeln!(out, "\n    /// First value reference of the `{rust_name}` block.").unwrap();
        writeln!(out, "    pub const {name}: usize = {};", placed.base).unwrap();
        writeln!(out, "    /// The `{rust_name}` block of this FMU.").unwrap();
        writeln!(out, "    #[must_use]\n    pub fn {snake}(values: &Values) -> blocks::{rust_name} {{\n        blocks::{rust_name}::read(values, {name})\n    }}").unwrap();
        writeln!(out, "    /// Writes the `{rust_name}` block of this FMU.").unwrap();
        writeln!(out, "    pub fn set_{snake}(values: &mut Values, block: &blocks::{rust_name}) {{\n        block.write(values, {name});\n    }}").unwrap();
    }
    writeln!(out, "\n    pub static VARIABLES: &[VariableInfo] = &[").unwrap();
    for v in &fmu.variables {
        writeln!(out, "{}", variable_row(v)).unwrap();
    }
    writeln!(out, "    ];\n").unwrap();
    let states = fmu.states();
    let derivatives: Vec<usize> = states
        .iter()
        .map(|s| {
            fmu.variables.iter().position(|v| v.derivative_of == Some(*s)).expect("every state has its derivative")
        })
        .collect();
    let inputs = fmu.with_causality(Causality::Input);
    let computed_on_read: Vec<String> = fmu
        .variables
        .iter()
        .map(|v| ((v.state && v.causality == Causality::Local) || v.derivative_of.is_some()).to_string())
        .collect();
    writeln!(
        out,
        "    pub static INFO: ModelInfo = ModelInfo {{ model_identifier: {id:?}, guid: {guid:?}, variables: VARIABLES, states: &[{}], derivatives: &[{}], inputs: &[{}], computed_on_read: &[{}], default_step: {}, model_exchange: {}, event_indicators: {} }};\n}}\n",
        list(&states),
        list(&derivatives),
        list(&inputs),
        computed_on_read.join(", "),
        rust_f64(fmu.fmu.default_experiment.step_size),
        fmu.fmu.model_exchange,
        fmu.fmu.event_indicators,
    )
    .unwrap();
}

/// The whole generated file.
pub fn rust_tables(fmus: &[FlatFmu], guids: &[&str], blocks: &BTreeMap<&'static str, &'static Block>) -> String {
    let mut out = String::from("// Generated by build.rs from src/interface. Do not edit.\n\n");
    out.push_str("/// The typed structs of the interface blocks.\npub mod blocks {\n    use crate::fmi2::variables::{Value, Values};\n\n");
    for block in blocks.values() {
        block_struct(&mut out, block);
    }
    out.push_str("}\n\n");
    for (fmu, guid) in fmus.iter().zip(guids) {
        fmu_module(&mut out, fmu, guid);
    }
    out
}

/// The generated file for every FMU of the interface (both build scripts write it).
pub fn generate(version: &str) -> String {
    let fmus: Vec<FlatFmu> = crate::interface::fmus::ALL.iter().map(|fmu| crate::flat::flatten(fmu)).collect();
    let descriptions: Vec<crate::model_description::ModelDescriptionXml> =
        fmus.iter().map(|fmu| crate::model_description::model_description(fmu, version, None)).collect();
    let blocks = crate::flat::blocks_by_name(&fmus);
    let guids: Vec<&str> = descriptions.iter().map(|d| d.guid.as_str()).collect();
    rust_tables(&fmus, &guids, &blocks)
}
