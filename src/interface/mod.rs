//! The interface of every FMU, declared once in Rust: what its variables are, their defaults, units,
//! ranges and dependencies, and its default experiment.
//!
//! `build.rs` includes this module by path and generates from it the FMI 2.0 modelDescription.xml
//! of each FMU (serialized from typed structs), the documentation tables, the value-reference
//! constants and the typed block structs of `crate::generated`, and the runtime's variable tables.
//! A model reads its parameters through the typed block structs, so a variable a model needs and
//! its FMU does not declare is a compile error.

// The build scripts include this module too; the reasons are those of the same allows in src/lib.rs.
#![allow(
    clippy::doc_markdown,
    clippy::unreadable_literal,
    clippy::wildcard_imports,
    clippy::cast_precision_loss,
    reason = "the paper's symbols in prose, its printed digits, the declaration vocabulary imported whole"
)]

pub mod blocks;
pub mod fmus;
pub mod spec;
pub mod units;
pub mod vehicle;

/// The log categories every FMU offers (FMI 2.0 section 2.2.4), with their descriptions.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusError", "Calls refused with fmi2Error: wrong state, bad arguments, bad values"),
    ("logStatusWarning", "Calls that succeed with fmi2Warning"),
    ("logEvents", "Lifecycle: instantiate, initialization, reset, terminate"),
    ("logAll", "Every call"),
];
