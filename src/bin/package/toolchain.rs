//! The C toolchains of the cross builds: whether one can link, and installing the Debian
//! packages of those that cannot.
//!
//! "Installed" means "links a shared library", checked by linking one: the linker command on
//! PATH is not enough. gcc-aarch64-linux-gnu installed with --no-install-recommends has no C
//! library for its target (libc6-dev-arm64-cross is only a Recommends), and rustc's link then
//! fails on crti.o.

use std::path::PathBuf;
use std::process::Command;

/// A cross C toolchain: the compiler driver rustc links with, and every Debian package the
/// link needs (the driver and the target's C runtime).
pub struct Linker {
    pub command: &'static str,
    pub packages: &'static [&'static str],
}

/// Ok if `linker` links a shared library; else the first line of its complaint (ld's "cannot
/// find crti.o", where the last is collect2's summary).
pub fn links(linker: &Linker) -> Result<(), String> {
    let directory = probe_directory(linker)?;
    let source = directory.join("probe.c");
    std::fs::write(&source, "int frictionfmu_probe(void) { return 0; }\n").map_err(|e| format!("{}: {e}", source.display()))?;
    let output = Command::new(linker.command)
        .arg("-shared")
        .arg("-o")
        .arg(directory.join("probe.so"))
        .arg(&source)
        .output();
    let _ = std::fs::remove_dir_all(&directory);
    match output {
        Ok(o) if o.status.success() => Ok(()),
        Ok(o) => {
            let complaint = String::from_utf8_lossy(&o.stderr);
            let first = complaint.lines().find(|l| !l.trim().is_empty()).unwrap_or("no message").trim().to_string();
            Err(format!("{} cannot link a shared library: {first}", linker.command))
        }
        Err(e) => Err(format!("{} is not available: {e}", linker.command)),
    }
}

fn probe_directory(linker: &Linker) -> Result<PathBuf, String> {
    let directory = std::env::temp_dir().join(format!("frictionfmu-probe-{}-{}", linker.command, std::process::id()));
    std::fs::create_dir_all(&directory).map_err(|e| format!("{}: {e}", directory.display()))?;
    Ok(directory)
}

/// Installs, in one apt-get call, the packages of every toolchain in `linkers` that cannot link.
/// Never fails: what is still missing afterwards shows in [`links`], and the caller leaves that
/// platform out. Without apt-get, root or password-less sudo, it says which packages to install.
pub fn install_missing(linkers: &[&Linker]) {
    let mut packages: Vec<&str> = Vec::new();
    for linker in linkers.iter().filter(|l| links(l).is_err()) {
        for package in linker.packages {
            if !packages.contains(package) {
                packages.push(package);
            }
        }
    }
    if packages.is_empty() {
        return;
    }
    let list = packages.join(" ");
    println!("package: installing {list} (cross toolchains) ...");
    let root = Command::new("id").arg("-u").output().is_ok_and(|o| o.stdout.trim_ascii() == b"0");
    // sudo -n: fail rather than wait for a password nobody types. The lock timeout: another
    // apt-get (an unattended upgrade, a second build) is waited for instead of failing at once.
    let sudo = if root { "" } else { "sudo -n " };
    let apt = format!("{sudo}apt-get -qq -o DPkg::Lock::Timeout=300");
    // install even when update fails (offline with lists already there): its status decides.
    let script = format!(
        "export DEBIAN_FRONTEND=noninteractive; {apt} update; {apt} install -y --no-install-recommends {list}"
    );
    match Command::new("sh").args(["-c", &script]).output() {
        Ok(o) if o.status.success() => {}
        outcome => {
            let detail = match outcome {
                Ok(o) => String::from_utf8_lossy(&o.stderr).lines().filter(|l| !l.trim().is_empty()).last().unwrap_or("").trim().to_string(),
                Err(e) => e.to_string(),
            };
            eprintln!("package: WARNING: could not install {list} ({detail}); install them by hand (Debian/Ubuntu: apt-get install {list})");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{links, Linker};

    #[test]
    fn the_probe_links_with_the_host_compiler_and_names_a_missing_one() {
        // The host's cc (gcc, which scripts/system-deps.sh installs for the tests) links.
        assert_eq!(links(&Linker { command: "cc", packages: &[] }), Ok(()));
        let missing = links(&Linker { command: "frictionfmu-no-such-gcc", packages: &[] }).unwrap_err();
        assert!(missing.contains("frictionfmu-no-such-gcc is not available"), "{missing}");
    }

    #[test]
    fn a_link_without_the_c_runtime_fails_with_the_linker_message() {
        // A compiler whose link lacks a library, as aarch64-linux-gnu-gcc without
        // libc6-dev-arm64-cross lacks crti.o: the message is ld's line, not collect2's summary.
        let script = std::env::temp_dir().join(format!("frictionfmu-fake-gcc-{}", std::process::id()));
        std::fs::write(&script, "#!/bin/sh\nexec cc \"$@\" -lfrictionfmu_missing_runtime\n").unwrap();
        let _ = std::process::Command::new("chmod").arg("+x").arg(&script).status();
        let command: &'static str = Box::leak(script.display().to_string().into_boxed_str());
        let failed = links(&Linker { command, packages: &[] }).unwrap_err();
        let _ = std::fs::remove_file(&script);
        assert!(failed.contains("cannot link a shared library") && failed.contains("frictionfmu_missing_runtime"), "{failed}");
        assert!(!failed.contains("collect2"), "{failed}");
    }
}
