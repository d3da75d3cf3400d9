//! A friction map learned online over the desired velocity, for mode 5 (SOB + learned map):
//! learning feedforward of the torque the observer's model misses.
//!
//! **What it represents.** The law of mode 5 is eq. 20 plus `T_map + U_hat`. Its nominal part
//! cancels `sigma3*qdot + T_z_hat` (eqs. 8, 11, 20); the map is meant to carry the rest of the
//! friction, the *mismatch*
//!
//! `M = T_f + sigma2*qdot - sigma3_nom*qdot - T_z_hat`,
//!
//! with T_f, sigma2 the plant's (eqs. 1, 5), so that U_hat (eq. 41) is left with nothing to
//! integrate. When `T_map + U_hat = M` the observer's error dynamics
//! (`sigma1*dz_tilde/dt = -sigma0*z_tilde - Phi*s - U_tilde`, see [`super::observer`]) are
//! unforced, `T_z_hat -> Phi*z`, and M equals the model mismatch at the true state,
//! `T_f + sigma2*qdot - (nominal T_f + sigma2_nom*qdot)` at the plant's (qdot, z).
//!
//! **The map** has two terms, both functions of the desired motion only:
//!
//! `T_map = F_dir(|qdot_d|) + theta*T_nom(qdot_d)`.
//!
//! - `T_nom = sigma0*z_d + sigma1*zdot_d + sigma2*qdot_d` is the nominal LuGre friction (eqs. 1,
//!   2, 5) along the desired motion: z_d is eq. 2, `zdot_d = qdot_d - f(qdot_d)*z_d`
//!   (`f = |v|*sigma0/T_str(v)`, eqs. 3-4), driven by qdot_d instead of qdot. theta is a learned
//!   *scale* of the friction, the classic adaptation of the LuGre level (as in Canudas de Wit and
//!   Lischinsky's adaptive compensation with a partially known dynamic friction model). It is what
//!   a function of qdot_d alone cannot be: in case 2 (T_c, T_s, sigma0, sigma1, sigma2 doubled,
//!   g unchanged, so the plant's z is the nominal one) the mismatch is exactly the nominal
//!   friction, `M = T_nom(qdot, z)`, and near a reversal that swings from -T_s to +T_s over the
//!   pre-sliding travel 2*g(0) = 2*T_s/sigma0, while qdot_d is still near 0 and z_d hysteretic.
//!   With theta = 1 the map represents it at every instant, pre-sliding included; the tracking
//!   error (1e-7 rad) is 1e-4 of that travel, so z_d is z. z_d is noise-free (the observer's z_hat
//!   would feed the measurement and the observer's own mismatch back: its error dynamics are
//!   driven by U_tilde) and keeps its direction while the shaft sticks.
//! - `F_dir` is piecewise linear in |qdot_d| on `NODES` nodes over `[0, map_velocity_range]`
//!   (clamped beyond), quadratically spaced (`v_j = range*(j/(NODES-1))^2`, dense near 0), one
//!   table per direction (the sign of qdot_d, and of qddot_d where qdot_d is exactly 0). It learns
//!   what is not a scale of the nominal curve (another Stribeck shape, an asymmetry, the sampling
//!   residue that repeats with qdot_d). Within a direction it is continuous; the tables switch at
//!   qdot_d = 0, where both hold the small values near 0 (theta*T_nom carries the reversal), so u
//!   has no step there. (An earlier version had a table per phase, accelerating/decelerating, to
//!   represent the hysteresis; their switch at peak speed stepped u by 0.1 N.m. T_nom now carries
//!   the hysteresis.)
//!
//! **The learning signal** is the adaptive estimator's output U_hat (eq. 41, `dU_hat/dt = eta*s`):
//! the torque the feedback currently adds for what the models miss, so `U_hat ~ M - T_map` is the
//! map's residual and each weight descends the gradient of `U_hat^2/2` (composite /
//! learning-feedforward), all at the one rate `map_rate`:
//!
//! - nodes: `dtheta_j/dt = phi_j*(map_rate*U_hat - map_leakage*theta_j)`, phi_j the two
//!   interpolation weights (unchanged from the earlier version);
//! - scale: `dtheta/dt = map_rate*(T_nom/T_s)*(U_hat/T_s) - map_leakage*nu(qdot_d)*theta`: the
//!   same law with the regressor T_nom/T_s made dimensionless by the nominal T_s, i.e. the weight
//!   `T_s*theta` of the regressor `T_nom/T_s` learns as a node does.
//!
//! As the map takes over, s shrinks and U_hat drains into the map; the leakage splits the
//! compensation between map and U_hat without biasing their sum (for a node at equilibrium
//! `U_hat = (map_leakage/map_rate)*theta_j`). **Leakage stops drift near zero velocity**: there
//! U_hat carries stick transients and any load without velocity structure. The nodes leak where
//! they learn (node 0 holds the stop); the scale leaks with `nu = max(0, 1 - |qdot_d|/v_1)`, v_1
//! the first node above 0 (3.3e-4 rad/s by default): at a stop, where `T_nom = sigma0*z_d` is held
//! and a constant load would wind theta up without bound, theta decays at `map_leakage`; in
//! motion (the reference crosses v_1 in milliseconds) the scale is unbiased and converges to the
//! friction's true scale (1 in case 2, 0 in case 1).
//!
//! **Discretisation.** Eq. 2 with qdot_d held at the mean of two samples, `v = (qdot_d,k-1 +
//! qdot_d,k)/2`, is linear in z_d and is stepped exactly, `z_d,k = z_ss + (z_d,k-1 - z_ss)*exp(-f(v)*h)`,
//! `z_ss = v/f(v) = sign(v)*g(v)`: unconditionally stable (f*h reaches 0.27 at the top speed of
//! the paper's profile) and second order in time. z_d starts at 0, with the shaft at rest. The
//! weights take one forward-Euler step per sample from U_hat at t_k, frozen by the anti-windup
//! of the controller.

