//! A friction map learned online over the desired velocity, for mode 5 (SOB + learned map):
//! learning feedforward of the torque the observer's model misses.
//!
//! **Why over the desired velocity.** In case 2 the mismatch left after the observer is a
//! function of velocity and direction (the friction curve is doubled, eq. 4-5), which no function
//! of (e, edot) can represent once e is near 0 (the paper's RFNN sees only e and edot). The
//! desired velocity qdot_d is noise-free, known one sample ahead and keeps its direction while the
//! shaft sticks at a reversal, so it indexes the mismatch without feeding the measurement noise
//! back.
//!
//! **The map.** Piecewise linear in |qdot_d| on `NODES` nodes over `[0, map_velocity_range]`
//! (clamped beyond), `F = (1 - w)*theta[table][j] + w*theta[table][j+1]`, with one table per
//! direction *and phase*: accelerating away from rest (qdot_d*qddot_d > 0) or decelerating towards
//! it. The phase matters because the friction is hysteretic: after a reversal the bristles travel
//! from one deflection to the other over a pre-sliding displacement of about 2*T_s/sigma0, while
//! qdot_d grows from 0; before the next reversal, at the same qdot_d, they sit at steady state.
//! On a repeated trajectory the two are then different, each a function of qdot_d. The nodes are
//! spaced quadratically (`v_j = range*(j/(NODES-1))^2`), dense near 0 where that transition
//! happens. The direction is the sign of qdot_d, and of qddot_d where qdot_d is exactly 0.
//!
//! **The learning signal** is the adaptive estimator's output U_hat (eq. 41, `dU_hat/dt = eta*s`):
//! U_hat is the torque the feedback currently adds to cancel what the models miss, so the map
//! learns it as a function of qdot_d (composite / learning-feedforward):
//! `theta_j += h*(map_rate*phi_j*U_hat - map_leakage*phi_j*theta_j)`, phi_j the two
//! interpolation weights. As the map takes over, s shrinks and U_hat drains into the map; at
//! equilibrium `U_hat = (map_leakage/map_rate)*F`, so the leakage splits the compensation between
//! map and U_hat without biasing their sum, and stops the weights drifting where the signal has
//! no velocity structure (near zero velocity, where U_hat carries the stick transients).

use super::reference::ReferenceSample;

/// Nodes per table.
pub const NODES: usize = 16;
/// Tables: positive / negative direction, accelerating / decelerating.
const TABLES: usize = 4;
/// Settings of the map (interface `map_*`).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct FrictionMapConfig {
    /// Velocity of the last node (rad/s).
    pub velocity_range: f64,
    /// Learning rate (1/s).
    pub rate: f64,
    /// Leakage (1/s).
    pub leakage: f64,
}

/// Where the map is read at one instant: table, the two nodes and their weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapPoint {
    table: usize,
    node: usize,
    /// Weight of `node + 1`; `node` has `1 - weight`.
    weight: f64,
}

#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct FrictionMap {
    pub config: FrictionMapConfig,
    /// theta[table][node] (N.m), table = 2*negative + decelerating.
    weights: [[f64; NODES]; TABLES],
}

impl FrictionMap {
    /// A map of zeros.
    pub fn new(config: FrictionMapConfig) -> Self {
        FrictionMap { config, weights: [[0.0; NODES]; TABLES] }
    }

    /// Where the map is read for the reference `reference`.
    #[inline]
    pub fn locate(&self, reference: &ReferenceSample) -> MapPoint {
        let (v, a) = (reference.velocity, reference.acceleration);
        let negative = v < 0.0 || (v == 0.0 && a < 0.0);
        let decelerating = v * a < 0.0;
        // Inverse of the quadratic node spacing: node j sits at range*(j/(NODES-1))^2.
        let x = (v.abs() / self.config.velocity_range).min(1.0).sqrt() * (NODES - 1) as f64;
        let node = (x.floor() as usize).min(NODES - 2);
        MapPoint { table: 2 * negative as usize + decelerating as usize, node, weight: x - node as f64 }
    }

