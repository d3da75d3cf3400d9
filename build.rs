//! Renders each FMU's modelDescription.xml from its variable table (the single
//! source of truth) into OUT_DIR; the library embeds the text and its GUID.

#[allow(dead_code)]
#[path = "src/variables.rs"]
mod variables;

#[path = "src/models/lugre_ball_screw/variables.rs"]
mod lugre_ball_screw;

#[path = "src/models/friction_controller/variables.rs"]
mod friction_controller;

#[path = "build/model_description.rs"]
mod model_description;

fn main() {
    println!("cargo:rerun-if-changed=src/variables.rs");
    println!("cargo:rerun-if-changed=src/models");
    println!("cargo:rerun-if-changed=build");
    let out_dir = std::path::PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    for info in [
        &lugre_ball_screw::INFO,
        &friction_controller::INFO,
        &lugre_ball_screw::INERT_INFO,
        &friction_controller::INERT_INFO,
    ] {
        let rendered = model_description::render(info);
        let id = info.model_identifier;
        std::fs::write(out_dir.join(format!("{id}.xml")), &rendered.xml).expect("write xml");
        std::fs::write(out_dir.join(format!("{id}.guid")), &rendered.guid).expect("write guid");
    }
}
