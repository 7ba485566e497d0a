//! Build script of the member package `library/`: the interface tables of `src/lib.rs`
//! (`crate::generated`), generated from `src/interface` exactly as the root package's build.rs does
//! (the same modules; the packaging is the root's).

use std::env;
use std::path::PathBuf;

#[path = "../src/interface/mod.rs"]
#[allow(dead_code)]
mod interface;

/// The ride library's constants the interface declaration takes its defaults from, at the paths
/// they have in the crate (`crate::design::ride::...`).
#[path = "../src/design/ride/iso8608_band.rs"]
pub mod iso8608_band;
mod design {
    pub mod ride {
        pub use crate::iso8608_band;
    }
}

#[path = "../build/flat.rs"]
mod flat;
#[path = "../build/model_description.rs"]
#[allow(dead_code)]
mod model_description;
#[path = "../build/rust_tables.rs"]
mod rust_tables;

fn main() {
    let root = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR")).join("..");
    let out_dir = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    for watched in ["src/interface", "src/design/ride/iso8608_band.rs", "build", "library/build.rs"] {
        println!("cargo:rerun-if-changed={}", root.join(watched).display());
    }
    let version = env::var("CARGO_PKG_VERSION").unwrap_or_default();
    let tables = rust_tables::generate(&version);
    let path = out_dir.join("model_tables.rs");
    if std::fs::read(&path).map(|old| old != tables.as_bytes()).unwrap_or(true) {
        std::fs::write(&path, tables).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}