    /// The map's torque F at `point` (N.m).
    #[inline]
    pub fn value(&self, point: &MapPoint) -> f64 {
        let row = &self.weights[point.table];
        (1.0 - point.weight) * row[point.node] + point.weight * row[point.node + 1]
    }

    /// One learning step of length `h` towards the signal `u_hat` at `point` (module documentation).
    #[inline]
    pub fn learn(&mut self, point: &MapPoint, u_hat: f64, h: f64) {
        let FrictionMapConfig { rate, leakage, .. } = self.config;
        let row = &mut self.weights[point.table];
        for (node, phi) in [(point.node, 1.0 - point.weight), (point.node + 1, point.weight)] {
            row[node] += h * phi * (rate * u_hat - leakage * row[node]);
        }
    }

    /// The tables, for reports: theta[2*negative + decelerating][node].
    pub fn weights(&self) -> &[[f64; NODES]; TABLES] {
        &self.weights
    }

    pub fn is_finite(&self) -> bool {
        crate::finite::all_finite(self.weights.as_flattened())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> FrictionMap {
        FrictionMap::new(FrictionMapConfig { velocity_range: 0.075, rate: 20.0, leakage: 0.0 })
    }

    #[test]
    fn interpolation_and_direction() {
        let mut m = map();
        let node = |j: f64| 0.075 * (j / (NODES - 1) as f64).powi(2);
        let at = |v: f64, a: f64| ReferenceSample { position: 0.0, velocity: v, acceleration: a };
        assert_eq!(m.locate(&at(0.0, 1.0)), MapPoint { table: 0, node: 0, weight: 0.0 });
        assert_eq!(m.locate(&at(0.0, -1.0)).table, 2);
        // Direction and phase: +accelerating 0, +decelerating 1, -accelerating 2, -decelerating 3.
        assert_eq!(m.locate(&at(0.01, -1.0)).table, 1);
        assert_eq!(m.locate(&at(-0.01, -1.0)).table, 2);
        assert_eq!(m.locate(&at(-0.01, 1.0)).table, 3);
        let between = m.locate(&at(-node(2.5), 0.0));
        assert_eq!(between.node, 2);
        assert!((between.weight - 0.5).abs() < 1e-12);
        // Beyond the range: the last node.
        let far = m.locate(&at(1.0, 0.0));
        assert_eq!((far.node, far.weight), (NODES - 2, 1.0));
        m.weights[0][2] = 1.0;
        m.weights[0][3] = 3.0;
        assert!((m.value(&m.locate(&at(node(2.25), 1.0))) - 1.5).abs() < 1e-12);
        assert_eq!(m.value(&m.locate(&at(node(2.25), -1.0))), 0.0);
    }

    #[test]
    fn learning_converges_to_a_constant_signal_and_leakage_splits_it() {
        // With the signal held, F approaches it; with leakage, theta settles at rate/leakage*signal.
        let mut m = map();
        let r = ReferenceSample { position: 0.0, velocity: 0.03, acceleration: 0.0 };
        let p = m.locate(&r);
        for _ in 0..1000 {
            m.learn(&p, 0.01, 0.004);
        }
        // dF/dt = rate*(phi0^2 + phi1^2)*u_hat: a ramp while the signal is held.
        let gain = (1.0 - p.weight).powi(2) + p.weight.powi(2);
        assert!((m.value(&p) - 4.0 * 20.0 * gain * 0.01).abs() < 1e-9);
        let mut leaky = FrictionMap::new(FrictionMapConfig { leakage: 2.0, ..m.config });
        for _ in 0..100_000 {
            leaky.learn(&p, 0.01, 0.004);
        }
        assert!((leaky.weights[0][p.node] - 20.0 / 2.0 * 0.01).abs() < 1e-9);
        assert!(leaky.is_finite());
    }
}
