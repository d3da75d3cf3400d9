//! TEMPORARY stub (replaced by the DOPRI5 integrator on branch plant-math).
pub trait OdeSystem<const N: usize> { fn derivative(&self, x: &[f64; N]) -> [f64; N]; }
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegrationError { NonFinite, StepSizeUnderflow, TooManySteps }
#[derive(Clone, Debug)]
pub struct Dopri5<const N: usize> { pub tolerance: f64, pub scale: [f64; N] }
impl<const N: usize> Dopri5<N> {
    pub fn new(tolerance: f64, scale: [f64; N]) -> Self { Dopri5 { tolerance, scale } }
    pub fn reset(&mut self) {}
    pub fn advance<S: OdeSystem<N>>(&mut self, system: &S, x: &mut [f64; N], h: f64) -> Result<(), IntegrationError> {
        let n = (h / 1e-4).ceil().max(1.0) as usize; let dt = h / n as f64;
        let mut y = *x;
        for _ in 0..n {
            let k1 = system.derivative(&y);
            let mut t = y; for i in 0..N { t[i] = y[i] + 0.5*dt*k1[i]; } let k2 = system.derivative(&t);
            for i in 0..N { t[i] = y[i] + 0.5*dt*k2[i]; } let k3 = system.derivative(&t);
            for i in 0..N { t[i] = y[i] + dt*k3[i]; } let k4 = system.derivative(&t);
            for i in 0..N { y[i] += dt/6.0*(k1[i]+2.0*k2[i]+2.0*k3[i]+k4[i]); }
        }
        if y.iter().any(|v| !v.is_finite()) { return Err(IntegrationError::NonFinite); }
        *x = y; Ok(())
    }
}
