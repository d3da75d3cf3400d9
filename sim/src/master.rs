//! The master's loop over two initialised instances, as cosim/loop.py `exchange` runs it.
//!
//! At each communication point t_k = k*h (k = 0..n, n = floor(stop/h + 1e-9)) the changes due
//! are set first, then the exchange of the ordering, then both instances step by h:
//! - gauss-seidel: read the plant's outputs, set them on the controller, read the controller's
//!   outputs, set them on the plant (u of t_k reaches the plant at t_k); controller steps, then
//!   plant.
//! - jacobi: read the plant's outputs and the controller's outputs as they stood, then set
//!   both (u reaches the plant one step later); controller steps, then plant.
//! - plant-first: after the exchange at t_0 (as gauss-seidel), each step is plant.doStep(t, h),
//!   the controller's inputs set to the plant's outputs at t + h, ctrl.doStep(t, h), then u
//!   read and set on the plant; the row of t_{k+1} holds those values.

use crate::slave::Slave;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Order {
    GaussSeidel,
    Jacobi,
    PlantFirst,
}

impl Order {
    pub fn parse(text: &str) -> Option<Order> {
        match text {
            "gauss-seidel" => Some(Order::GaussSeidel),
            "jacobi" => Some(Order::Jacobi),
            "plant-first" => Some(Order::PlantFirst),
            _ => None,
        }
    }
}

/// A value set during the run: at the first communication point t_k >= time (slack
/// 1e-9*max(1, |time|), as cosim.loop.changes_by_step), before that point's exchange.
#[derive(Clone, Debug)]
pub struct Change {
    pub time: f64,
    pub on_plant: bool,
    pub name: String,
    pub value: f64,
}

/// What is read and wired, as value references resolved once per run.
pub struct Plan {
    /// plant outputs read at each point (recorded in this order)
    pub plant_read: Vec<u32>,
    /// controller outputs read at each point
    pub ctrl_read: Vec<u32>,
    /// (index into plant_read, controller input vr)
    pub to_ctrl: Vec<(usize, u32)>,
    /// (index into ctrl_read, plant input vr)
    pub to_plant: Vec<(usize, u32)>,
    pub order: Order,
}

/// The communication points k*h as numpy's `np.arange(n + 1) * step`.
pub fn points(stop: f64, step: f64) -> Vec<f64> {
    let n = (stop / step + 1e-9).floor() as usize;
    (0..=n).map(|k| k as f64 * step).collect()
}

/// Rows of the run, flat (no allocation per step): `plant_row(k)` and `ctrl_row(k)` hold what
/// `plan` reads, at `time[k]`.
pub struct Trace {
    pub time: Vec<f64>,
    plant: Vec<f64>,
    ctrl: Vec<f64>,
    plant_width: usize,
    ctrl_width: usize,
}

impl Trace {
    pub fn plant_row(&self, k: usize) -> &[f64] {
        &self.plant[k * self.plant_width..(k + 1) * self.plant_width]
    }

    pub fn ctrl_row(&self, k: usize) -> &[f64] {
        &self.ctrl[k * self.ctrl_width..(k + 1) * self.ctrl_width]
    }
}

struct Wires<'a> {
    plan: &'a Plan,
    to_ctrl_vrs: Vec<u32>,
    to_ctrl_values: Vec<f64>,
    to_plant_vrs: Vec<u32>,
    to_plant_values: Vec<f64>,
}

impl<'a> Wires<'a> {
    fn new(plan: &'a Plan) -> Self {
        Wires {
            plan,
            to_ctrl_vrs: plan.to_ctrl.iter().map(|c| c.1).collect(),
            to_ctrl_values: vec![0.0; plan.to_ctrl.len()],
            to_plant_vrs: plan.to_plant.iter().map(|c| c.1).collect(),
            to_plant_values: vec![0.0; plan.to_plant.len()],
        }
    }

    fn feed_ctrl(&mut self, ctrl: &mut Slave, y: &[f64]) -> Result<(), String> {
        for (v, (i, _)) in self.to_ctrl_values.iter_mut().zip(&self.plan.to_ctrl) {
            *v = y[*i];
        }
        ctrl.set_reals(&self.to_ctrl_vrs, &self.to_ctrl_values)
    }

    fn feed_plant(&mut self, plant: &mut Slave, c: &[f64]) -> Result<(), String> {
        for (v, (i, _)) in self.to_plant_values.iter_mut().zip(&self.plan.to_plant) {
            *v = c[*i];
        }
        plant.set_reals(&self.to_plant_vrs, &self.to_plant_values)
    }
}

