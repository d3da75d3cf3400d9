//! The committed copies under modelDescription/ (FMI 2.0) and modelDescription/fmi3/ are the
//! descriptions this build generates.
//! If this fails after an interface change: `cargo run --release --bin package -- --descriptions`.

use frictionfmu::model::Model;
use frictionfmu::models::{FrictionController, LuGreBallScrew};

/// Per version, a model's committed copy (its folder under modelDescription/), the description
/// this build embeds, its version and the attribute that carries the model's token.
struct Description {
    directory: &'static str,
    generated: &'static str,
    fmi_version: &'static str,
    token: (&'static str, &'static str),
}

fn descriptions<M: Model>() -> [Description; 2] {
    [
        Description { directory: "", generated: M::MODEL_DESCRIPTION, fmi_version: "2.0", token: ("guid", M::GUID) },
        Description {
            directory: "fmi3/",
            generated: M::MODEL_DESCRIPTION_FMI3,
            fmi_version: "3.0",
            token: ("instantiationToken", M::INSTANTIATION_TOKEN),
        },
    ]
}

fn committed_copies_are_current<M: Model>() {
    let id = M::INFO.model_identifier;
    for Description { directory, generated, .. } in descriptions::<M>() {
        let path = format!("{}/modelDescription/{directory}{id}.xml", env!("CARGO_MANIFEST_DIR"));
        let committed = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        assert!(
            committed == generated,
            "{path} is stale: run `cargo run --release --bin package -- --descriptions` and commit it"
        );
    }
}

#[test]
fn plant_descriptions_are_current() {
    committed_copies_are_current::<LuGreBallScrew>();
}

#[test]
fn controller_descriptions_are_current() {
    committed_copies_are_current::<FrictionController>();
}

#[test]
fn each_description_has_its_version_and_the_binary_token() {
    for d in descriptions::<LuGreBallScrew>().into_iter().chain(descriptions::<FrictionController>()) {
        let (attribute, token) = d.token;
        assert!(d.generated.contains(&format!("{attribute}=\"{token}\"")), "{}: {attribute}", d.directory);
        assert!(d.generated.contains(&format!("fmiVersion=\"{}\"", d.fmi_version)), "{}", d.directory);
    }
}
