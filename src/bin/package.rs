//! `cargo run --release --bin package`: builds the FMU binaries (release) and
//! writes dist/<modelIdentifier>.fmu, plus a copy of each generated
//! modelDescription.xml under modelDescription/ for reading on the web.
//! The inert FMUs (benchmark floor) go to dist/bench/. The copies under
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
    /// Shipped FMU (dist/) or benchmark floor (dist/bench/).
    shipped: bool,
}

fn fmu<M: Model>(crate_name: &'static str, shipped: bool) -> Fmu {
    Fmu { identifier: M::INFO.model_identifier, crate_name, model_description: M::MODEL_DESCRIPTION, shipped }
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
        let path = dist.join(format!("{}.fmu", f.identifier));
        write_fmu(&path, f, &library)?;
        if f.shipped && write_descriptions {
            std::fs::create_dir_all(root.join("modelDescription")).map_err(|e| e.to_string())?;
            let copy = root.join("modelDescription").join(format!("{}.xml", f.identifier));
            std::fs::write(&copy, f.model_description).map_err(|e| format!("{}: {e}", copy.display()))?;
        }
        println!("wrote {} ({} bytes)", path.display(), std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0));
    }
    Ok(())
}

fn write_fmu(path: &Path, fmu: &Fmu, library: &Path) -> Result<(), String> {
    let binary = std::fs::read(library).map_err(|e| format!("{}: {e}", library.display()))?;
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let entries: [(String, &[u8]); 2] = [
        ("modelDescription.xml".into(), fmu.model_description.as_bytes()),
        // Forward slashes, as the FMI standard requires of zip paths.
        (format!("binaries/linux64/{}.so", fmu.identifier), &binary),
    ];
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options).map_err(|e| format!("{name}: {e}"))?;
        zip.write_all(bytes).map_err(|e| format!("{name}: {e}"))?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    Ok(())
}
