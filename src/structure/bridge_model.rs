//! One type for the bridge unit to hold either structural model: the v1 span from parameters, or a
//! general FE bridge from a `bridge.file`. Every method forwards to the model it holds.

use super::{
    FeBridge, MidspanResponse, SimpleSpanBridge, SimpleSpanParams, SolveOptions, StructureError,
};
use crate::interface::{GroundAcceleration, RailMotion, Side, WheelsetLoad};

/// Either structural model behind the bridge unit.
#[derive(Debug, Clone)]
pub enum BridgeModel {
    /// The simply supported span of the unit v1 (`span.*` parameters).
    SimpleSpan(SimpleSpanBridge),
    /// A bridge built from a file (`bridge.file`).
    Fe(Box<FeBridge>),
}

impl BridgeModel {
    /// The v1 span.
    pub fn simple_span(
        params: &SimpleSpanParams,
        n_wheelsets: usize,
    ) -> Result<Self, StructureError> {
        Ok(Self::SimpleSpan(SimpleSpanBridge::new(
            params,
            n_wheelsets,
        )?))
    }

    /// A bridge file: a path, or a resource name looked up in `<resources>/bridges/<name>.toml`.
    pub fn from_bridge_file(
        name_or_path: &str,
        resources: Option<&std::path::Path>,
        n_wheelsets: usize,
        options: SolveOptions,
    ) -> Result<Self, StructureError> {
        Ok(Self::Fe(Box::new(FeBridge::from_file(
            name_or_path,
            resources,
            n_wheelsets,
            options,
        )?)))
    }

    /// See [`SimpleSpanBridge::set_current_inputs`].
    pub fn set_current_inputs(&mut self, loads: &[WheelsetLoad], ground: GroundAcceleration) {
        match self {
            Self::SimpleSpan(b) => b.set_current_inputs(loads, ground),
            Self::Fe(b) => b.set_current_inputs(loads, ground),
        }
    }

    /// See [`SimpleSpanBridge::step`].
    pub fn step(
        &mut self,
        h: f64,
        loads_end: &[WheelsetLoad],
        ground_end: GroundAcceleration,
    ) -> Result<(), StructureError> {
        match self {
            Self::SimpleSpan(b) => b.step(h, loads_end, ground_end),
            Self::Fe(b) => b.step(h, loads_end, ground_end),
        }
    }

    /// Rail motion at wheelset `k` (0-based).
    pub fn rail_motion(&self, k: usize, side: Side) -> RailMotion {
        match self {
            Self::SimpleSpan(b) => b.rail_motion(k, side),
            Self::Fe(b) => b.rail_motion(k, side),
        }
    }

    /// Number of spans (`span[j]` outputs).
    pub fn span_count(&self) -> usize {
        match self {
            Self::SimpleSpan(_) => 1,
            Self::Fe(b) => b.span_count(),
        }
    }

    /// Midspan response of span `j` (0-based); zeros for `j` out of range.
    pub fn span_midspan(&self, j: usize) -> MidspanResponse {
        match self {
            Self::SimpleSpan(b) if j == 0 => b.midspan(),
            Self::SimpleSpan(_) => MidspanResponse::default(),
            Self::Fe(b) => b.span_midspan(j),
        }
    }

    /// Natural frequencies (Hz), lowest first.
    pub fn frequencies(&self, n: usize) -> Vec<f64> {
        match self {
            Self::SimpleSpan(b) => b.frequencies(n),
            Self::Fe(b) => b.frequencies(n),
        }
    }

    /// Running maximum |vertical deck acceleration| (m/s²); `None` for the v1 span, which does not
    /// track it.
    pub fn max_deck_acceleration(&self) -> Option<f64> {
        match self {
            Self::SimpleSpan(_) => None,
            Self::Fe(b) => Some(b.max_deck_acceleration()),
        }
    }

    /// Crosswind per span at the current time (m/s); the v1 span has no wind model and ignores it.
    pub fn set_current_wind(&mut self, u: &[f64]) {
        if let Self::Fe(b) = self {
            b.set_current_wind(u);
        }
    }

    /// Crosswind per span at the end of the next step (m/s); ignored by the v1 span.
    pub fn set_wind(&mut self, u: &[f64]) {
        if let Self::Fe(b) = self {
            b.set_wind(u);
        }
    }

    /// See [`SimpleSpanBridge::save_state`].
    pub fn save_state(&self) -> Vec<f64> {
        match self {
            Self::SimpleSpan(b) => b.save_state(),
            Self::Fe(b) => b.save_state(),
        }
    }

    /// See [`SimpleSpanBridge::restore_state`].
    pub fn restore_state(&mut self, state: &[f64]) -> Result<(), StructureError> {
        match self {
            Self::SimpleSpan(b) => b.restore_state(state),
            Self::Fe(b) => b.restore_state(state),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_models_answer_alike_on_the_same_span() {
        let mut a = BridgeModel::simple_span(&SimpleSpanParams::default(), 1).unwrap();
        let res = super::super::BridgeDefinition::source_resources();
        let opts = SolveOptions {
            solver: crate::fem::solver::SolverKind::Band,
            ..Default::default()
        };
        let mut b = BridgeModel::from_bridge_file("simple_span", Some(&res), 1, opts).unwrap();
        let mut load = WheelsetLoad {
            x: 3.0,
            ..Default::default()
        };
        load.rails[0].fz = -100e3;
        load.rails[1].fy = 5e3;
        for m in [&mut a, &mut b] {
            m.set_current_inputs(&[load], GroundAcceleration::default());
            for s in 1..=50 {
                load.x = 3.0 + 0.05 * s as f64;
                m.step(1e-3, &[load], GroundAcceleration { ay: 0.1, az: 0.0 })
                    .unwrap();
            }
            load.x = 3.0;
        }
        let (ra, rb) = (a.rail_motion(0, Side::Left), b.rail_motion(0, Side::Left));
        // same physics; the two damping fits differ only by round-off in the target frequencies
        assert!(
            (ra.uz - rb.uz).abs() < 1e-6 * ra.uz.abs(),
            "{ra:?} vs {rb:?}"
        );
        assert!(
            (ra.uy - rb.uy).abs() < 1e-6 * ra.uy.abs(),
            "{ra:?} vs {rb:?}"
        );
        assert_eq!(a.span_count(), 1);
        assert!(b.max_deck_acceleration().unwrap() > 0.0);
    }
}