/// The changes grouped by the index of the point they are set at (those after the last point
/// dropped, as the sweep's worker drops a load step after --stop).
fn changes_by_point<'a>(changes: &'a [Change], time: &[f64]) -> Vec<(usize, Vec<&'a Change>)> {
    let mut sorted: Vec<&'a Change> = changes.iter().collect();
    sorted.sort_by(|a, b| a.time.total_cmp(&b.time));
    let mut out: Vec<(usize, Vec<&'a Change>)> = Vec::new();
    for c in sorted {
        let due = c.time - 1e-9 * c.time.abs().max(1.0);
        let Some(k) = time.iter().position(|&t| t >= due) else { continue };
        match out.last_mut() {
            Some((last, group)) if *last == k => group.push(c),
            _ => out.push((k, vec![c])),
        }
    }
    out
}

/// Sets one point's changes: each instance's Reals in one call, its Integers in another, so
/// values checked together (T_s >= T_c) move together.
fn apply(group: &[&Change], plant: &mut Slave, ctrl: &mut Slave) -> Result<(), String> {
    for on_plant in [true, false] {
        let slave: &mut Slave = if on_plant { &mut *plant } else { &mut *ctrl };
        let mut reals = (Vec::new(), Vec::new());
        let mut ints = (Vec::new(), Vec::new());
        for c in group.iter().filter(|c| c.on_plant == on_plant) {
            let v = slave.variable(&c.name)?.clone();
            match v.kind {
                crate::archive::Kind::Real => {
                    reals.0.push(v.vr);
                    reals.1.push(c.value);
                }
                crate::archive::Kind::Integer if c.value.fract() == 0.0 => {
                    ints.0.push(v.vr);
                    ints.1.push(c.value as i32);
                }
                _ => return Err(format!("{}.{}: cannot set {} during the run", slave.role, c.name, c.value)),
            }
        }
        if !reals.0.is_empty() {
            slave.set_reals(&reals.0, &reals.1)?;
        }
        if !ints.0.is_empty() {
            slave.set_integers(&ints.0, &ints.1)?;
        }
    }
    Ok(())
}

pub fn run(plant: &mut Slave, ctrl: &mut Slave, plan: &Plan, time: &[f64], step: f64, changes: &[Change]) -> Result<Trace, String> {
    let n = time.len() - 1;
    let mut wires = Wires::new(plan);
    let due = changes_by_point(changes, time);
    let mut next_change = due.iter().peekable();
    let mut y = vec![0.0; plan.plant_read.len()];
    let mut c = vec![0.0; plan.ctrl_read.len()];
    let (pw, cw) = (y.len(), c.len());
    let mut trace = Trace {
        time: time.to_vec(),
        plant: Vec::with_capacity((n + 1) * pw),
        ctrl: Vec::with_capacity((n + 1) * cw),
        plant_width: pw,
        ctrl_width: cw,
    };
    for (k, &t) in time.iter().enumerate() {
        if let Some((_, group)) = next_change.next_if(|(at, _)| *at == k) {
            apply(group, plant, ctrl)?;
        }
        if plan.order != Order::PlantFirst || k == 0 {
            plant.get_reals(&plan.plant_read, &mut y)?;
            if plan.order == Order::Jacobi {
                ctrl.get_reals(&plan.ctrl_read, &mut c)?;
                wires.feed_ctrl(ctrl, &y)?;
            } else {
                wires.feed_ctrl(ctrl, &y)?;
                ctrl.get_reals(&plan.ctrl_read, &mut c)?;
            }
            wires.feed_plant(plant, &c)?;
        }
        trace.plant.extend_from_slice(&y);
        trace.ctrl.extend_from_slice(&c);
        if k == n {
            break;
        }
        if plan.order == Order::PlantFirst {
            plant.do_step(t, step)?;
            plant.get_reals(&plan.plant_read, &mut y)?;
            wires.feed_ctrl(ctrl, &y)?;
            ctrl.do_step(t, step)?;
            ctrl.get_reals(&plan.ctrl_read, &mut c)?;
            wires.feed_plant(plant, &c)?;
        } else {
            ctrl.do_step(t, step)?;
            plant.do_step(t, step)?;
        }
    }
    Ok(trace)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_are_k_times_h_up_to_stop() {
        let p = points(1.0, 0.004);
        assert_eq!(p.len(), 251);
        assert_eq!(p[250], 250.0 * 0.004);
        assert_eq!(points(0.01, 0.004).len(), 3);
    }

    #[test]
    fn changes_go_to_the_first_point_at_or_after_their_time() {
        let time = points(1.0, 0.25);
        let c = |t: f64| Change { time: t, on_plant: true, name: "T_load".into(), value: t };
        let changes = [c(0.5), c(0.3), c(0.5 - 1e-12), c(2.0)];
        let due = changes_by_point(&changes, &time);
        let at: Vec<(usize, usize)> = due.iter().map(|(k, g)| (*k, g.len())).collect();
        assert_eq!(at, vec![(2, 3)]); // 0.3 -> t = 0.5 too; 2.0 is after the last point
    }
}
