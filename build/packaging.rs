//! Packaging: the FMU library linked into one shared object, zipped into `fmu/<Id>.fmu` per model,
//! and the C header of the exported ABI.
//!
//! The library is compiled as a static library by the member package `library/` (a
//! build-dependency of the root package, so it is ready when build.rs runs, in the same target
//! directory). Here it is linked into a shared object that exports the `fmi2*` functions only,
//! stripped:
//! - with zig (`zig cc -target x86_64-linux-gnu.2.17`) where zig is found, so that the binary loads
//!   on glibc 2.17 and later (RHEL 7 and every newer Linux);
//! - else with the system's `cc`, and a cargo warning: the binary then needs this machine's glibc.
//!
//! zig is looked for as `$HALFCAR_ZIG` (a command), `zig` or `python-zig` (the `ziglang` package) on
//! PATH, then `.venv/bin/python-zig` (tests/run.sh installs `ziglang` there). Nothing under `fmu/` is
//! rewritten when its bytes would not change, so a `cargo test` after a build leaves it alone.

use std::env;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The member package that compiles the FMU library as a static library.
pub const LIBRARY_PACKAGE: &str = "halfcar_fmu_library";

/// The glibc the shared object is linked against when zig is available: the oldest Rust's std
/// supports (x86_64-unknown-linux-gnu).
pub const GLIBC_BASELINE: &str = "2.17";

/// Libraries the Rust standard library needs (`rustc --print native-static-libs` of a staticlib on
/// x86_64-unknown-linux-gnu); with zig, its bundled libunwind replaces libgcc_s.
const SYSTEM_LIBS: &[&str] = &["-lgcc_s", "-lutil", "-lrt", "-lpthread", "-lm", "-ldl", "-lc"];
const ZIG_LIBS: &[&str] = &["-lunwind", "-lutil", "-lrt", "-lpthread", "-lm", "-ldl", "-lc"];

