//! `cargo run --release --bin package`: builds the FMU binaries (release) and
//! writes dist/<modelIdentifier>.fmu (FMI 2.0) and dist/fmi3/<modelIdentifier>.fmu (FMI 3.0,
//! the same binary), plus a copy of each generated modelDescription.xml under
//! modelDescription/ (FMI 3.0: modelDescription/fmi3/) for reading on the web.
//! The inert FMUs (benchmark floor, FMI 2.0 only) go to dist/bench/. The copies under
//! modelDescription/ are rewritten only with `--descriptions` (a test checks they are current).
//!
//! Platforms ([`PLATFORMS`]): the host (x86_64 Linux), and cross-built Windows x86_64 (mingw-w64,
//! runtime linked statically: the DLL imports only Windows system DLLs) and Linux aarch64. A
//! missing Rust target is added with rustup, and a cross toolchain that cannot link is installed
//! from Debian's packages ([`toolchain`]: the linker and its target's C runtime). A platform that
//! still cannot be built (no apt-get, no root or password-less sudo, no network) is left out of
//! the archives with a loud warning naming the packages, and the others are packaged.
//! `FRICTIONFMU_PLATFORMS=host` builds the host only.
//!
//! Last, dist/SHA256SUMS for the shipped archives and the SSP ([`checksums`]).

mod checksums;
mod ssp;
mod toolchain;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use frictionfmu::model::Model;
use frictionfmu::models::inert::{InertController, InertPlant};
use frictionfmu::models::{FrictionController, LuGreBallScrew};
use toolchain::Linker;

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

/// A binary platform: how to build for it and where its binary goes in each archive.
struct Platform {
    /// Rust target triple; None = the host.
    target: Option<&'static str>,
    /// The C toolchain rustc links the target with; None = the host's.
    linker: Option<Linker>,
    /// binaries/ folder in the FMI 2.0 archive (FMI 2.0 names no ARM folder: FMI 3.0's name
    /// lets a master on ARM load it by path) and in the FMI 3.0 archive (section 2.5.1.4).
    fmi2_folder: &'static str,
    fmi3_folder: &'static str,
    /// Library file name cargo writes for a crate whose lib name is the identifier, and the
    /// name the standard wants in the archive.
    built_name: fn(&str) -> String,
    shipped_name: fn(&str) -> String,
}

const PLATFORMS: &[Platform] = &[
    Platform {
        target: None,
        linker: None,
        fmi2_folder: "linux64",
        fmi3_folder: "x86_64-linux",
        built_name: |id| format!("lib{id}.so"),
        shipped_name: |id| format!("{id}.so"),
    },
    Platform {
        target: Some("x86_64-pc-windows-gnu"),
        // Pulls mingw-w64-x86-64-dev (the Windows headers and import libraries) as a Depends.
        linker: Some(Linker { command: "x86_64-w64-mingw32-gcc", packages: &["gcc-mingw-w64-x86-64"] }),
        fmi2_folder: "win64",
        fmi3_folder: "x86_64-windows",
        built_name: |id| format!("{id}.dll"),
        shipped_name: |id| format!("{id}.dll"),
    },
    Platform {
        target: Some("aarch64-unknown-linux-gnu"),
        // The C library (crti.o, libc.so) is only a Recommends of the compiler: named here.
        linker: Some(Linker { command: "aarch64-linux-gnu-gcc", packages: &["gcc-aarch64-linux-gnu", "libc6-dev-arm64-cross"] }),
        fmi2_folder: "aarch64-linux",
        fmi3_folder: "aarch64-linux",
        built_name: |id| format!("lib{id}.so"),
        shipped_name: |id| format!("{id}.so"),
    },
];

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
    let host_only = std::env::var("FRICTIONFMU_PLATFORMS").is_ok_and(|v| v == "host");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    // The binaries sit next to this program: target/release/; cross builds in target/<triple>/release/.
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let release_dir = exe.parent().ok_or("no target directory")?.to_path_buf();
    let target_dir = release_dir.parent().ok_or("no target directory")?.to_path_buf();
    let platforms: Vec<&Platform> = PLATFORMS.iter().filter(|p| !host_only || p.target.is_none()).collect();
    toolchain::install_missing(&platforms.iter().filter_map(|p| p.linker.as_ref()).collect::<Vec<_>>());
    let mut built = Vec::new();
    let mut release_files = Vec::new();
    for platform in platforms {
        let crates: Vec<&str> =
            fmus.iter().filter(|f| f.shipped || platform.target.is_none()).map(|f| f.crate_name).collect();
        match build(&root, platform, &crates) {
            Ok(()) => built.push(platform),
            // The host build must work; a foreign platform may be missing (said loudly).
            Err(why) if platform.target.is_some() => eprintln!(
                "package: WARNING: no {} / {} binaries in the archives: {why}",
                platform.fmi2_folder, platform.fmi3_folder
            ),
            Err(why) => return Err(why),
        }
    }
    for f in &fmus {
        let dist = if f.shipped { root.join("dist") } else { root.join("dist").join("bench") };
        let mut binaries = Vec::new();
        for platform in built.iter().filter(|p| f.shipped || p.target.is_none()) {
            let directory = platform.target.map_or(release_dir.clone(), |t| target_dir.join(t).join("release"));
            let library = directory.join((platform.built_name)(f.identifier));
            let binary = std::fs::read(&library).map_err(|e| format!("{}: {e}", library.display()))?;
            binaries.push((platform, binary));
        }
        let mut archives = vec![(dist, f.model_description, false)];
        if f.shipped {
            archives.push((root.join("dist").join("fmi3"), f.model_description_fmi3, true));
        }
        for (directory, description, fmi3) in archives {
            std::fs::create_dir_all(&directory).map_err(|e| format!("{}: {e}", directory.display()))?;
            let path = directory.join(format!("{}.fmu", f.identifier));
            let entries: Vec<(String, &[u8])> = binaries
                .iter()
                .map(|(p, binary)| {
                    let folder = if fmi3 { p.fmi3_folder } else { p.fmi2_folder };
                    (format!("binaries/{folder}/{}", (p.shipped_name)(f.identifier)), binary.as_slice())
                })
                .collect();
            write_fmu(&path, description, &entries)?;
            if f.shipped {
                release_files.push(if fmi3 { format!("fmi3/{}.fmu", f.identifier) } else { format!("{}.fmu", f.identifier) });
            }
            let folders: Vec<&str> = binaries.iter().map(|(p, _)| if fmi3 { p.fmi3_folder } else { p.fmi2_folder }).collect();
            println!(
                "wrote {} ({} bytes; {})",
                path.display(),
                std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0),
                folders.join(", ")
            );
        }
        if f.shipped && write_descriptions {
            write_description(&root.join("modelDescription"), f.identifier, f.model_description)?;
            write_description(&root.join("modelDescription").join("fmi3"), f.identifier, f.model_description_fmi3)?;
        }
    }
    let dist = root.join("dist");
    release_files.push(write_ssp(&dist)?);
    checksums::write(&dist, &release_files)
}

