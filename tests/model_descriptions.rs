//! The committed copies under modelDescription/ are the descriptions this build generates.
//! If this fails after an interface change: `cargo run --release --bin package -- --descriptions`.

use frictionfmu::model::Model;
use frictionfmu::models::{FrictionController, LuGreBallScrew};

fn committed_copy_is_current<M: Model>() {
    let id = M::INFO.model_identifier;
    let path = format!("{}/modelDescription/{id}.xml", env!("CARGO_MANIFEST_DIR"));
    let committed = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert!(
        committed == M::MODEL_DESCRIPTION,
        "{path} is stale: run `cargo run --release --bin package -- --descriptions` and commit it"
    );
}

#[test]
fn plant_description_is_current() {
    committed_copy_is_current::<LuGreBallScrew>();
}

#[test]
fn controller_description_is_current() {
    committed_copy_is_current::<FrictionController>();
}

#[test]
fn guid_is_in_the_description() {
    for (xml, guid) in [
        (LuGreBallScrew::MODEL_DESCRIPTION, LuGreBallScrew::GUID),
        (FrictionController::MODEL_DESCRIPTION, FrictionController::GUID),
    ] {
        assert!(xml.contains(&format!("guid=\"{guid}\"")));
    }
}

fn committed_fmi3_copy_is_current<M: Model>() {
    let id = M::INFO.model_identifier;
    let path = format!("{}/modelDescription/fmi3/{id}.xml", env!("CARGO_MANIFEST_DIR"));
    let committed = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert!(
        committed == M::MODEL_DESCRIPTION_FMI3,
        "{path} is stale: run `cargo run --release --bin package -- --descriptions` and commit it"
    );
}

#[test]
fn fmi3_plant_description_is_current() {
    committed_fmi3_copy_is_current::<LuGreBallScrew>();
}

#[test]
fn fmi3_controller_description_is_current() {
    committed_fmi3_copy_is_current::<FrictionController>();
}

#[test]
fn instantiation_token_is_in_the_fmi3_description() {
    for (xml, token) in [
        (LuGreBallScrew::MODEL_DESCRIPTION_FMI3, LuGreBallScrew::INSTANTIATION_TOKEN),
        (FrictionController::MODEL_DESCRIPTION_FMI3, FrictionController::INSTANTIATION_TOKEN),
    ] {
        assert!(xml.contains(&format!("instantiationToken=\"{token}\"")));
        assert!(xml.contains("fmiVersion=\"3.0\""));
    }
}
