//! The coupled static start: before the first step, the train and the structure are brought to the
//! static equilibrium of the train standing on the flexible track, so that no start transient (a train
//! dropped onto rails that have not yet settled under it) enters the safety maxima.
//!
//! In Initialization Mode the bridge unit answers the rail motion of the structure in static equilibrium
//! under the wheel loads set as its inputs, and the train unit the contact forces of its static
//! equilibrium on the rail motion set as its inputs. The start is the fixed point of the map
//! `x ↦ H(x)`: the train set on the rail motion `x` gives its forces, the bridge set on those forces
//! gives the rail motion `H(x)`. The iterations are Gauss–Seidel (`x ← H(x)`): a car carries its weight
//! whatever the rail heights, and with a bogie pivoting on its secondary suspension at its centre the
//! split among the wheels is statically determinate, so the wheel loads answer a change of the rail
//! heights only through second-order terms (the pitch of the bogies and car bodies); the track gives way
//! by about 1 mm under 130 kN, so each iteration shrinks the difference by orders of magnitude and a
//! few iterations meet the coupling tolerance. They stop when every variable's change is within
//! the coupling's tolerance `abs_tol[j] + rel_tol·|x_j|`; a fixed point not reached within the
//! coupling's iteration limit is refused, rather than starting with a transient.
//!
//! A wheelset off the modelled track reads rigid rails (zeros), so a train that has no wheel on the
//! model converges at the first iteration with the train as the units built it.

use super::coupling::{default_abs_tol, CouplingOptions, CouplingUnit, UnitError};

/// Why the static start could not be established.
#[derive(Debug, thiserror::Error)]
pub enum StaticStartError {
    /// A unit refused an input or failed to answer in Initialization Mode.
    #[error("static start, iteration {iteration}: {unit}: {cause}")]
    Unit {
        /// The unit.
        unit: String,
        /// Iteration (1-based).
        iteration: usize,
        /// Its error.
        cause: UnitError,
    },
    /// The fixed point was not reached.
    #[error("static start: the train on the flexible track did not settle in {iterations} iterations: {worst} changed by {change:.3e} in the last one (limit {limit:.3e}); the run would start with a transient")]
    NotConverged {
        /// Iterations made.
        iterations: usize,
        /// The interface variable farthest from its limit.
        worst: String,
        /// Its change in the last iteration.
        change: f64,
        /// Its limit.
        limit: f64,
    },
    /// Inconsistent sizes.
    #[error("static start: {0}")]
    Setup(String),
}

/// What the static start did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StaticStart {
    /// Evaluations of the map `x ↦ H(x)` (1 when the train does not load the modelled track).
    pub iterations: usize,
    /// Largest change of the last iteration relative to its limit (≤ 1).
    pub ratio: f64,
}

/// Largest `|new − old| / limit(j, new)` and where.
fn worst_change(old: &[f64], new: &[f64], limit: &dyn Fn(usize, f64) -> f64) -> (usize, f64) {
    let mut worst = (0, 0.0f64);
    for (j, (a, b)) in old.iter().zip(new).enumerate() {
        // An exact agreement meets any limit, a zero one included.
        let change = (b - a).abs();
        let ratio = if change == 0.0 { 0.0 } else { change / limit(j, *b) };
        if ratio > worst.1 || !ratio.is_finite() {
            worst = (j, if ratio.is_finite() { ratio } else { f64::INFINITY });
        }
    }
    worst
}

