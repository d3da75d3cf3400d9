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