use super::reference::ReferenceSample;
use crate::plant::lugre::LuGreParams;

/// Nodes per table.
pub const NODES: usize = 16;
/// Tables: positive / negative direction.
const TABLES: usize = 2;

/// Settings of the map (interface `map_*`).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct FrictionMapConfig {
    /// Velocity of the last node (rad/s).
    pub velocity_range: f64,
    /// Learning rate (1/s), of the nodes and the scale.
    pub rate: f64,
    /// Leakage (1/s).
    pub leakage: f64,
}

/// Where the map is read at one instant: table, the two nodes and their weights, and the
/// nominal friction along the desired motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapPoint {
    table: usize,
    node: usize,
    /// Weight of `node + 1`; `node` has `1 - weight`.
    weight: f64,
    /// qdot_d (rad/s) and z_d (rad) at this instant.
    velocity: f64,
    deflection: f64,
    /// `T_nom = sigma0*z_d + sigma1*zdot_d + sigma2*qdot_d` (N.m).
    nominal_friction: f64,
}

impl MapPoint {
    /// The nominal friction along the desired motion, T_nom (N.m).
    pub fn nominal_friction(&self) -> f64 {
        self.nominal_friction
    }
    /// The desired-motion bristle deflection z_d (rad).
    pub fn deflection(&self) -> f64 {
        self.deflection
    }
}

/// What [`learn`](FrictionMap::learn) and [`follow`](FrictionMap::follow) change at a point, kept
/// to put back ([`FrictionMap::checkpoint`]).
#[derive(Clone, Copy, Debug)]
pub struct MapCheckpoint {
    table: usize,
    node: usize,
    weights: [f64; 2],
    scale: f64,
    desired: Option<DesiredMotion>,
}

/// The desired motion at the last sample the map followed.
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
struct DesiredMotion {
    velocity: f64,
    deflection: f64,
}