/// The fixed point `x = H(x)` by Gauss–Seidel iterations from `x`, stopping when every `|Δx_j|` is
/// within `limit(j, x_j)`. On success `x` holds the last output of `map`; an error of `map` is passed
/// on with the iteration it happened in. Used by the co-simulation master and the monolithic reference
/// alike.
pub fn settle<E>(
    x: &mut Vec<f64>,
    limit: &dyn Fn(usize, f64) -> f64,
    max_iterations: usize,
    mut map: impl FnMut(&[f64], &mut Vec<f64>) -> Result<(), E>,
    mut not_converged: impl FnMut(usize, usize, f64, f64) -> E,
) -> Result<StaticStart, E> {
    let mut next = vec![0.0; x.len()];
    let mut last = (0, f64::INFINITY);
    for iteration in 1..=max_iterations.max(1) {
        map(x, &mut next)?;
        last = worst_change(x, &next, limit);
        std::mem::swap(x, &mut next);
        if last.1 <= 1.0 {
            return Ok(StaticStart { iterations: iteration, ratio: last.1 });
        }
    }
    let j = last.0;
    let value = x.get(j).copied().unwrap_or(0.0);
    let change = (value - next.get(j).copied().unwrap_or(0.0)).abs();
    Err(not_converged(max_iterations.max(1), j, change, limit(j, value)))
}

/// The absolute tolerance of every structure output, as the coupling resolves it.
fn abs_tolerances(opts: &CouplingOptions, names_x: &[String]) -> Result<Vec<f64>, StaticStartError> {
    match opts.abs_tol.len() {
        0 => Ok(names_x.iter().map(|n| default_abs_tol(n)).collect()),
        1 => Ok(vec![opts.abs_tol[0]; names_x.len()]),
        n if n == names_x.len() => Ok(opts.abs_tol.clone()),
        n => Err(StaticStartError::Setup(format!("expected {} absolute tolerances but got {n}", names_x.len()))),
    }
}

