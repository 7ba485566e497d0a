//! Build script: one declaration of every FMU's interface (`src/interface`, included here by path),
//! everything else generated from it, and the packaging.
//!
//! 1. Each FMU declared in `src/interface/fmus.rs` is flattened into its variables (build/flat.rs)
//!    and checked. From it come
//!    - `$OUT_DIR/model_tables.rs` (build/rust_tables.rs): the typed block structs, the
//!      value-reference constants and the runtime's variable tables, included as `crate::generated`;
//!    - the FMI 2.0 `modelDescription.xml` (build/model_description.rs), serialized from typed
//!      structs; its GUID is a hash of its own text, so it changes whenever the interface does;
//!    - the FMU's documentation page (build/documentation.rs);
//!    - its resources, the files of `src/interface/resources/<Id>/` (packaged as `resources/`).
//! 2. In a release build of the root package, the FMU library (src/lib.rs without the master), which
//!    cargo has compiled as a static library by then (the member package `library/` is a
//!    build-dependency of this one), is linked into one shared object (build/packaging.rs: with zig
//!    against glibc 2.17 where zig is found, else with `cc` and a cargo warning), zipped into
//!    `fmu/<Id>.fmu` per model, and the C header of the ABI is written to
//!    `fmu/include/halfcar_fmi2.h` (cbindgen).
//! 3. Right after, build/ssp.rs writes the SSP 1.0 closed loop `ssp/<Controller>Loop.ssp` of the
//!    plant with every controller, from the FMUs just packaged.
//!
//! The ModelStructure's dependencies are measured on the models themselves (build/model_structure.rs:
//! the FMU library is a build-dependency, so this script can run it). The member package `library/`
//! generates its own copy of the tables with library/build.rs.

use std::env;
use std::fs;
use std::path::PathBuf;

#[path = "src/interface/mod.rs"]
#[allow(dead_code)]
mod interface;

/// The ride library's constants the interface declaration takes its defaults from, at the paths
/// they have in the crate (`crate::design::ride::...`).
#[path = "src/design/ride/iso8608_band.rs"]
pub mod iso8608_band;
mod design {
    pub mod ride {
        pub use crate::iso8608_band;
    }
}

#[path = "build/documentation.rs"]
mod documentation;
#[path = "build/flat.rs"]
mod flat;
#[path = "build/model_description.rs"]
mod model_description;
#[path = "build/model_structure.rs"]
mod model_structure;
#[path = "build/packaging.rs"]
mod packaging;
#[path = "build/rust_tables.rs"]
mod rust_tables;
#[path = "build/ssp.rs"]
mod ssp;

fn main() {
    let manifest_dir = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let out_dir = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    for watched in ["src/interface", "build.rs", "build"] {
        println!("cargo:rerun-if-changed={}", manifest_dir.join(watched).display());
    }

    let version = env::var("CARGO_PKG_VERSION").unwrap_or_default();
    packaging::write_if_changed(&out_dir.join("model_tables.rs"), rust_tables::generate(&version).as_bytes());

    let release = env::var("PROFILE").is_ok_and(|p| p == "release");
    if !release {
        return;
    }
    let fmus: Vec<flat::FlatFmu> = interface::fmus::ALL.iter().map(|fmu| flat::flatten(fmu)).collect();
    let descriptions: Vec<model_description::ModelDescriptionXml> = fmus
        .iter()
        .map(|fmu| model_description::model_description(fmu, &version, Some(&model_structure::measure(fmu))))
        .collect();
    // The static library is a build-dependency: cargo reruns this script whenever it is rebuilt.
    let archive = packaging::static_library();
    let library = packaging::link_fmu_library(&manifest_dir, &archive, &out_dir);
    let binary = fs::read(&library).unwrap_or_else(|e| panic!("{}: {e}", library.display()));
    let fmu_dir = manifest_dir.join("fmu");
    fs::create_dir_all(&fmu_dir).unwrap_or_else(|e| panic!("{}: {e}", fmu_dir.display()));
    let pages = manifest_dir.join("src/interface/pages");
    let resources = manifest_dir.join("src/interface/resources");
    for (fmu, xml) in fmus.iter().zip(&descriptions) {
        let page = documentation::documentation_html(fmu, &pages);
        let files = packaging::resource_files(&resources.join(fmu.id()));
        packaging::package_fmu(&fmu_dir, fmu.id(), &xml.text, &page, &binary, &files);
    }
    // The closed loops of the plant and each controller: the road is not a controller.
    let loop_fmus: Vec<flat::FlatFmu> = interface::fmus::ALL
        .iter()
        .filter(|fmu| fmu.model_identifier != interface::fmus::ROAD.model_identifier)
        .map(|fmu| flat::flatten(fmu))
        .collect();
    let road = flat::flatten(&interface::fmus::ROAD);
    ssp::write_packages(&manifest_dir.join("ssp"), &fmu_dir, &loop_fmus, &road);
    packaging::write_c_header(&manifest_dir, &fmu_dir.join("include"));
}
