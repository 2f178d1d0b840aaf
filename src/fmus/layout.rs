//! The wheelset block of the coupling interface (INTERFACE.md), the one layout both units share:
//! wheelset k (from 1) owns the value references `100·k + 0..99`, with its position at offset 0, the
//! loads on the rails at 1..4 (left) and 5..8 (right), and the rail motions at 10..15 (left) and
//! 20..25 (right). The train unit's own wheel outputs sit in the same block at higher offsets
//! (`fmus::train`). Both units encode and decode wheelset references only through this module.

use crate::interface::Side;

/// Value references per wheelset block: wheelset k starts at `BLOCK · k`.
pub const BLOCK: u32 = 100;
/// Offset of `wheelset[k].x`.
pub const OFF_X: u32 = 0;
/// Offset of `wheelset[k].<side>.Fx`, by [`Side::index`]; `Fy`, `Fz`, `Mx` follow.
pub const OFF_FORCE: [u32; 2] = [1, 5];
/// Offset of `wheelset[k].<side>.uy`, by [`Side::index`]; `uz`, `rx`, `vy`, `vz`, `wx` follow.
pub const OFF_MOTION: [u32; 2] = [10, 20];
/// Number of force quantities per rail (`Fx`, `Fy`, `Fz`, `Mx`).
pub const FORCES: usize = 4;
/// Number of motion quantities per rail (`uy`, `uz`, `rx`, `vy`, `vz`, `wx`).
pub const MOTIONS: usize = 6;

/// Value reference of `wheelset[k].x` (k from 1).
pub fn vr_wheelset_x(k: usize) -> u32 {
    BLOCK * k as u32 + OFF_X
}

/// Value reference of `wheelset[k].<side>.<Fx|Fy|Fz|Mx>` (`q` the index in
/// [`names::FORCE_QUANTITIES`](crate::interface::names::FORCE_QUANTITIES)).
pub fn vr_force(k: usize, side: Side, q: usize) -> u32 {
    BLOCK * k as u32 + OFF_FORCE[side.index()] + q as u32
}

/// Value reference of `wheelset[k].<side>.<uy|uz|rx|vy|vz|wx>` (`q` the index in
/// [`names::MOTION_QUANTITIES`](crate::interface::names::MOTION_QUANTITIES)).
pub fn vr_motion(k: usize, side: Side, q: usize) -> u32 {
    BLOCK * k as u32 + OFF_MOTION[side.index()] + q as u32
}

/// What a value reference in a wheelset block names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WheelsetVar {
    /// `wheelset[k].x`.
    X,
    /// `wheelset[k].<side>.<force q>`.
    Force(Side, usize),
    /// `wheelset[k].<side>.<motion q>`.
    Motion(Side, usize),
    /// Another offset of the block (a unit's own quantity, or nothing).
    Other(u32),
}

/// `(k, what)` of a value reference in the block of wheelset k, `1 <= k <= wheelsets`; `None` outside
/// every block.
pub fn decode(vr: u32, wheelsets: usize) -> Option<(usize, WheelsetVar)> {
    let k = (vr / BLOCK) as usize;
    if !(1..=wheelsets).contains(&k) {
        return None;
    }
    let off = vr % BLOCK;
    let in_run = |start: u32, n: usize| (start..start + n as u32).contains(&off).then(|| (off - start) as usize);
    for side in Side::BOTH {
        if let Some(q) = in_run(OFF_FORCE[side.index()], FORCES) {
            return Some((k, WheelsetVar::Force(side, q)));
        }
        if let Some(q) = in_run(OFF_MOTION[side.index()], MOTIONS) {
            return Some((k, WheelsetVar::Motion(side, q)));
        }
    }
    Some((k, if off == OFF_X { WheelsetVar::X } else { WheelsetVar::Other(off) }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decode_inverts_every_encoder() {
        for k in 1..=16 {
            assert_eq!(decode(vr_wheelset_x(k), 16), Some((k, WheelsetVar::X)));
            for side in Side::BOTH {
                for q in 0..FORCES {
                    assert_eq!(decode(vr_force(k, side, q), 16), Some((k, WheelsetVar::Force(side, q))));
                }
                for q in 0..MOTIONS {
                    assert_eq!(decode(vr_motion(k, side, q), 16), Some((k, WheelsetVar::Motion(side, q))));
                }
            }
        }
        assert_eq!(decode(99, 16), None);
        assert_eq!(decode(1700, 16), None);
        assert_eq!(decode(109, 16), Some((1, WheelsetVar::Other(9))));
    }
}
