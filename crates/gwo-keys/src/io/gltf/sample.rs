//! Sampling a glTF animation channel at any time: STEP holds, LINEAR lerps (slerps rotations on the shortest arc), CUBICSPLINE evaluates the Hermite curve of appendix C, and before its first key or after its last a channel holds its end value.

use glam::DQuat;

/// How a sampler interpolates between keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Interpolation {
    Step,
    Linear,
    CubicSpline,
}

impl Interpolation {
    pub fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "STEP" => Interpolation::Step,
            "LINEAR" => Interpolation::Linear,
            "CUBICSPLINE" => Interpolation::CubicSpline,
            _ => return None,
        })
    }
}

/// One channel's keys, checked: times strictly increasing and finite, and
/// `width` values per key (three per key for CUBICSPLINE: in-tangent,
/// value, out-tangent).
#[derive(Debug, Clone)]
pub(crate) struct Track {
    pub times: Vec<f64>,
    pub values: Vec<f64>,
    pub width: usize,
    pub interpolation: Interpolation,
    /// Rotations are unit quaternions (x, y, z, w): slerped and normalised.
    pub rotation: bool,
}

impl Track {
    /// The value (not a tangent) of key `k`.
    pub fn key(&self, k: usize) -> &[f64] {
        let w = self.width;
        let at = match self.interpolation {
            Interpolation::CubicSpline => (3 * k + 1) * w,
            _ => k * w,
        };
        &self.values[at..at + w]
    }

    fn tangent(&self, k: usize, out: bool) -> &[f64] {
        let w = self.width;
        let at = (3 * k + if out { 2 } else { 0 }) * w;
        &self.values[at..at + w]
    }

    /// The first and last key times.
    pub fn span(&self) -> (f64, f64) {
        (self.times[0], self.times[self.times.len() - 1])
    }

    /// Whether every key holds the same value (within `eps`), and for
    /// CUBICSPLINE every tangent is zero, so the channel never moves.
    pub fn is_constant(&self, eps: f64) -> bool {
        let first = self.key(0);
        let keys_equal = (0..self.times.len()).all(|k| {
            self.key(k)
                .iter()
                .zip(first)
                .all(|(a, b)| (a - b).abs() <= eps)
        });
        let flat = self.interpolation != Interpolation::CubicSpline
            || (0..self.times.len()).all(|k| {
                self.tangent(k, false)
                    .iter()
                    .chain(self.tangent(k, true))
                    .all(|v| v.abs() <= eps)
            });
        keys_equal && flat
    }

    /// The channel's value at time `t`.
    pub fn at(&self, t: f64) -> Vec<f64> {
        let n = self.times.len();
        // The last key at or before t.
        let after = self.times.partition_point(|&k| k <= t);
        if after == 0 {
            return self.finish(self.key(0).to_vec());
        }
        if after == n {
            return self.finish(self.key(n - 1).to_vec());
        }
        let k = after - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dt = t1 - t0;
        let s = (t - t0) / dt;
        let value = match self.interpolation {
            Interpolation::Step => self.key(k).to_vec(),
            Interpolation::Linear if self.rotation => {
                let q = slerp(quat(self.key(k)), quat(self.key(k + 1)), s);
                vec![q.x, q.y, q.z, q.w]
            }
            Interpolation::Linear => {
                let (a, b) = (self.key(k), self.key(k + 1));
                a.iter().zip(b).map(|(a, b)| a + (b - a) * s).collect()
            }
            Interpolation::CubicSpline => {
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = s3 - 2.0 * s2 + s;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = s3 - s2;
                let (v0, b0) = (self.key(k), self.tangent(k, true));
                let (v1, a1) = (self.key(k + 1), self.tangent(k + 1, false));
                (0..self.width)
                    .map(|c| h00 * v0[c] + h10 * dt * b0[c] + h01 * v1[c] + h11 * dt * a1[c])
                    .collect()
            }
        };
        self.finish(value)
    }

    /// Rotations leave normalised (a STEP or end key may not be unit-length in the file).
    fn finish(&self, value: Vec<f64>) -> Vec<f64> {
        if !self.rotation {
            return value;
        }
        let q = quat(&value);
        vec![q.x, q.y, q.z, q.w]
    }
}

/// A quaternion from (x, y, z, w), normalised; the identity if it has no length.
pub(crate) fn quat(v: &[f64]) -> DQuat {
    let q = DQuat::from_xyzw(v[0], v[1], v[2], v[3]);
    let len = q.length();
    if len > 1e-12 && len.is_finite() {
        q / len
    } else {
        DQuat::IDENTITY
    }
}

/// Spherical interpolation on the shorter arc, accurate for nearby keys.
pub(crate) fn slerp(a: DQuat, b: DQuat, s: f64) -> DQuat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    // The half angle between them, from the chord lengths: well conditioned
    // at every angle, where acos(dot) is not near 0.
    let theta = 2.0 * (a - b).length().atan2((a + b).length());
    let sin = theta.sin();
    if sin < 1e-12 {
        return (a * (1.0 - s) + b * s).normalize();
    }
    let wa = ((1.0 - s) * theta).sin() / sin;
    let wb = (s * theta).sin() / sin;
    (a * wa + b * wb).normalize()
}