#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct FrictionMap {
    pub config: FrictionMapConfig,
    /// The nominal LuGre parameters of T_nom.
    nominal: LuGreParams,
    sample_period: f64,
    /// theta[table][node] (N.m), table = negative direction.
    weights: [[f64; NODES]; TABLES],
    /// theta, the learned scale of T_nom.
    scale: f64,
    /// None before the first sample.
    desired: Option<DesiredMotion>,
}

impl FrictionMap {
    /// A map of zeros for the nominal friction `nominal`, sampled every `sample_period`; z_d = 0.
    pub fn new(config: FrictionMapConfig, nominal: &LuGreParams, sample_period: f64) -> Self {
        FrictionMap {
            config,
            nominal: *nominal,
            sample_period,
            weights: [[0.0; NODES]; TABLES],
            scale: 0.0,
            desired: None,
        }
    }

    /// Speed of the first node above 0 (rad/s), below which the scale leaks.
    #[inline]
    fn first_node(&self) -> f64 {
        self.config.velocity_range / ((NODES - 1) * (NODES - 1)) as f64
    }

    /// Where the map is read for the reference `reference`, one sample after the last one
    /// [`follow`](Self::follow)ed (or at the start).
    #[inline(always)] // into the law, which would otherwise spill its values around the call
    pub fn locate(&self, reference: &ReferenceSample) -> MapPoint {
        let (v, a) = (reference.velocity, reference.acceleration);
        let p = &self.nominal;
        let deflection = match self.desired {
            None => 0.0,
            Some(last) => {
                // Eq. 2 at the mean velocity of the sample, stepped exactly.
                let mean = 0.5 * (last.velocity + v);
                let f = p.f(mean);
                if f > 0.0 {
                    let steady = mean / f;
                    steady + (last.deflection - steady) * (-f * self.sample_period).exp()
                } else {
                    last.deflection
                }
            }
        };
        let bristle_rate = p.bristle_rate(v, deflection);
        let nominal_friction = p.stiffness * deflection + p.damping * bristle_rate + p.viscous * v;
        let negative = v < 0.0 || (v == 0.0 && a < 0.0);
        // Inverse of the quadratic node spacing: node j sits at range*(j/(NODES-1))^2.
        let x = (v.abs() / self.config.velocity_range).min(1.0).sqrt() * (NODES - 1) as f64;
        let node = (x.floor() as usize).min(NODES - 2);
        MapPoint { table: negative as usize, node, weight: x - node as f64, velocity: v, deflection, nominal_friction }
    }

    /// The table's part F_dir(|qdot_d|) at `point` (N.m).
    #[inline]
    pub fn table_value(&self, point: &MapPoint) -> f64 {
        let row = &self.weights[point.table];
        (1.0 - point.weight) * row[point.node] + point.weight * row[point.node + 1]
    }

    /// The map's torque `T_map = F_dir(|qdot_d|) + theta*T_nom` at `point` (N.m).
    #[inline]
    pub fn value(&self, point: &MapPoint) -> f64 {
        self.table_value(point) + self.scale * point.nominal_friction
    }

    /// One learning step of length `h` towards the signal `u_hat` at `point` (module documentation).
    #[inline]
    pub fn learn(&mut self, point: &MapPoint, u_hat: f64, h: f64) {
        let FrictionMapConfig { rate, leakage, .. } = self.config;
        let row = &mut self.weights[point.table];
        for (node, phi) in [(point.node, 1.0 - point.weight), (point.node + 1, point.weight)] {
            row[node] += h * phi * (rate * u_hat - leakage * row[node]);
        }
        let stiction = self.nominal.stiction;
        let regressor = point.nominal_friction / stiction;
        let stop = (1.0 - point.velocity.abs() / self.first_node()).max(0.0);
        self.scale += h * (rate * regressor * u_hat / stiction - leakage * stop * self.scale);
    }

