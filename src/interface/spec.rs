//! The vocabulary of an FMU's interface: variables in the terms of FMI 2.0 (section 2.2.7), grouped
//! in blocks that several FMUs share, and the FMU that lists its blocks.
//!
//! Everything here is `const`: the declarations in [`super::blocks`] and [`super::fmus`] are data
//! that both the crate and `build.rs` compile (build.rs includes this module by path), so the
//! modelDescription.xml, the Rust value-reference constants, the typed block structs, the
//! documentation tables and the runtime's variable table all come from one declaration.

/// `causality` of a ScalarVariable (FMI 2.0, section 2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
}

/// `variability` of a ScalarVariable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// The base type of a ScalarVariable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

/// The start value of a variable (parameters and inputs must have one, FMI 2.0 section 2.2.7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StartValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'static str),
}

/// What an output depends on directly (the `dependencies` of its ModelStructure entry).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dependencies {
    /// No input (the output is a function of the states, parameters and time only).
    None,
    /// Every input of the FMU (a controller with direct feedthrough).
    AllInputs,
    /// The inputs named.
    Inputs(&'static [&'static str]),
}

/// One scalar variable. Value references are assigned by position when an FMU lists its blocks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub var_type: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub start: Option<StartValue>,
    /// SI unit (`""`: dimensionless or none), one of [`super::units::UNITS`].
    pub unit: &'static str,
    /// Inclusive range of a Real or Integer: the values the FMU accepts (infinite: unbounded).
    pub min: f64,
    pub max: f64,
    /// A continuous state of the model (Model Exchange), in the order of `Model::states()`.
    pub state: bool,
    /// Direct dependencies of an output on inputs.
    pub depends_on: Dependencies,
    pub description: &'static str,
}

impl Variable {
    const fn new(name: &'static str, var_type: VarType, causality: Causality, variability: Variability) -> Variable {
        Variable {
            name,
            var_type,
            causality,
            variability,
            start: None,
            unit: "",
            min: f64::NEG_INFINITY,
            max: f64::INFINITY,
            state: false,
            depends_on: Dependencies::None,
            description: "",
        }
    }

    /// The accepted range `[min, max]`, both bounds included.
    #[must_use]
    pub const fn range(mut self, min: f64, max: f64) -> Variable {
        self.min = min;
        self.max = max;
        self
    }

    #[must_use]
    pub const fn unit(mut self, unit: &'static str) -> Variable {
        self.unit = unit;
        self
    }

    #[must_use]
    pub const fn describe(mut self, description: &'static str) -> Variable {
        self.description = description;
        self
    }

    /// A parameter that may change between communication steps.
    #[must_use]
    pub const fn tunable(mut self) -> Variable {
        self.variability = Variability::Tunable;
        self
    }

    /// A continuous state of the model (its derivative `der(name)` is added for Model Exchange).
    #[must_use]
    pub const fn state(mut self) -> Variable {
        self.state = true;
        self
    }

    #[must_use]
    pub const fn depends_on(mut self, dependencies: Dependencies) -> Variable {
        self.depends_on = dependencies;
        self
    }

    /// The Rust name of the variable in a typed block struct: lower case, `(`/`)` dropped.
    #[must_use]
    pub fn field_name(&self) -> String {
        self.name.to_ascii_lowercase().replace(['(', ')'], "")
    }
}

/// A fixed Real parameter.
#[must_use]
pub const fn parameter(name: &'static str, start: f64, unit: &'static str, description: &'static str) -> Variable {
    let mut v = Variable::new(name, VarType::Real, Causality::Parameter, Variability::Fixed);
    v.start = Some(StartValue::Real(start));
    v.unit = unit;
    v.description = description;
    v
}

/// A fixed Integer parameter.
#[must_use]
pub const fn integer_parameter(name: &'static str, start: i32, description: &'static str) -> Variable {
    let mut v = Variable::new(name, VarType::Integer, Causality::Parameter, Variability::Fixed);
    v.start = Some(StartValue::Integer(start));
    v.description = description;
    v
}

