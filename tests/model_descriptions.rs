//! The committed copies under modelDescription/ (FMI 2.0) and modelDescription/fmi3/ are the
//! descriptions this build generates.
//! If this fails after an interface change: `cargo run --release --bin package -- --descriptions`.

use frictionfmu::model::Model;
use frictionfmu::models::{FrictionController, LuGreBallScrew};

/// `directory`: "" (FMI 2.0) or "fmi3/"; `generated`: the description this build embeds.
fn committed_copy_is_current<M: Model>(directory: &str, generated: &str) {
    let id = M::INFO.model_identifier;
    let path = format!("{}/modelDescription/{directory}{id}.xml", env!("CARGO_MANIFEST_DIR"));
    let committed = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert!(
        committed == generated,
        "{path} is stale: run `cargo run --release --bin package -- --descriptions` and commit it"
    );
}

#[test]
fn plant_description_is_current() {
    committed_copy_is_current::<LuGreBallScrew>("", LuGreBallScrew::MODEL_DESCRIPTION);
}

#[test]
fn controller_description_is_current() {
    committed_copy_is_current::<FrictionController>("", FrictionController::MODEL_DESCRIPTION);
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

#[test]
fn fmi3_plant_description_is_current() {
    committed_copy_is_current::<LuGreBallScrew>("fmi3/", LuGreBallScrew::MODEL_DESCRIPTION_FMI3);
}

#[test]
fn fmi3_controller_description_is_current() {
    committed_copy_is_current::<FrictionController>("fmi3/", FrictionController::MODEL_DESCRIPTION_FMI3);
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
