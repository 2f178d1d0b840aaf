//! Modal reduction against the full model on alverca: a 16-wheelset train at 300 km/h.

use railbridge::interface::{GroundAcceleration, Side, WheelsetLoad};
use railbridge::structure::{BridgeDefinition, FeBridge, SolveOptions, StructuralModel};

/// The shipped resources folder of the source tree.
fn source_resources() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")
}

fn train(t: f64) -> Vec<WheelsetLoad> {
    let v = 300.0 / 3.6;
    (0..16)
        .map(|i| {
            let car = (i / 4) as f64;
            let offs = [0.0, 2.5, 17.5, 20.0][i % 4];
            let mut l = WheelsetLoad {
                x: v * t - car * 25.0 - offs,
                ..Default::default()
            };
            for s in Side::BOTH {
                l.rails[s.index()].fz = -70e3;
            }
            l
        })
        .collect()
}

/// Midspan uz of span 3 and rail uz under the leading wheelset over 1.2 s.
fn run(opts: SolveOptions) -> (Vec<f64>, Vec<f64>) {
    let def = BridgeDefinition::from_path(
        &source_resources().join("bridges/alverca.toml"),
    )
    .unwrap();
    let mut b = FeBridge::new(&def, 16, opts).unwrap();
    b.set_current_inputs(&train(0.0), GroundAcceleration::default());
    let h = 2e-3;
    let (mut mid, mut rail) = (Vec::new(), Vec::new());
    for s in 1..=600 {
        let t = s as f64 * h;
        b.step(h, &train(t), GroundAcceleration::default()).unwrap();
        mid.push(b.span_midspan(2).uz);
        rail.push(b.rail_motion(0, Side::Left).uz);
    }
    (mid, rail)
}

fn rel_error(a: &[f64], reference: &[f64]) -> f64 {
    let peak = reference.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(reference)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / peak
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn modal_reduction_error_against_the_full_model() {
    let (mid_full, rail_full) = run(SolveOptions::default());
    let mut last_mid = f64::INFINITY;
    for n in [30, 100] {
        let (mid, rail) = run(SolveOptions {
            modal_modes: Some(n),
            ..Default::default()
        });
        let (em, er) = (rel_error(&mid, &mid_full), rel_error(&rail, &rail_full));
        eprintln!("alverca, {n} modes: span 3 midspan uz error {:.2} % of peak, rail uz under wheelset 1 error {:.1} % of peak", 100.0 * em, 100.0 * er);
        assert!(em < last_mid, "more modes must not be worse");
        last_mid = em;
    }
    assert!(last_mid < 0.05, "100 modes: midspan error {last_mid}");
}
