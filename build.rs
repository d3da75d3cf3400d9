//! Renders each FMU's modelDescription.xml, FMI 2.0 and FMI 3.0, from its variable table
//! (the single source of truth) into OUT_DIR; the library embeds the texts and their GUID /
//! instantiationToken. The renderers are the modules under build_script/.

#[allow(dead_code)]
#[path = "src/variables.rs"]
mod variables;

/// The typed-parameter bindings of the declarations are the library's (src/parameters.rs); the
/// descriptions need none of them.
#[macro_export]
macro_rules! bind_parameters {
    ($($ignored:tt)*) => {};
}

#[path = "src/models/lugre_ball_screw/variables.rs"]
mod lugre_ball_screw;

#[path = "src/models/friction_controller/variables.rs"]
mod friction_controller;

/// The models' declarations where the library has them (one names the other's rows).
mod models {
    pub(crate) use super::lugre_ball_screw;
}

#[path = "build_script/description_parts.rs"]
mod description_parts;

#[path = "build_script/fmi2_description.rs"]
mod fmi2_description;

#[path = "build_script/fmi3_description.rs"]
mod fmi3_description;

fn main() {
    println!("cargo:rerun-if-changed=src/variables.rs");
    println!("cargo:rerun-if-changed=src/models");
    println!("cargo:rerun-if-changed=build_script");
    let out_dir = std::path::PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    let write = |name: String, text: &str| std::fs::write(out_dir.join(&name), text).unwrap_or_else(|e| panic!("{name}: {e}"));
    for info in [
        &lugre_ball_screw::INFO,
        &friction_controller::INFO,
        &lugre_ball_screw::INERT_INFO,
        &friction_controller::INERT_INFO,
    ] {
        let id = info.model_identifier;
        let fmi2 = fmi2_description::render(info);
        write(format!("{id}.xml"), &fmi2.xml);
        write(format!("{id}.guid"), &fmi2.guid);
        let fmi3 = fmi3_description::render(info);
        write(format!("{id}.fmi3.xml"), &fmi3.xml);
        write(format!("{id}.fmi3.token"), &fmi3.guid);
    }
}
