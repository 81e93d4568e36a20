//! The rotations of the Acclaim conversion: a bone's `axis` frame C, its
//! dof rotation M, and the three Euler angles (channels `Zrotation
//! Yrotation Xrotation`) whose product is the bone's local rotation
//! C * M * C^-1 in the clip model.
//!
//! Matrices act on column vectors, as in [`crate::clip::kinematics`]: a
//! rotation "about X first, then Y, then Z" is Rz * Ry * Rx.

use glam::DMat3;

/// A coordinate axis, naming a rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    /// Parses a three-letter rotation order such as `XYZ` (any case), each
    /// axis once.
    pub(crate) fn order(word: &[u8]) -> Option<[Axis; 3]> {
        let letter = |b: u8| match b.to_ascii_uppercase() {
            b'X' => Some(Axis::X),
            b'Y' => Some(Axis::Y),
            b'Z' => Some(Axis::Z),
            _ => None,
        };
        let [a, b, c] = word else { return None };
        let order = [letter(*a)?, letter(*b)?, letter(*c)?];
        (order[0] != order[1] && order[1] != order[2] && order[0] != order[2]).then_some(order)
    }

    fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// The rotation by `degrees` about `axis`.
pub(crate) fn about(axis: Axis, degrees: f64) -> DMat3 {
    let radians = degrees.to_radians();
    match axis {
        Axis::X => DMat3::from_rotation_x(radians),
        Axis::Y => DMat3::from_rotation_y(radians),
        Axis::Z => DMat3::from_rotation_z(radians),
    }
}

/// The rotation by the angles `xyz` (degrees about X, Y and Z), applied in
/// `order`, the first listed first: for `XYZ`, Rz * Ry * Rx.
pub(crate) fn applied_in_order(order: [Axis; 3], xyz: [f64; 3]) -> DMat3 {
    order
        .iter()
        .fold(DMat3::IDENTITY, |m, &a| about(a, xyz[a.index()]) * m)
}

/// Row `i`, column `j` of `m`.
fn at(m: &DMat3, i: usize, j: usize) -> f64 {
    m.col(j)[i]
}

/// Below this, cos(y) is taken as zero (gimbal lock): Z and X then turn
/// about the same line and only their sum or difference is determined.
const LOCK: f64 = 1e-14;