    /// Keeps the desired motion of `point` for the next [`locate`](Self::locate): every sample,
    /// whether the weights learned or not.
    #[inline]
    pub fn follow(&mut self, point: &MapPoint) {
        self.desired = Some(DesiredMotion { velocity: point.velocity, deflection: point.deflection });
    }

    /// A copy of what a sample at `point` changes, for [`restore`](Self::restore).
    #[inline]
    pub fn checkpoint(&self, point: &MapPoint) -> MapCheckpoint {
        let row = &self.weights[point.table];
        MapCheckpoint {
            table: point.table,
            node: point.node,
            weights: [row[point.node], row[point.node + 1]],
            scale: self.scale,
            desired: self.desired,
        }
    }

    /// Puts back what a sample changed since `checkpoint`.
    #[inline]
    pub fn restore(&mut self, checkpoint: &MapCheckpoint) {
        let row = &mut self.weights[checkpoint.table];
        [row[checkpoint.node], row[checkpoint.node + 1]] = checkpoint.weights;
        self.scale = checkpoint.scale;
        self.desired = checkpoint.desired;
    }

    /// The tables, for reports: theta[negative][node].
    pub fn weights(&self) -> &[[f64; NODES]; TABLES] {
        &self.weights
    }

    /// theta, the learned scale of the nominal friction along the desired motion.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    pub fn is_finite(&self) -> bool {
        let desired = self.desired.map_or(true, |d| d.velocity.is_finite() && d.deflection.is_finite());
        crate::finite::all_finite(self.weights.as_flattened()) && self.scale.is_finite() && desired
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> FrictionMap {
        FrictionMap::new(
            FrictionMapConfig { velocity_range: 0.075, rate: 20.0, leakage: 0.0 },
            &LuGreParams::paper(),
            0.004,
        )
    }

    fn at(v: f64, a: f64) -> ReferenceSample {
        ReferenceSample { position: 0.0, velocity: v, acceleration: a }
    }

    #[test]
    fn interpolation_and_direction() {
        let mut m = map();
        let node = |j: f64| 0.075 * (j / (NODES - 1) as f64).powi(2);
        let p0 = m.locate(&at(0.0, 1.0));
        assert_eq!((p0.table, p0.node, p0.weight), (0, 0, 0.0));
        assert_eq!(m.locate(&at(0.0, -1.0)).table, 1);
        // The direction is the sign of qdot_d, whatever the acceleration.
        assert_eq!(m.locate(&at(0.01, -1.0)).table, 0);
        assert_eq!(m.locate(&at(-0.01, -1.0)).table, 1);
        assert_eq!(m.locate(&at(-0.01, 1.0)).table, 1);
        let between = m.locate(&at(-node(2.5), 0.0));
        assert_eq!(between.node, 2);
        assert!((between.weight - 0.5).abs() < 1e-12);
        // Beyond the range: the last node.
        let far = m.locate(&at(1.0, 0.0));
        assert_eq!((far.node, far.weight), (NODES - 2, 1.0));
        m.weights[0][2] = 1.0;
        m.weights[0][3] = 3.0;
        assert!((m.table_value(&m.locate(&at(node(2.25), 1.0))) - 1.5).abs() < 1e-12);
        assert_eq!(m.table_value(&m.locate(&at(-node(2.25), -1.0))), 0.0);
    }

    #[test]
    fn restore_undoes_a_sample() {
        let mut m = map();
        for k in 0..50 {
            let point = m.locate(&at(0.001 * k as f64, 0.1));
            m.learn(&point, 0.01, 0.004);
            m.follow(&point);
        }
        let before = m;
        let point = m.locate(&at(-0.03, 0.0));
        let checkpoint = m.checkpoint(&point);
        m.learn(&point, f64::INFINITY, 0.004);
        m.follow(&point);
        assert!(!m.is_finite());
        m.restore(&checkpoint);
        assert_eq!(m, before);
    }