/// A fixed Boolean parameter.
#[must_use]
pub const fn boolean_parameter(name: &'static str, start: bool, description: &'static str) -> Variable {
    let mut v = Variable::new(name, VarType::Boolean, Causality::Parameter, Variability::Fixed);
    v.start = Some(StartValue::Boolean(start));
    v.description = description;
    v
}

/// A fixed String parameter.
#[must_use]
pub const fn string_parameter(name: &'static str, start: &'static str, description: &'static str) -> Variable {
    let mut v = Variable::new(name, VarType::String, Causality::Parameter, Variability::Fixed);
    v.start = Some(StartValue::String(start));
    v.description = description;
    v
}

/// A continuous Real input, starting at 0.
#[must_use]
pub const fn input(name: &'static str, unit: &'static str, description: &'static str) -> Variable {
    let mut v = Variable::new(name, VarType::Real, Causality::Input, Variability::Continuous);
    v.start = Some(StartValue::Real(0.0));
    v.unit = unit;
    v.description = description;
    v
}

/// A continuous Real output.
#[must_use]
pub const fn output(name: &'static str, unit: &'static str, description: &'static str) -> Variable {
    let mut v = Variable::new(name, VarType::Real, Causality::Output, Variability::Continuous);
    v.unit = unit;
    v.description = description;
    v
}

/// A local continuous Real state (Model Exchange), not an output.
#[must_use]
pub const fn local_state(name: &'static str, unit: &'static str, description: &'static str) -> Variable {
    let mut v = Variable::new(name, VarType::Real, Causality::Local, Variability::Continuous);
    v.unit = unit;
    v.description = description;
    v.state = true;
    v
}

/// A Real calculated parameter (a result of the design, fixed after initialization).
#[must_use]
pub const fn calculated(name: &'static str, unit: &'static str, description: &'static str) -> Variable {
    let mut v = Variable::new(name, VarType::Real, Causality::CalculatedParameter, Variability::Fixed);
    v.unit = unit;
    v.description = description;
    v
}

/// An Integer calculated parameter.
#[must_use]
pub const fn calculated_integer(name: &'static str, description: &'static str) -> Variable {
    let mut v = Variable::new(name, VarType::Integer, Causality::CalculatedParameter, Variability::Fixed);
    v.description = description;
    v
}

/// Variables that belong together and are declared once for every FMU that has them (the plant
/// parameters, a controller's measured signals). `rust_name` names the typed struct build.rs
/// generates for it (`generated::blocks::<rust_name>`, one field per variable).
#[derive(Clone, Copy, Debug)]
pub struct Block {
    pub rust_name: &'static str,
    pub variables: &'static [Variable],
}

/// One part of an FMU's list of variables.
#[derive(Clone, Copy, Debug)]
pub enum Part {
    Block(&'static Block),
    /// `count` local continuous states `<prefix>1 .. <prefix><count>` (a controller's x_c).
    States {
        prefix: &'static str,
        count: usize,
        description: &'static str,
    },
}

/// The DefaultExperiment of an FMU: the communication step at which its documented use (the plant
/// alone, or a controller closing the loop around the plant) is within its stated accuracy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    pub stop_time: f64,
    /// The DefaultExperiment step: the largest at which the loop with a sequential master that
    /// passes first-order input derivatives stays within 1 % of its continuous reference.
    pub step_size: f64,
    /// The step for a master that holds the inputs over each step and, like the SSP masters of
    /// libcosim and fmpy, passes the direct feedthrough one step late (a parallel master): the one
    /// the SSPs declare. Within 1 % of the continuous reference with libcosim's fixed-step
    /// algorithm (tests/python/test_libcosim.py).
    pub held_step: f64,
}

/// One FMU: its identity, its default experiment and its variables, block by block, in value
/// reference order.
#[derive(Clone, Copy, Debug)]
pub struct Fmu {
    pub model_identifier: &'static str,
    /// Offers Model Exchange as well as co-simulation: a continuous-time model (possibly without
    /// states: outputs that are functions of time and inputs). A sampled-data model does not.
    pub model_exchange: bool,
    pub description: &'static str,
    pub default_experiment: Experiment,
    /// `numberOfEventIndicators` (Model Exchange): the length of fmi2GetEventIndicators' array.
    pub event_indicators: usize,
    pub parts: &'static [Part],
}
