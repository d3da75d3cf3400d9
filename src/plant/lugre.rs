//! LuGre dynamic friction (Canudas de Wit et al. 1995), eqs. 2-7 of the paper.
//!
//! Pure functions of the relative velocity `v` (the paper's qdot) and the
//! bristle deflection `z`. Torques in N.m, angles in rad.

/// Parameters of the LuGre model. Units as for a rotary joint; the same
/// equations hold for a translational contact (N, m).
#[derive(serde::Serialize, serde::Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct LuGreParams {
    /// Bristle stiffness sigma0 (N.m/rad).
    pub stiffness: f64,
    /// Bristle damping sigma1 (N.m.s/rad).
    pub damping: f64,
    /// Viscous friction sigma2 (N.m.s/rad), eq. 1; not part of T_f.
    pub viscous: f64,
    /// Coulomb level T_c (N.m).
    pub coulomb: f64,
    /// Stiction level T_s (N.m).
    pub stiction: f64,
    /// Stribeck velocity qdot_s (rad/s).
    pub stribeck_velocity: f64,
    /// Exponent i of eq. 4.
    pub stribeck_exponent: f64,
}

impl LuGreParams {
    /// The names both FMUs give these parameters (the interface contract), in the order of
    /// [`validate`](Self::validate).
    pub const NAMES: [&'static str; 7] = ["sigma0", "sigma1", "sigma2", "T_c", "T_s", "qdot_s", "stribeck_exponent"];

    /// The paper's Table 1, with sigma2 = 0.05 (docs/paper-notes.md 5) and i = 2: the
    /// LuGreBallScrew FMU's start values (its variable declaration binds them to these fields).
    pub fn paper() -> LuGreParams {
        super::BallScrew::paper().friction
    }

    /// Checks the ranges the model needs; the message names the parameter and its value.
    /// `names` gives the user-facing names in the order stiffness, damping, viscous,
    /// coulomb, stiction, stribeck_velocity, stribeck_exponent.
    pub fn validate(&self, names: [&str; 7]) -> Result<(), String> {
        for (name, value) in names.iter().zip(self.to_array()) {
            if !value.is_finite() {
                return Err(format!("{name} = {value} is not finite"));
            }
        }
        let positive = |name: &str, v: f64| {
            if v > 0.0 { Ok(()) } else { Err(format!("{name} = {v} must be > 0")) }
        };
        let non_negative = |name: &str, v: f64| {
            if v >= 0.0 { Ok(()) } else { Err(format!("{name} = {v} must be >= 0")) }
        };
        positive(names[0], self.stiffness)?;
        non_negative(names[1], self.damping)?;
        non_negative(names[2], self.viscous)?;
        positive(names[3], self.coulomb)?;
        if self.stiction < self.coulomb {
            return Err(format!(
                "{} = {} must be >= {} = {}",
                names[4], self.stiction, names[3], self.coulomb
            ));
        }
        positive(names[5], self.stribeck_velocity)?;
        positive(names[6], self.stribeck_exponent)?;
        Ok(())
    }

    /// The exponent term of eq. 4, `(|v|/qdot_s)^i`. i = 2 and i = 1 are computed exactly
    /// without `powf` (several times the cost of a multiply; `powf(r, 1)` is `r` exactly).
    #[inline]
    fn stribeck_shape(&self, v: f64) -> f64 {
        // A multiply by 1/qdot_s (computed off the critical path, it does not depend on v)
        // rather than a divide: the evaluations of an integrator step are a dependent chain.
        let ratio = v.abs() * (1.0 / self.stribeck_velocity);
        if self.stribeck_exponent == 2.0 {
            ratio * ratio
        } else if self.stribeck_exponent == 1.0 {
            ratio
        } else {
            ratio.powf(self.stribeck_exponent)
        }
    }

    /// `exp(-shape)`; a shape above 746 gives 0 without calling `exp`: the result is +0 there
    /// anyway (exp(-x) rounds to 0 for every x > 745.14), but the underflow path of `exp` is slow,
    /// and a runaway at 57 rad/s has a shape of ~1e6.
    #[inline]
    fn decay(shape: f64) -> f64 {
        if shape > 746.0 { 0.0 } else { (-shape).exp() }
    }

    /// The Stribeck decay of eq. 4, `exp(-(|v|/qdot_s)^i)`, in [0, 1].
    #[inline]
    pub fn stribeck_decay(&self, v: f64) -> f64 {
        Self::decay(self.stribeck_shape(v))
    }

    /// Stribeck curve, eq. 4: `sigma0*g(v) = T_c + (T_s - T_c)*exp(-(|v|/qdot_s)^i)` (N.m).
    #[inline]
    pub fn stribeck_torque(&self, v: f64) -> f64 {
        self.coulomb + (self.stiction - self.coulomb) * self.stribeck_decay(v)
    }

    /// Stribeck curve divided by sigma0, eq. 4: `sigma0*g = T_c + (T_s - T_c)*exp(-(|v|/qdot_s)^i)`.
    /// Written with |v| so that a non-integer exponent is defined for v < 0.
    #[inline]
    pub fn g(&self, v: f64) -> f64 {
        self.stribeck_torque(v) / self.stiffness
    }

    /// `f(v) = |v|/g(v)` of eq. 3 and its derivative `df/dv`, for Jacobians.
    ///
    /// With `r = |v|/qdot_s`, `E = exp(-r^i)` and `S = sigma0*g = T_c + (T_s - T_c)*E`:
    /// `f = sigma0*|v|/S` and, for v != 0,
    /// `df/dv = sign(v)*(sigma0/S)*(1 + i*r^i*(T_s - T_c)*E/S)`
    /// (from `dS/dv = -sign(v)*(T_s - T_c)*E*i*r^(i-1)/qdot_s`; written with `r^i` so that it
    /// stays finite as v -> 0 for any i > 0).
    ///
    /// At v = 0, f = |v|/g(0) has a kink, with one-sided slopes `+-sigma0/T_s`. This returns
    /// their mean, 0: the centre of the subdifferential, and what a central difference across
    /// v = 0 gives. It is the choice a Newton or Rosenbrock linearisation of
    /// `zdot = v - f(v)*z` needs at stick: the one-sided slopes of zdot in v are
    /// `1 -+ sigma0*z/T_s`, and their mean, 1, is within `sigma0*|z|/T_s` (< 1 while the
    /// bristles hold, |z| < T_s/sigma0) of the slope on either side, whichever way the shaft
    /// leaves stick; it does not depend on the sign of a round-off velocity either.
    #[inline]
    pub fn f_with_slope(&self, v: f64) -> (f64, f64) {
        let shape = self.stribeck_shape(v);
        let decay = Self::decay(shape);
        let drop = self.stiction - self.coulomb;
        let stribeck = self.coulomb + drop * decay;
        let f = v.abs() * self.stiffness / stribeck; // as in f(), bit for bit
        let slope = if v == 0.0 {
            0.0
        } else {
            let rate_per_speed = self.stiffness / stribeck; // 1/g
            v.signum() * rate_per_speed * (1.0 + self.stribeck_exponent * shape * drop * decay / stribeck)
        };
        (f, slope)
    }

    /// Eq. 3: `f(v) = |v|/g(v)`, the rate at which the bristles relax at speed.
    #[inline]
    pub fn f(&self, v: f64) -> f64 {
        v.abs() * self.stiffness / self.stribeck_torque(v) // one division instead of two
    }

    /// Eq. 7: `Phi(v) = sigma0 - sigma1*f(v)`; negative above about 0.023 rad/s
    /// for the paper's values (docs/paper-notes.md, pitfalls).
    #[inline]
    pub fn phi(&self, v: f64) -> f64 {
        self.stiffness - self.damping * self.f(v)
    }

    /// Eq. 2: `zdot = v - f(v)*z`.
    #[inline]
    pub fn bristle_rate(&self, v: f64, z: f64) -> f64 {
        v - self.f(v) * z
    }

    /// Eq. 5: `T_f = sigma0*z + sigma1*zdot` (viscous part excluded).
    #[inline]
    pub fn friction_torque(&self, v: f64, z: f64) -> f64 {
        self.stiffness * z + self.damping * self.bristle_rate(v, z)
    }

    /// Steady-state bristle deflection at constant velocity: `z_ss = sign(v)*g(v)`.
    #[inline]
    pub fn steady_state_deflection(&self, v: f64) -> f64 {
        if v == 0.0 { 0.0 } else { v.signum() * self.g(v) }
    }

    /// Steady-state friction at constant velocity, viscous part included:
    /// `sign(v)*(T_c + (T_s - T_c)*exp(-(|v|/qdot_s)^i)) + sigma2*v`.
    #[inline]
    pub fn steady_state_torque(&self, v: f64) -> f64 {
        self.stiffness * self.steady_state_deflection(v) + self.viscous * v
    }

    /// Parameters of case 2 of the paper ([`cases`](super::cases)): torques doubled, g unchanged.
    pub fn doubled(&self) -> LuGreParams {
        super::cases::case2_friction(self)
    }

    /// The parameters in the order of [`NAMES`](Self::NAMES).
    pub const fn to_array(&self) -> [f64; 7] {
        [self.stiffness, self.damping, self.viscous, self.coulomb, self.stiction, self.stribeck_velocity, self.stribeck_exponent]
    }

    /// The inverse of [`to_array`](Self::to_array).
    pub const fn from_array(x: [f64; 7]) -> LuGreParams {
        let [stiffness, damping, viscous, coulomb, stiction, stribeck_velocity, stribeck_exponent] = x;
        LuGreParams { stiffness, damping, viscous, coulomb, stiction, stribeck_velocity, stribeck_exponent }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    static P: std::sync::LazyLock<LuGreParams> = std::sync::LazyLock::new(LuGreParams::paper);

    fn close(actual: f64, expected: f64, relative: f64) -> bool {
        (actual - expected).abs() <= relative * expected.abs()
    }

    #[test]
    fn g_matches_hand_computed_values_for_the_paper_set() {
        // g(0) = T_s/sigma0 = 0.11/86.4
        assert!(close(P.g(0.0), 1.273148148148148e-3, 1e-14));
        // g(qdot_s) = (0.088 + 0.022/e)/86.4, the same for either sign
        assert!(close(P.g(0.056), 1.1121915243723578e-3, 1e-14));
        assert_eq!(P.g(-0.056), P.g(0.056));
        // Far above qdot_s only Coulomb remains: 0.088/86.4
        assert!(close(P.g(1.0), 1.0185185185185184e-3, 1e-14));
        // The shape term with a non-integer exponent is defined for v < 0 too.
        let p = LuGreParams { stribeck_exponent: 1.5, ..*P };
        let expected = (0.088 + 0.022 * (-(0.5f64).powf(1.5)).exp()) / 86.4;
        assert!(close(p.g(-0.028), expected, 1e-14));
        assert_eq!(p.g(-0.028), p.g(0.028));
    }

    #[test]
    fn f_and_phi_match_hand_computed_values() {
        // f = |v|/g: 0.056*86.4/(0.088 + 0.022/e)
        assert!(close(P.f(0.056), 50.35104006173976, 1e-13));
        assert!(close(P.f(-0.056), 50.35104006173976, 1e-13));
        assert_eq!(P.f(0.0), 0.0);
        // Phi = sigma0 - sigma1*f
        assert_eq!(P.phi(0.0), 86.4);
        assert!(close(P.phi(0.02), 10.755565898491838, 1e-12));
        assert!(close(P.phi(0.056), -150.24988829017687, 1e-13));
        // Near the top speed of the paper's reference (docs/paper-notes.md: "down to about -213").
        assert!(close(P.phi(0.069), -215.4679745618021, 1e-13));
    }

    #[test]
    fn phi_changes_sign_near_0_023_rad_per_s() {
        // Root of sigma0*g(v) = sigma1*|v|, found by bisection of the hand formula: 0.0226953 rad/s.
        for v in [0.0, 0.01, 0.02, 0.0226] {
            assert!(P.phi(v) > 0.0 && P.phi(-v) > 0.0, "v = {v}");
        }
        for v in [0.0228, 0.03, 0.069, 1.0, 50.0] {
            assert!(P.phi(v) < 0.0 && P.phi(-v) < 0.0, "v = {v}");
        }
        let root = 0.022695262696455176;
        assert!(P.phi(root * (1.0 - 1e-9)) > 0.0 && P.phi(root * (1.0 + 1e-9)) < 0.0);
    }

    #[test]
    fn bristle_rate_and_friction_torque_match_eqs_2_and_5() {
        // v = 0.03 rad/s, z = 1 mrad: zdot = 0.03 - f(0.03)*1e-3, T_f = 86.4e-3 + 4.7*zdot.
        let zdot = P.bristle_rate(0.03, 1e-3);
        assert!(close(zdot, 5.198884118513276e-3, 1e-12));
        assert!(close(P.friction_torque(0.03, 1e-3), 0.1108347553570124, 1e-13));
        // At rest the bristles do not move and T_f is the spring force.
        assert_eq!(P.bristle_rate(0.0, 1e-3), 0.0);
        assert!(close(P.friction_torque(0.0, 1e-3), 0.0864, 1e-14));
    }

    #[test]
    fn steady_state_matches_the_stribeck_curve() {
        // 0.088 + 0.022/e + 0.05*0.056
        assert!(close(P.steady_state_torque(0.056), 0.09889334770577173, 1e-14));
        assert_eq!(P.steady_state_torque(-0.056), -P.steady_state_torque(0.056));
        assert_eq!(P.steady_state_torque(0.0), 0.0);
        // At z = z_ss the bristles are at rest and T_f = sigma0*z_ss.
        for v in [-2.0, -0.01, 1e-4, 0.056, 3.0] {
            let z = P.steady_state_deflection(v);
            assert!(P.bristle_rate(v, z).abs() <= 1e-15 * v.abs().max(1e-3));
            assert!(close(P.friction_torque(v, z) + P.viscous * v, P.steady_state_torque(v), 1e-12));
        }
    }

    #[test]
    fn doubled_leaves_g_unchanged_and_doubles_the_torques() {
        let d = P.doubled();
        assert_eq!(d.stribeck_velocity, P.stribeck_velocity);
        assert_eq!(d.stribeck_exponent, P.stribeck_exponent);
        for v in [0.0, 1e-3, -0.02, 0.056, 0.5, -10.0] {
            assert!(close(d.g(v), P.g(v), 1e-15), "v = {v}");
            assert!(close(d.f(v), P.f(v), 1e-15), "v = {v}");
            assert!(close(d.phi(v), 2.0 * P.phi(v), 1e-13), "v = {v}");
            assert!(close(d.friction_torque(v, 5e-4), 2.0 * P.friction_torque(v, 5e-4), 1e-13));
            assert!(close(d.steady_state_torque(v), 2.0 * P.steady_state_torque(v), 1e-14));
        }
    }

    #[test]
    fn validate_names_the_offending_parameter() {
        let names = ["sigma0", "sigma1", "sigma2", "T_c", "T_s", "qdot_s", "stribeck_exponent"];
        assert!(P.validate(names).is_ok());
        let error = LuGreParams { stiffness: -1.0, ..*P }.validate(names).unwrap_err();
        assert!(error.contains("sigma0"), "{error}");
        let error = LuGreParams { stiction: 0.05, ..*P }.validate(names).unwrap_err();
        assert!(error.contains("T_s") && error.contains("T_c"), "{error}");
        let error = LuGreParams { stribeck_velocity: f64::NAN, ..*P }.validate(names).unwrap_err();
        assert!(error.contains("qdot_s"), "{error}");
    }
}