/// Writes `bytes` to `path` unless the file already holds exactly them (atomically: a temporary
/// file renamed into place).
pub fn write_if_changed(path: &Path, bytes: &[u8]) {
    if fs::read(path).is_ok_and(|old| old == bytes) {
        return;
    }
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let temporary = path.with_file_name(format!(".{name}.tmp"));
    fs::write(&temporary, bytes).unwrap_or_else(|e| panic!("{}: {e}", temporary.display()));
    fs::rename(&temporary, path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

/// The static library the member package produced: `lib<LIBRARY_PACKAGE>-<hash>.a` among the
/// host's dependencies (this build script lives in `<profile dir>/build/<pkg>-<hash>/`), the newest
/// if several builds left one.
pub fn static_library() -> PathBuf {
    let script = env::current_exe().expect("the build script knows its own path");
    let deps = script
        .parent()
        .and_then(Path::parent)
        .and_then(Path::parent)
        .map(|profile| profile.join("deps"))
        .expect("the build script lives in <profile>/build/<package>/");
    let prefix = format!("lib{LIBRARY_PACKAGE}-");
    let newest = fs::read_dir(&deps)
        .unwrap_or_else(|e| panic!("{}: {e}", deps.display()))
        .filter_map(Result::ok)
        .map(|entry| entry.path())
        .filter(|path| {
            let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
            name.starts_with(&prefix) && name.ends_with(".a")
        })
        .max_by_key(|path| fs::metadata(path).and_then(|m| m.modified()).ok());
    newest.unwrap_or_else(|| panic!("no {prefix}*.a in {}: the member package library/ was not built", deps.display()))
}

/// A zig that answers `zig version`, as the command and arguments to run `zig cc` with.
fn find_zig(manifest_dir: &Path) -> Option<Vec<String>> {
    println!("cargo:rerun-if-env-changed=HALFCAR_ZIG");
    let venv_bin = manifest_dir.join(".venv").join("bin");
    if venv_bin.is_dir() {
        println!("cargo:rerun-if-changed={}", venv_bin.display());
    }
    let mut candidates: Vec<String> = Vec::new();
    if let Ok(explicit) = env::var("HALFCAR_ZIG") {
        candidates.push(explicit);
    }
    candidates.push("zig".into());
    candidates.push("python-zig".into());
    candidates.push(venv_bin.join("python-zig").to_string_lossy().into_owned());
    candidates.into_iter().find_map(|program| {
        let answers = Command::new(&program).arg("version").output().is_ok_and(|o| o.status.success());
        answers.then(|| vec![program, "cc".into()])
    })
}

/// Links the static library `archive` into `<out_dir>/halfcar_fmu.so`, exporting the `fmi2*`
/// functions only, and returns its path.
pub fn link_fmu_library(manifest_dir: &Path, archive: &Path, out_dir: &Path) -> PathBuf {
    let exports = out_dir.join("exports.map");
    write_if_changed(&exports, b"{\n  global: fmi2*;\n  local: *;\n};\n");
    let library = out_dir.join("halfcar_fmu.so");
    let (mut command, libs) = if let Some(zig) = find_zig(manifest_dir) {
        let mut command = Command::new(&zig[0]);
        command.args(&zig[1..]).arg("-target").arg(format!("x86_64-linux-gnu.{GLIBC_BASELINE}"));
        (command, ZIG_LIBS)
    } else {
        println!(
            "cargo:warning=zig not found: the FMU binaries are linked with cc against this machine's glibc and will not load on an older Linux. For binaries that load on glibc {GLIBC_BASELINE} and later: pip install ziglang (tests/run.sh installs it into .venv), or set HALFCAR_ZIG to a zig command, then rebuild."
        );
        (Command::new(env::var("CC").unwrap_or_else(|_| "cc".into())), SYSTEM_LIBS)
    };
    command
        .arg("-shared")
        .arg("-o")
        .arg(&library)
        .arg("-Wl,--whole-archive")
        .arg(archive)
        .arg("-Wl,--no-whole-archive")
        .arg(format!("-Wl,--version-script={}", exports.display()))
        .args(["-Wl,--gc-sections", "-Wl,-z,relro,-z,now", "-Wl,-z,noexecstack", "-s"])
        .args(libs);
    let output = command.output().unwrap_or_else(|e| panic!("cannot run the linker {command:?}: {e}"));
    assert!(
        output.status.success(),
        "linking the FMU library failed: {command:?}\n{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    library
}

/// The files of `folder` (not its subfolders), by name in sorted order: an FMU's `resources/`.
/// No folder: no resources. A folder that is missing is not watched (cargo would count it as changed
/// at every build and rerun this script); build.rs watches `src/interface`, where it would appear.
pub fn resource_files(folder: &Path) -> Vec<(String, Vec<u8>)> {
    let Ok(entries) = fs::read_dir(folder) else { return Vec::new() };
    println!("cargo:rerun-if-changed={}", folder.display());
    let mut files: Vec<(String, Vec<u8>)> = entries
        .filter_map(Result::ok)
        .filter(|e| e.path().is_file())
        .map(|e| {
            let name = e.file_name().into_string().unwrap_or_else(|n| panic!("{n:?}: a resource name must be UTF-8"));
            let bytes = fs::read(e.path()).unwrap_or_else(|err| panic!("{}: {err}", e.path().display()));
            (name, bytes)
        })
        .collect();
    files.sort();
    files
}

/// fmu/<Id>.fmu: modelDescription.xml, binaries/linux64/<Id>.so, documentation/index.html and,
/// if the FMU has any, resources/<name> for each of `resources`.
pub fn package_fmu(
    fmu_dir: &Path,
    id: &str,
    model_description: &str,
    documentation: &str,
    binary: &[u8],
    resources: &[(String, Vec<u8>)],
) {
    let mut bytes = Vec::new();
    {
        let mut zip = zip::ZipWriter::new(std::io::Cursor::new(&mut bytes));
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default());
        let executable = options.unix_permissions(0o755);
        zip.start_file("modelDescription.xml", options).unwrap();
        zip.write_all(model_description.as_bytes()).unwrap();
        zip.add_directory("binaries/", options).unwrap();
        zip.add_directory("binaries/linux64/", options).unwrap();
        zip.start_file(format!("binaries/linux64/{id}.so"), executable).unwrap();
        zip.write_all(binary).unwrap();
        zip.add_directory("documentation/", options).unwrap();
        zip.start_file("documentation/index.html", options).unwrap();
        zip.write_all(documentation.as_bytes()).unwrap();
        if !resources.is_empty() {
            zip.add_directory("resources/", options).unwrap();
            for (name, bytes) in resources {
                zip.start_file(format!("resources/{name}"), options).unwrap();
                zip.write_all(bytes).unwrap();
            }
        }
        zip.finish().unwrap();
    }
    write_if_changed(&fmu_dir.join(format!("{id}.fmu")), &bytes);
}

/// The C header of the exported ABI, generated from the Rust declarations by cbindgen.
pub fn write_c_header(manifest_dir: &Path, include_dir: &Path) {
    fs::create_dir_all(include_dir).unwrap();
    let mut config = cbindgen::Config {
        language: cbindgen::Language::C,
        include_guard: Some("HALFCAR_FMI2_H".into()),
        header: Some(
            "/* The FMI 2.0 C ABI of the halfcar_fmu FMUs.\n   Generated by cbindgen from src/fmi2/types.rs and src/fmi2/abi.rs. Do not edit. */"
                .into(),
        ),
        usize_is_size_t: true,
        // Typedefs without struct tags, as the standard's headers declare them (fmi2FunctionTypes.h:
        // `typedef struct { ... } fmi2CallbackFunctions;`), so prototypes read as the standard's.
        style: cbindgen::Style::Type,
        sys_includes: vec!["stddef.h".into()],
        no_includes: true,
        ..Default::default()
    };
    config.parse.parse_deps = false;
    config.export.include = vec!["fmi2CallbackFunctions".into()];
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(manifest_dir.join("src/fmi2/types.rs"))
        .with_src(manifest_dir.join("src/fmi2/abi.rs"))
        .generate()
        .unwrap_or_else(|e| panic!("cbindgen: {e}"));
    let mut text = Vec::new();
    bindings.write(&mut text);
    write_if_changed(&include_dir.join("halfcar_fmi2.h"), &text);
}