/// dist/BallScrewServo.ssp from the FMI 2.0 archives just written ([`ssp`]); its name in dist/.
fn write_ssp(dist: &Path) -> Result<String, String> {
    use frictionfmu::models::{friction_controller, lugre_ball_screw};
    let components = [
        ssp::Component { name: "plant", identifier: "LuGreBallScrew", variables: lugre_ball_screw::VARIABLES },
        ssp::Component { name: "ctrl", identifier: "FrictionController", variables: friction_controller::VARIABLES },
    ];
    let documents = ssp::documents(&components);
    let mut fmus = Vec::new();
    for c in &components {
        let path = dist.join(format!("{}.fmu", c.identifier));
        fmus.push((format!("resources/{}.fmu", c.identifier), std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?));
    }
    let entries: Vec<(String, &[u8])> = documents
        .iter()
        .map(|(name, text)| (name.clone(), text.as_bytes()))
        .chain(fmus.iter().map(|(name, bytes)| (name.clone(), bytes.as_slice())))
        .collect();
    let name = "BallScrewServo.ssp";
    let path = dist.join(name);
    write_zip(&path, &entries)?;
    println!("wrote {} ({} bytes)", path.display(), std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0));
    Ok(name.to_string())
}

fn write_description(directory: &Path, identifier: &str, description: &str) -> Result<(), String> {
    std::fs::create_dir_all(directory).map_err(|e| format!("{}: {e}", directory.display()))?;
    let copy = directory.join(format!("{identifier}.xml"));
    std::fs::write(&copy, description).map_err(|e| format!("{}: {e}", copy.display()))
}

/// Builds the cdylib crates for one platform, adding its Rust target if missing.
fn build(root: &Path, platform: &Platform, crates: &[&str]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut command = Command::new(cargo);
    command.current_dir(root).args(["build", "--release", "--lib"]);
    if let Some(target) = platform.target {
        ensure_rust_target(target)?;
        let linker = platform.linker.as_ref().ok_or("no linker configured")?;
        toolchain::links(linker).map_err(|why| format!("{why} (it needs the Debian packages {})", linker.packages.join(" ")))?;
        let variable = format!("CARGO_TARGET_{}_LINKER", target.to_uppercase().replace('-', "_"));
        command.args(["--target", target]).env(variable, linker.command);
        println!("package: building {target} ...");
    }
    for name in crates {
        command.args(["-p", name]);
    }
    let status = command.status().map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("cargo build failed ({status})")) }
}

fn ensure_rust_target(target: &str) -> Result<(), String> {
    let installed = Command::new("rustup").args(["target", "list", "--installed"]).output();
    match installed {
        Ok(out) if String::from_utf8_lossy(&out.stdout).lines().any(|l| l.trim() == target) => Ok(()),
        Ok(_) => {
            let added = Command::new("rustup").args(["target", "add", target]).status();
            match added {
                Ok(s) if s.success() => Ok(()),
                _ => Err(format!("the Rust target {target} is not installed and `rustup target add {target}` failed")),
            }
        }
        Err(e) => Err(format!("rustup is not available to check the Rust target {target}: {e}")),
    }
}

fn write_fmu(path: &Path, model_description: &str, binaries: &[(String, &[u8])]) -> Result<(), String> {
    let entries: Vec<(String, &[u8])> = std::iter::once(("modelDescription.xml".to_string(), model_description.as_bytes()))
        .chain(binaries.iter().map(|(name, bytes)| (name.clone(), *bytes)))
        .collect();
    write_zip(path, &entries)
}

/// A zip archive of `entries` (paths with forward slashes, as FMI and SSP require).
fn write_zip(path: &Path, entries: &[(String, &[u8])]) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options).map_err(|e| format!("{name}: {e}"))?;
        zip.write_all(bytes).map_err(|e| format!("{name}: {e}"))?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    Ok(())
}
