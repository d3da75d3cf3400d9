//! `cargo run --release --bin package`: builds the FMU binaries (release) and
//! writes dist/<modelIdentifier>.fmu (FMI 2.0) and dist/fmi3/<modelIdentifier>.fmu (FMI 3.0,
//! the same binary), plus a copy of each generated modelDescription.xml under
//! modelDescription/ (FMI 3.0: modelDescription/fmi3/) for reading on the web.
//! The inert FMUs (benchmark floor, FMI 2.0 only) go to dist/bench/. The copies under
//! modelDescription/ are rewritten only with `--descriptions` (a test checks they are current).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use frictionfmu::model::Model;
use frictionfmu::models::inert::{InertController, InertPlant};
use frictionfmu::models::{FrictionController, LuGreBallScrew};

struct Fmu {
    identifier: &'static str,
    /// The cdylib crate under fmus/ that exports this model.
    crate_name: &'static str,
    model_description: &'static str,
    model_description_fmi3: &'static str,
    /// Shipped FMU (dist/ and dist/fmi3/) or benchmark floor (dist/bench/).
    shipped: bool,
}

fn fmu<M: Model>(crate_name: &'static str, shipped: bool) -> Fmu {
    Fmu {
        identifier: M::INFO.model_identifier,
        crate_name,
        model_description: M::MODEL_DESCRIPTION,
        model_description_fmi3: M::MODEL_DESCRIPTION_FMI3,
        shipped,
    }
}

fn main() {
    if let Err(message) = run() {
        eprintln!("package: {message}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let fmus = [
        fmu::<LuGreBallScrew>("lugre_ball_screw_fmu", true),
        fmu::<FrictionController>("friction_controller_fmu", true),
        fmu::<InertPlant>("inert_plant_fmu", false),
        fmu::<InertController>("inert_controller_fmu", false),
    ];
    let write_descriptions = std::env::args().any(|a| a == "--descriptions");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut build = Command::new(cargo);
    build.current_dir(&root).args(["build", "--release", "--lib"]);
    for f in &fmus {
        build.args(["-p", f.crate_name]);
    }
    let status = build.status().map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err(format!("cargo build failed ({status})"));
    }
    // The binaries sit next to this program: target/release/.
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let release_dir = exe.parent().ok_or("no target directory")?;
    for f in &fmus {
        let library = release_dir.join(format!("lib{}.so", f.identifier));
        let dist = if f.shipped { root.join("dist") } else { root.join("dist").join("bench") };
        std::fs::create_dir_all(&dist).map_err(|e| format!("{}: {e}", dist.display()))?;
        let binary = std::fs::read(&library).map_err(|e| format!("{}: {e}", library.display()))?;
        let mut archives = vec![(dist, f.model_description, "linux64")];
        if f.shipped {
            // FMI 3.0 names platforms by architecture and OS (section 2.5.1.4).
            archives.push((root.join("dist").join("fmi3"), f.model_description_fmi3, "x86_64-linux"));
        }
        for (directory, description, platform) in archives {
            std::fs::create_dir_all(&directory).map_err(|e| format!("{}: {e}", directory.display()))?;
            let path = directory.join(format!("{}.fmu", f.identifier));
            let binary_path = format!("binaries/{platform}/{}.so", f.identifier);
            write_fmu(&path, description, &binary_path, &binary)?;
            println!("wrote {} ({} bytes)", path.display(), std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0));
        }
        if f.shipped && write_descriptions {
            write_description(&root.join("modelDescription"), f.identifier, f.model_description)?;
            write_description(&root.join("modelDescription").join("fmi3"), f.identifier, f.model_description_fmi3)?;
        }
    }
    Ok(())
}

fn write_description(directory: &Path, identifier: &str, description: &str) -> Result<(), String> {
    std::fs::create_dir_all(directory).map_err(|e| format!("{}: {e}", directory.display()))?;
    let copy = directory.join(format!("{identifier}.xml"));
    std::fs::write(&copy, description).map_err(|e| format!("{}: {e}", copy.display()))
}

fn write_fmu(path: &Path, model_description: &str, binary_path: &str, binary: &[u8]) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let entries: [(String, &[u8]); 2] = [
        ("modelDescription.xml".into(), model_description.as_bytes()),
        // Forward slashes, as the FMI standard requires of zip paths.
        (binary_path.to_string(), binary),
    ];
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options).map_err(|e| format!("{name}: {e}"))?;
        zip.write_all(bytes).map_err(|e| format!("{name}: {e}"))?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    Ok(())
}