    #[test]
    fn desired_bristles_follow_eq_2() {
        // At constant qdot_d the deflection settles at sign(v)*g(v) and T_nom at the steady-state
        // friction; compare a fine explicit integration of eq. 2 over a ramp.
        let p = LuGreParams::paper();
        let mut m = map();
        let v = 0.03;
        for _ in 0..2000 {
            let point = m.locate(&at(v, 0.0));
            m.follow(&point);
        }
        let point = m.locate(&at(v, 0.0));
        assert!((point.deflection() - p.g(v)).abs() < 1e-12);
        assert!((point.nominal_friction() - p.steady_state_torque(v)).abs() < 1e-12);
        // A ramp qdot_d = a*t from rest: the exact steps against Euler at 1e-6 s.
        let (mut m, a, mut z) = (map(), 0.02, 0.0);
        for k in 0..250 {
            let t = k as f64 * 0.004;
            let point = m.locate(&at(a * t, a));
            assert!((point.deflection() - z).abs() < 2e-5 * p.g(0.0), "t = {t}: {} vs {z}", point.deflection());
            m.follow(&point);
            for j in 0..4000 {
                let tj = t + j as f64 * 1e-6;
                z += 1e-6 * p.bristle_rate(a * tj, z);
            }
        }
    }

    #[test]
    fn learning_converges_to_a_constant_signal_and_leakage_splits_it() {
        // With the signal held, F approaches it; with leakage, theta settles at rate/leakage*signal.
        let mut m = map();
        let p = m.locate(&at(0.03, 0.0));
        let t_nom = p.nominal_friction();
        for _ in 0..1000 {
            m.learn(&p, 0.01, 0.004);
        }
        // dF/dt = rate*(phi0^2 + phi1^2)*u_hat: a ramp while the signal is held; the scale ramps too.
        let gain = (1.0 - p.weight).powi(2) + p.weight.powi(2);
        assert!((m.table_value(&p) - 4.0 * 20.0 * gain * 0.01).abs() < 1e-9);
        let ts = LuGreParams::paper().stiction;
        assert!((m.scale() - 4.0 * 20.0 * t_nom / ts * 0.01 / ts).abs() < 1e-9);
        let mut leaky = FrictionMap { config: FrictionMapConfig { leakage: 2.0, ..m.config }, ..map() };
        for _ in 0..100_000 {
            leaky.learn(&p, 0.01, 0.004);
        }
        assert!((leaky.weights[0][p.node] - 20.0 / 2.0 * 0.01).abs() < 1e-9);
        assert!(leaky.is_finite());
    }

    #[test]
    fn the_scale_leaks_at_a_stop_only() {
        // Reference at rest after a move: z_d is held, T_nom = sigma0*z_d != 0, and a constant
        // load in U_hat would wind theta up without bound; the leakage bounds it.
        let mut m = FrictionMap { config: FrictionMapConfig { leakage: 1.0, ..map().config }, ..map() };
        for _ in 0..500 {
            let p = m.locate(&at(0.03, 0.0));
            m.follow(&p);
        }
        let stop = m.locate(&at(0.0, 0.0));
        assert!(stop.nominal_friction() > 0.05);
        for _ in 0..250_000 {
            m.learn(&stop, 0.01, 0.004);
        }
        let bound = 20.0 * stop.nominal_friction() / 0.11 * 0.01 / 0.11 / 1.0;
        assert!((m.scale() - bound).abs() < 1e-6 * bound, "{} vs {bound}", m.scale());
        // In motion the scale does not leak: theta only integrates the signal.
        let mut moving = FrictionMap { config: FrictionMapConfig { leakage: 1.0, ..map().config }, ..map() };
        moving.scale = 0.5;
        let p = moving.locate(&at(0.03, 0.0));
        moving.learn(&p, 0.0, 0.004);
        assert_eq!(moving.scale(), 0.5);
    }
}