/// Angles `[z, y, x]` in degrees with Rz(z) * Ry(y) * Rx(x) = `m` (a
/// rotation), chosen among the triples that give `m` as the one nearest
/// `previous` (the last frame's), so that a joint's channels stay
/// continuous; without `previous`, the triple with y in [-90, 90].
pub(crate) fn zyx_degrees(m: &DMat3, previous: Option<[f64; 3]>) -> [f64; 3] {
    let cos_y = at(m, 0, 0).hypot(at(m, 1, 0));
    let y = (-at(m, 2, 0)).atan2(cos_y);
    let z = if cos_y > LOCK {
        at(m, 1, 0).atan2(at(m, 0, 0))
    } else {
        // Locked: any Z will do with the matching X; keep the last frame's.
        previous.map_or(0.0, |p| p[0].to_radians())
    };
    // X from what Z and Y leave, so that the three reproduce m even where
    // Z is poorly determined (near the lock).
    let rest = DMat3::from_rotation_y(-y) * DMat3::from_rotation_z(-z) * *m;
    let x = (at(&rest, 2, 1) - at(&rest, 1, 2)).atan2(at(&rest, 1, 1) + at(&rest, 2, 2));
    let principal = [z.to_degrees(), y.to_degrees(), x.to_degrees()];
    let Some(previous) = previous else {
        return principal;
    };
    // The other form of the same rotation, then each angle moved by whole
    // turns to the nearest of the last frame's.
    let flipped = [
        principal[0] + 180.0,
        180.0 - principal[1],
        principal[2] + 180.0,
    ];
    let near = |triple: [f64; 3]| -> ([f64; 3], f64) {
        let mut out = triple;
        let mut distance = 0.0;
        for (a, &p) in out.iter_mut().zip(&previous) {
            *a += 360.0 * ((p - *a) / 360.0).round();
            distance += (*a - p) * (*a - p);
        }
        (out, distance)
    };
    let (a, da) = near(principal);
    let (b, db) = near(flipped);
    if db < da { b } else { a }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zyx(angles: [f64; 3]) -> DMat3 {
        about(Axis::Z, angles[0]) * about(Axis::Y, angles[1]) * about(Axis::X, angles[2])
    }

    fn max_difference(a: &DMat3, b: &DMat3) -> f64 {
        (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| (at(a, i, j) - at(b, i, j)).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn orders_parse_with_each_axis_once() {
        assert_eq!(Axis::order(b"xyz"), Some([Axis::X, Axis::Y, Axis::Z]));
        assert_eq!(Axis::order(b"ZXY"), Some([Axis::Z, Axis::X, Axis::Y]));
        assert_eq!(Axis::order(b"XXY"), None);
        assert_eq!(Axis::order(b"XY"), None);
        assert_eq!(Axis::order(b"XYW"), None);
    }

    #[test]
    fn the_first_axis_listed_is_applied_first() {
        let m = applied_in_order([Axis::X, Axis::Y, Axis::Z], [10.0, 20.0, 30.0]);
        assert!(max_difference(&m, &zyx([30.0, 20.0, 10.0])) < 1e-15);
        // X by 90 takes +Y to +Z; then Z by 90 leaves +Z alone.
        let m = applied_in_order([Axis::X, Axis::Y, Axis::Z], [90.0, 0.0, 90.0]);
        assert!((m * glam::DVec3::Y - glam::DVec3::Z).length() < 1e-15);
    }

    #[test]
    fn decomposition_reproduces_the_rotation() {
        let mut previous = None;
        for k in 0..2000 {
            let t = k as f64;
            let angles = [
                (t * 0.37).sin() * 400.0,
                (t * 0.011).sin() * 95.0,
                (t * 0.23).cos() * 300.0,
            ];
            let m = zyx(angles);
            let got = zyx_degrees(&m, previous);
            assert!(got.iter().all(|a| a.is_finite()));
            let d = max_difference(&zyx(got), &m);
            assert!(d < 1e-12, "{angles:?} -> {got:?}: {d}");
            previous = Some(got);
        }
    }

    #[test]
    fn gimbal_lock_gives_finite_angles_that_keep_z() {
        for y in [90.0, -90.0, 90.0 - 1e-9, -90.0 + 1e-12] {
            let m = zyx([30.0, y, 50.0]);
            let got = zyx_degrees(&m, Some([31.0, 89.0, 49.0]));
            assert!(got.iter().all(|a| a.is_finite()), "{got:?}");
            assert!(max_difference(&zyx(got), &m) < 1e-12, "{y}: {got:?}");
        }
        let locked = zyx([30.0, 90.0, 50.0]);
        let got = zyx_degrees(&locked, Some([31.0, 89.0, 49.0]));
        assert!((got[0] - 31.0).abs() < 1e-9, "{got:?}");
    }

    #[test]
    fn continuity_follows_unwrapped_angles() {
        // 574 degrees about Z (a pirouette's root) stays 574 after 570.
        let got = zyx_degrees(&zyx([574.0, 10.0, -5.0]), Some([570.0, 10.0, -5.0]));
        assert!((got[0] - 574.0).abs() < 1e-9 && (got[1] - 10.0).abs() < 1e-9);
        assert!((got[2] + 5.0).abs() < 1e-9, "{got:?}");
        // Without a previous frame, y is in [-90, 90].
        let got = zyx_degrees(&zyx([200.0, 120.0, 0.0]), None);
        assert!((-90.0..=90.0).contains(&got[1]), "{got:?}");
    }
}
