//! The README's variable table of the HalfCar FMU is the generated table, row for row.

use halfcar_fmu::fmi2::variables::{Causality, StartValue};
use halfcar_fmu::generated::halfcar::VARIABLES;

#[test]
fn readme_variable_table_matches_the_model_description() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let section = readme.split("## The HalfCar FMU").nth(1).expect("a HalfCar section");
    let section = section.split("\n## ").next().unwrap_or(section);
    let rows: Vec<Vec<String>> = section
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains(" | `"))
        .map(|l| l.trim_matches('|').split(" | ").map(|c| c.trim().to_string()).collect())
        .filter(|cells: &Vec<String>| cells[0].parse::<usize>().is_ok())
        .collect();
    assert_eq!(rows.len(), VARIABLES.len(), "README rows vs variables");
    for (index, (row, variable)) in rows.iter().zip(VARIABLES).enumerate() {
        assert_eq!(row[0], index.to_string());
        assert_eq!(row[1], format!("`{}`", variable.name));
        let causality = match variable.causality {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Local => "local",
        };
        assert_eq!(row[2], causality, "{}", variable.name);
        let start = match &variable.start {
            Some(StartValue::Real(v)) => Some(*v),
            _ => None,
        };
        if let Some(start) = start {
            assert_eq!(row[3].parse::<f64>().ok(), Some(start), "{} start", variable.name);
        }
        assert_eq!(row[4], variable.unit, "{} unit", variable.name);
    }
}
