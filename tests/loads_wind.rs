//! The crosswind field a scenario generates (`wind.csv`: `car[c].wind.u`, `span[j].wind.u`) against
//! the model's formula, evaluated here independently:
//!
//! `u(x, t) = r(t)·[ū + (û − ū)·exp(−|x − x_p|/L_s)]`, `û = ū·(1 + A·I)`, A = 2.84, I = 0.2465,
//! L_s = 150 m, frozen in time; r(t) rises linearly from 0 to 1 over `wind.ramp` from the time the
//! first wheelset enters the bridge and falls back over `wind.ramp` from the time the last wheelset
//! has left; car c's reference point is (c − ½)·25 m behind the first wheelset, a span's is its
//! midpoint. The file prints every value in full (shortest round trip), so the tolerance is 1e-9 m/s.

use railbridge::scenario::Scenario;
use std::path::Path;

const TOL: f64 = 1e-9;

fn ramp(t: f64, enter: f64, leave: f64, rise: f64) -> f64 {
    let up = |a: f64| if t <= a { 0.0 } else if t >= a + rise { 1.0 } else { (t - a) / rise };
    up(enter) * (1.0 - up(leave))
}

#[test]
fn generated_gust_field_follows_the_formula() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::read(&root.join("examples/seed/volga_extreme.toml")).unwrap();
    let resources = root.join("resources");
    let dir = std::env::temp_dir().join(format!("railbridge-wind-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = s.prepare(&dir, &resources).unwrap();
    let text = std::fs::read_to_string(p.inputs.iter().find(|f| f.ends_with("wind.csv")).unwrap()).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,car[1].wind.u,car[2].wind.u,span[1].wind.u,span[2].wind.u,span[3].wind.u,span[4].wind.u"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();

    // The scenario: 420 km/h from x = −10 m, Volga 98 + 190 + 190 + 98 m, peak at midspan of span 3.
    let (mean, v, x0) = (20.0, 420.0 / 3.6, -10.0);
    let gust = mean * 2.84 * 0.2465;
    let (xp, ls) = (98.0 + 190.0 + 95.0, 150.0);
    let mids = [49.0, 98.0 + 95.0, 98.0 + 190.0 + 95.0, 98.0 + 380.0 + 49.0];
    let train = s.train_length(&resources).unwrap();
    let (enter, leave) = (-x0 / v, (576.0 + train - x0) / v);
    let u = |x: f64, t: f64| ramp(t, enter, leave, 1.0) * (mean + gust * (-(x - xp).abs() / ls).exp());

    let mut checked = 0;
    let mut peak_seen: f64 = 0.0;
    for row in &rows {
        let t = row[0];
        for c in 1..=2 {
            let x = x0 - (c as f64 - 0.5) * 25.0 + v * t;
            assert!((row[c] - u(x, t)).abs() < TOL, "car {c} at t = {t}: {} vs {}", row[c], u(x, t));
            peak_seen = peak_seen.max(row[c]);
        }
        for (j, m) in mids.iter().enumerate() {
            assert!((row[3 + j] - u(*m, t)).abs() < TOL, "span {} at t = {t}: {} vs {}", j + 1, row[3 + j], u(*m, t));
        }
        checked += 1;
    }
    assert!(checked > 500, "{checked} rows");
    // Closed-form landmarks: nothing before the train enters, half the wind halfway up the ramp, the
    // peak 34.0 m/s at the third midspan while the train is on the bridge, nothing after the fall.
    let at = |t: f64| rows.iter().min_by(|a, b| (a[0] - t).abs().total_cmp(&(b[0] - t).abs())).unwrap();
    assert!(at(0.0)[1..].iter().all(|x| *x == 0.0));
    let r_mid = at(enter + 0.5);
    let span1 = ramp(r_mid[0], enter, leave, 1.0) * (mean + gust * (-(49.0f64 - xp).abs() / ls).exp());
    assert!((r_mid[3] - span1).abs() < TOL && (ramp(r_mid[0], enter, leave, 1.0) - 0.5).abs() < 0.01);
    let mid_rows: Vec<_> = rows.iter().filter(|r| r[0] > enter + 1.0 && r[0] < leave).collect();
    assert!(mid_rows.iter().all(|r| (r[5] - (mean + gust)).abs() < TOL), "span 3 midspan sees the peak û = {}", mean + gust);
    assert!((mean + gust - 34.0).abs() < 0.01, "û = {} for ū = 20 m/s", mean + gust);
    // Car 1 runs through the peak: its largest value is within the sampling of 0.01 s (1.17 m at
    // 420 km/h) of û: û − (û − ū)·(1 − e^(−1.17/150)) ≥ û − 0.11 m/s.
    assert!(peak_seen <= mean + gust + TOL && peak_seen > mean + gust - 0.11, "{peak_seen}");
    if let Some(last) = rows.last() {
        if last[0] > leave + 1.0 {
            assert!(last[1..].iter().all(|x| *x == 0.0));
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