/// Angles (z, y, x) in radians with `Rz(z) * Ry(y) * Rx(x) == q`, y in
/// [-90, 90] degrees. Near gimbal lock z is ill-determined, so x is taken
/// from what is left once z and y are undone: the three recompose to `q`
/// to rounding at every angle, and never give NaN.
pub(crate) fn zyx_angles(q: DQuat) -> (f64, f64, f64) {
    let q = q.normalize();
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    // The rotation matrix's first column and its bottom row's first entry.
    let r00 = 1.0 - 2.0 * (y * y + z * z);
    let r10 = 2.0 * (x * y + w * z);
    let r20 = 2.0 * (x * z - w * y);
    let yaw = r10.atan2(r00);
    let pitch = (-r20).atan2(r00.hypot(r10));
    let rest = (DQuat::from_rotation_z(yaw) * DQuat::from_rotation_y(pitch)).inverse() * q;
    // `rest` is a rotation about X, up to rounding; its sign is free.
    let roll = 2.0 * rest.x.atan2(rest.w);
    let roll = if roll > std::f64::consts::PI {
        roll - std::f64::consts::TAU
    } else if roll < -std::f64::consts::PI {
        roll + std::f64::consts::TAU
    } else {
        roll
    };
    (yaw, pitch, roll)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DMat3, DVec3};

    fn recompose(q: DQuat) -> DQuat {
        let (z, y, x) = zyx_angles(q);
        DQuat::from_rotation_z(z) * DQuat::from_rotation_y(y) * DQuat::from_rotation_x(x)
    }

    #[test]
    fn euler_angles_recompose_exactly_even_at_gimbal_lock() {
        let mut worst = 0.0f64;
        let mut qs = vec![
            DQuat::IDENTITY,
            DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
            DQuat::from_rotation_y(-std::f64::consts::FRAC_PI_2),
            DQuat::from_rotation_x(std::f64::consts::PI),
            DQuat::from_xyzw(1.0, 0.0, 0.0, 4.5e-11).normalize(),
        ];
        for i in 0..2000 {
            let f = i as f64;
            let axis =
                DVec3::new((f * 0.37).sin(), (f * 0.91).cos(), (f * 1.3).sin() + 0.1).normalize();
            qs.push(DQuat::from_axis_angle(axis, f * 0.0131));
            // Near gimbal lock: pitch within 1e-9 of 90 degrees.
            qs.push(
                DQuat::from_rotation_z(f * 0.01)
                    * DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2 - 1e-9 * (f - 1000.0))
                    * DQuat::from_rotation_x(-f * 0.02),
            );
        }
        for q in qs {
            let (z, y, x) = zyx_angles(q);
            assert!(z.is_finite() && y.is_finite() && x.is_finite());
            let d = DMat3::from_quat(recompose(q)) - DMat3::from_quat(q);
            let e = d
                .x_axis
                .abs()
                .max(d.y_axis.abs())
                .max(d.z_axis.abs())
                .max_element();
            worst = worst.max(e);
        }
        assert!(worst < 1e-12, "{worst}");
    }

    #[test]
    fn slerp_takes_the_short_way_and_hits_its_ends() {
        let a = DQuat::from_rotation_z(0.1);
        let b = -DQuat::from_rotation_z(0.5);
        let mid = slerp(a, b, 0.5);
        assert!(mid.dot(DQuat::from_rotation_z(0.3)).abs() > 1.0 - 1e-15);
        assert!(slerp(a, b, 1.0).dot(b).abs() > 1.0 - 1e-15);
        let same = slerp(a, a, 0.3);
        assert!(same.dot(a) > 1.0 - 1e-15);
    }

    #[test]
    fn tracks_hold_outside_their_keys_and_step() {
        let t = Track {
            times: vec![1.0, 2.0],
            values: vec![0.0, 10.0],
            width: 1,
            interpolation: Interpolation::Step,
            rotation: false,
        };
        assert_eq!(t.at(0.0), vec![0.0]);
        assert_eq!(t.at(1.99), vec![0.0]);
        assert_eq!(t.at(2.0), vec![10.0]);
        assert_eq!(t.at(5.0), vec![10.0]);
        let lin = Track {
            interpolation: Interpolation::Linear,
            ..t.clone()
        };
        assert_eq!(lin.at(1.25), vec![2.5]);
        // A cubic with zero tangents eases from 0 to 10: 5 at the middle.
        let cubic = Track {
            values: vec![0.0, 0.0, 0.0, 0.0, 10.0, 0.0],
            interpolation: Interpolation::CubicSpline,
            ..t
        };
        assert_eq!(cubic.at(1.5), vec![5.0]);
        assert!(!cubic.is_constant(0.0));
    }
}
