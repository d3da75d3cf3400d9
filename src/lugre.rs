//! LuGre dynamic friction (Canudas de Wit et al. 1995), eqs. 2-7 of the paper.
//!
//! Pure functions of the relative velocity `v` (the paper's qdot) and the
//! bristle deflection `z`. Torques in N.m, angles in rad.

/// Parameters of the LuGre model. Units as for a rotary joint; the same
/// equations hold for a translational contact (N, m).
#[derive(Clone, Copy, Debug, PartialEq)]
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
    /// The paper's Table 1, with sigma2 = 0.05 (PAPER_NOTES 5) and i = 2.
    pub const PAPER: LuGreParams = LuGreParams {
        stiffness: 86.4,
        damping: 4.7,
        viscous: 0.05,
        coulomb: 0.088,
        stiction: 0.11,
        stribeck_velocity: 0.056,
        stribeck_exponent: 2.0,
    };

    /// Checks the ranges the model needs; the message names the parameter and its value.
    /// `names` gives the user-facing names in the order stiffness, damping, viscous,
    /// coulomb, stiction, stribeck_velocity, stribeck_exponent.
    pub fn validate(&self, names: [&str; 7]) -> Result<(), String> {
        let values = [
            self.stiffness,
            self.damping,
            self.viscous,
            self.coulomb,
            self.stiction,
            self.stribeck_velocity,
            self.stribeck_exponent,
        ];
        for (name, value) in names.iter().zip(values) {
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

    /// Stribeck curve divided by sigma0, eq. 4: `sigma0*g = T_c + (T_s - T_c)*exp(-(|v|/qdot_s)^i)`.
    /// Written with |v| so that a non-integer exponent is defined for v < 0.
    #[inline]
    pub fn g(&self, v: f64) -> f64 {
        let ratio = v.abs() / self.stribeck_velocity;
        // i = 2 is the common case; powf costs several times a multiply.
        let shape = if self.stribeck_exponent == 2.0 {
            ratio * ratio
        } else {
            ratio.powf(self.stribeck_exponent)
        };
        (self.coulomb + (self.stiction - self.coulomb) * (-shape).exp()) / self.stiffness
    }

    /// Eq. 3: `f(v) = |v|/g(v)`, the rate at which the bristles relax at speed.
    #[inline]
    pub fn f(&self, v: f64) -> f64 {
        v.abs() / self.g(v)
    }

    /// Eq. 7: `Phi(v) = sigma0 - sigma1*f(v)`; negative above about 0.023 rad/s
    /// for the paper's values (PAPER_NOTES, pitfalls).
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

    /// Parameters of case 2 of the paper (PAPER_NOTES 7): torques doubled, g unchanged.
    pub fn doubled(&self) -> LuGreParams {
        LuGreParams {
            stiffness: 2.0 * self.stiffness,
            damping: 2.0 * self.damping,
            viscous: 2.0 * self.viscous,
            coulomb: 2.0 * self.coulomb,
            stiction: 2.0 * self.stiction,
            ..*self
        }
    }
}