/// The static start of two units in Initialization Mode: `train` (its connected outputs are the
/// bridge's connected inputs, `n_f` of them) and `bridge` (its connected outputs `names_x` are the
/// train's connected inputs), to the tolerances and within the iteration limit of `opts`. Leaves the
/// train on the rail motion of the last iteration but one and the bridge under the train's forces
/// there, their difference within the tolerance.
pub fn static_start<A: CouplingUnit, B: CouplingUnit>(
    train: &mut A,
    bridge: &mut B,
    n_f: usize,
    names_x: &[String],
    opts: &CouplingOptions,
) -> Result<StaticStart, StaticStartError> {
    let abs = abs_tolerances(opts, names_x)?;
    let rel = opts.rel_tol;
    let limit = move |j: usize, v: f64| abs[j] + rel * v.abs();
    let mut f = vec![0.0; n_f];
    // The train's rail inputs start where the units put them (zero: rigid rails) and are set only when
    // the structure moves them, so a train off the modelled track is left exactly as it was built.
    let mut x = vec![0.0; names_x.len()];
    let mut iteration = 0;
    let unit = |name: &str, iteration: usize| {
        let name = name.to_string();
        move |cause: UnitError| StaticStartError::Unit { unit: name, iteration, cause }
    };
    let names = names_x.to_vec();
    settle(
        &mut x,
        &limit,
        opts.max_iterations,
        |x, next| {
            iteration += 1;
            if iteration > 1 {
                train.set_inputs(x).map_err(unit(train.name(), iteration))?;
            }
            train.get_outputs(&mut f).map_err(unit(train.name(), iteration))?;
            bridge.set_inputs(&f).map_err(unit(bridge.name(), iteration))?;
            bridge.get_outputs(next).map_err(unit(bridge.name(), iteration))
        },
        |iterations, j, change, limit| StaticStartError::NotConverged { iterations, worst: names[j].clone(), change, limit },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear pair: the "train" gives f = w + k·(x − x̄) per wheel, the "bridge" x = −c·f.
    struct Lin {
        name: &'static str,
        k: f64,
        inputs: Vec<f64>,
        set_calls: usize,
    }

    impl CouplingUnit for Lin {
        fn name(&self) -> &str {
            self.name
        }
        fn set_inputs(&mut self, values: &[f64]) -> Result<(), UnitError> {
            self.inputs = values.to_vec();
            self.set_calls += 1;
            Ok(())
        }
        fn get_outputs(&mut self, out: &mut [f64]) -> Result<(), UnitError> {
            if self.name == "train" {
                // Two wheels of a rigid beam on springs k: the weight 2w is carried whatever the mean.
                let mean = 0.5 * (self.inputs[0] + self.inputs[1]);
                out[0] = -1e5 + self.k * (self.inputs[0] - mean);
                out[1] = -1e5 + self.k * (self.inputs[1] - mean);
            } else {
                // The rail under wheel 1 gives way 1 mm per 100 kN, under wheel 2 it is rigid.
                out[0] = 1e-8 * self.inputs[0];
                out[1] = 0.0;
            }
            Ok(())
        }
        fn do_step(&mut self, _t: f64, _h: f64) -> Result<(), UnitError> {
            Err("no steps here".into())
        }
        fn save(&mut self) -> Result<(), UnitError> {
            Ok(())
        }
        fn restore(&mut self) -> Result<(), UnitError> {
            Ok(())
        }
        fn can_roll_back(&self) -> bool {
            true
        }
    }

    fn pair(k: f64) -> (Lin, Lin) {
        (Lin { name: "train", k, inputs: vec![0.0; 2], set_calls: 0 }, Lin { name: "bridge", k: 0.0, inputs: vec![0.0; 2], set_calls: 0 })
    }

    #[test]
    fn the_fixed_point_of_a_linear_pair_is_its_closed_form() {
        // x1 = c·f1, f1 = −w + k·(x1 − x2)/2 with x2 = 0: x1 = −c·w/(1 − c·k/2).
        let (c, w, k) = (1e-8, 1e5, 2e6);
        let (mut t, mut b) = pair(k);
        let names = vec!["wheelset[1].left.uz".to_string(), "wheelset[2].left.uz".to_string()];
        let opts = CouplingOptions { rel_tol: 0.0, abs_tol: vec![1e-13], ..Default::default() };
        let r = static_start(&mut t, &mut b, 2, &names, &opts).unwrap();
        let exact = -c * w / (1.0 - c * k / 2.0);
        assert!((t.inputs[0] - exact).abs() <= 1e-12, "{} vs {exact}", t.inputs[0]);
        // contraction c·k/2 = 0.01: from 1 mm to 1e-13 m in a handful of iterations
        assert!(r.iterations <= 8, "{r:?}");
    }

    #[test]
    fn rigid_rails_need_one_iteration_and_leave_the_train_untouched() {
        let (mut t, b) = pair(2e6);
        struct Rigid(Lin);
        let names = vec!["a.uz".to_string(), "b.uz".to_string()];
        let mut rb = Rigid(b);
        impl CouplingUnit for Rigid {
            fn name(&self) -> &str {
                "bridge"
            }
            fn set_inputs(&mut self, v: &[f64]) -> Result<(), UnitError> {
                self.0.set_inputs(v)
            }
            fn get_outputs(&mut self, out: &mut [f64]) -> Result<(), UnitError> {
                out.iter_mut().for_each(|x| *x = 0.0);
                Ok(())
            }
            fn do_step(&mut self, t: f64, h: f64) -> Result<(), UnitError> {
                self.0.do_step(t, h)
            }
            fn save(&mut self) -> Result<(), UnitError> {
                Ok(())
            }
            fn restore(&mut self) -> Result<(), UnitError> {
                Ok(())
            }
            fn can_roll_back(&self) -> bool {
                true
            }
        }
        let r = static_start(&mut t, &mut rb, 2, &names, &CouplingOptions::default()).unwrap();
        assert_eq!(r.iterations, 1);
        assert_eq!(t.set_calls, 0);
    }

    #[test]
    fn a_diverging_fixed_point_is_refused_naming_the_variable() {
        // c·k/2 = 3: every iteration triples the difference.
        let (mut t, mut b) = pair(6e8);
        let names = vec!["wheelset[1].left.uz".to_string(), "wheelset[2].left.uz".to_string()];
        let opts = CouplingOptions { max_iterations: 10, ..Default::default() };
        let e = static_start(&mut t, &mut b, 2, &names, &opts).unwrap_err().to_string();
        assert!(e.contains("did not settle in 10 iterations") && e.contains("wheelset[1].left.uz"), "{e}");
    }
}
