mod common;

use common::closed_loop::{simulate, Run, NONE};
use frictionfmu::control::{ControllerParams, FrictionController};
use frictionfmu::lugre::LuGreParams;
use frictionfmu::plant::BallScrew;

fn case(n: u8) -> BallScrew {
    match n {
        1 => BallScrew::PAPER,
        _ => BallScrew { friction: LuGreParams::PAPER.doubled(), ..BallScrew::PAPER },
    }
}

struct Traces {
    run: Run,
    mismatch: Vec<f64>,
    model_mismatch: Vec<f64>,
    scale: Vec<f64>,
}

fn run(plant: &BallScrew, params: ControllerParams, duration: f64) -> Traces {
    let mut ctrl = FrictionController::new(params).unwrap();
    let n = &params.nominal.friction;
    let sigma3 = n.damping + n.viscous;
    let (mut mismatch, mut model_mismatch, mut scale) = (vec![], vec![], vec![]);
    let run = simulate(plant, params.sample_period, duration, |s| {
        let (v, z) = (s.state[1], s.state[2]);
        let out = ctrl.advance_sample(s.t, s.state[0], v, &NONE).unwrap();
        let plant_friction = plant.friction.friction_torque(v, z) + plant.friction.viscous * v;
        mismatch.push(plant_friction - sigma3 * v - out.t_z_hat);
        model_mismatch.push(plant_friction - n.friction_torque(v, z) - n.viscous * v);
        scale.push(ctrl.friction_map().scale());
        (out.u, out)
    });
    Traces { run, mismatch, model_mismatch, scale }
}

fn map_mode() -> ControllerParams {
    let e = |n: &str, d: f64| std::env::var(n).ok().and_then(|s| s.parse().ok()).unwrap_or(d);
    let d = ControllerParams::default();
    let map = frictionfmu::control::friction_map::FrictionMapConfig { rate: e("MAP_RATE", d.map.rate), leakage: e("MAP_LEAK", d.map.leakage), ..d.map };
    ControllerParams { mode: 5, map, ..d }
}

#[test]
fn probe() {
    let t = std::time::Instant::now();
    let r = run(&case(2), map_mode(), 200.0);
    let el = t.elapsed();
    let tm: Vec<f64> = r.run.outputs.iter().map(|o| o.t_map).collect();
    let uh: Vec<f64> = r.run.outputs.iter().map(|o| o.u_hat).collect();
    let d: Vec<f64> = tm.iter().zip(&r.mismatch).map(|(a, b)| a - b).collect();
    let d2: Vec<f64> = tm.iter().zip(&r.model_mismatch).map(|(a, b)| a - b).collect();
    let rms = |x: &[f64], a: f64, b: f64| r.run.rms(x, a, b);
    let e = &r.run.error;
    let late = rms(e, 20.0, 40.0);
    let c1 = run(&case(1), map_mode(), 40.0);
    println!(
        "PROBE case2 rms0-40 {:.3e} rms20-40 {:.3e} last20 {:.3e} ratio {:.2} | map-M {:.3} map-Mmodel {:.3} | Uhat {:.2e} map {:.2e} | scale@40 {:.4} @200 {:.4} | du {:.2e} | case1 {:.3e} du {:.2e} | {:?}",
        rms(e, 0.0, 40.0), late, rms(e, 180.0, 200.0), rms(e, 180.0, 200.0) / late,
        rms(&d, 20.0, 40.0) / rms(&r.mismatch, 20.0, 40.0),
        rms(&d2, 20.0, 40.0) / rms(&r.model_mismatch, 20.0, 40.0),
        rms(&uh, 20.0, 40.0), rms(&tm, 20.0, 40.0),
        r.scale[10000], r.scale[49999], r.run.max_du(1.0),
        c1.run.rms_e(0.0), c1.run.max_du(1.0), (el, c1.scale[9999], c1.run.rms_e(20.0))
    );
    for k in [20.0, 40.0, 60.0, 100.0, 140.0, 180.0] {
        print!("[{k}: {:.2e}] ", rms(e, k, k + 20.0));
    }
    println!();
}

#[test]
fn probe_other_plants() {
    let d = LuGreParams::PAPER;
    let plants = [
        ("Tc x1.5", LuGreParams { coulomb: 1.5 * d.coulomb, stiction: 1.5 * d.coulomb + 0.022, ..d }),
        ("qdot_s x2", LuGreParams { stribeck_velocity: 2.0 * d.stribeck_velocity, ..d }),
        ("sigma0 x2 only", LuGreParams { stiffness: 2.0 * d.stiffness, ..d }),
        ("x0.5", LuGreParams { stiffness: 0.5 * d.stiffness, damping: 0.5 * d.damping, viscous: 0.5 * d.viscous, coulomb: 0.5 * d.coulomb, stiction: 0.5 * d.stiction, ..d }),
    ];
    for (name, f) in plants {
        let plant = BallScrew { friction: f, ..BallScrew::PAPER };
        for m in [2, 4, 5] {
            let r = run(&plant, ControllerParams { mode: m, ..map_mode() }, 100.0);
            println!("PLANT {name} mode {m}: 20-40 {:.3e} 80-100 {:.3e} scale {:.3} du {:.2e}", r.run.rms_e(20.0).min(r.run.rms(&r.run.error, 20.0, 40.0)), r.run.rms(&r.run.error, 80.0, 100.0), r.scale.last().unwrap(), r.run.max_du(1.0));
        }
    }
}
