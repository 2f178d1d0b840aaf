//! Shared by the contact tests: the conical wheel on a cylindrical rail head, whose contact has closed
//! forms (a single non-conformal contact with an exactly parabolic overlap across).
#![allow(dead_code)]

use std::path::PathBuf;

/// Cone 1:20.
pub const TAN_G: f64 = 0.05;
/// Rail head radius, m.
pub const R_RAIL: f64 = 0.040;

/// Writes the two profile tables (native convention) into a temporary folder named after `tag`: the
/// wheel F = −S·tan γ (radius falling outward, S field side positive), the rail an upright circle of
/// radius R_RAIL with its crown at 0. Returns (wheel, rail).
pub fn write_cone_profiles(tag: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("railbridge-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut w = String::from("S_mm F_mm\n");
    for i in 0..=240 {
        let s = -60.0 + 0.5 * i as f64;
        w.push_str(&format!("{s} {}\n", -s * TAN_G));
    }
    let mut r = String::from("u_mm h_mm\n");
    for i in 0..=600 {
        let u = -36.0 + 0.12 * i as f64;
        let rr = R_RAIL * 1e3;
        r.push_str(&format!("{u} {}\n", (rr * rr - u * u).sqrt() - rr));
    }
    let (wp, rp) = (dir.join("cone.txt"), dir.join("cylinder.txt"));
    std::fs::write(&wp, w).unwrap();
    std::fs::write(&rp, r).unwrap();
    (wp, rp)
}
