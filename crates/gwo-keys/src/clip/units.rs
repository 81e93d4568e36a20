//! The clip's unit of length, so that errors can be told in centimetres.
//!
//! BVH files carry no unit: one unit is a metre in some exports, a
//! centimetre in most, an inch in others, and 1/0.45 inch (about 5.6 cm) in
//! the CMU conversions, the CMU ASF unit. `--units auto` guesses it from the
//! skeleton: the rest pose (every OFFSET, no rotation) of a person spans
//! about their height along its longest axis (up, or across the arms of a
//! T-pose), and the unit chosen is the one that makes that span nearest
//! 1.7 m. The guess is certain when exactly one unit puts the span within
//! 1.2 to 2.2 m, a plausible adult; otherwise the report says so.

use glam::DVec3;

use crate::clip::skeleton::Skeleton;
use crate::error::{Error, Result};

/// A unit of length a BVH file may be in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// 1 m.
    Metre,
    /// 1 cm.
    Centimetre,
    /// 1 mm.
    Millimetre,
    /// 1 inch (2.54 cm).
    Inch,
    /// The CMU ASF unit, 1/0.45 inch (about 5.64 cm).
    Cmu,
}

impl Unit {
    /// Every unit, in the order `--help` lists them.
    pub const ALL: [Unit; 5] = [
        Unit::Metre,
        Unit::Centimetre,
        Unit::Millimetre,
        Unit::Inch,
        Unit::Cmu,
    ];

    /// The name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Unit::Metre => "m",
            Unit::Centimetre => "cm",
            Unit::Millimetre => "mm",
            Unit::Inch => "in",
            Unit::Cmu => "cmu",
        }
    }

    /// Metres in one of this unit.
    pub fn metres(self) -> f64 {
        match self {
            Unit::Metre => 1.0,
            Unit::Centimetre => 0.01,
            Unit::Millimetre => 0.001,
            Unit::Inch => 0.0254,
            Unit::Cmu => 0.0254 / 0.45,
        }
    }
}

/// `--units`: a unit, or the guess from the skeleton.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UnitChoice {
    /// Guess from the skeleton's standing height.
    #[default]
    Auto,
    /// This unit.
    Fixed(Unit),
}

impl UnitChoice {
    /// Parses `auto` or a unit's name.
    pub fn parse(text: &str) -> Result<Self> {
        if text == "auto" {
            return Ok(UnitChoice::Auto);
        }
        Unit::ALL
            .iter()
            .find(|u| u.name() == text)
            .map(|&u| UnitChoice::Fixed(u))
            .ok_or_else(|| {
                Error::Config(format!(
                    "--units must be auto, m, cm, mm, in or cmu, got '{text}'"
                ))
            })
    }
}

/// The smallest and largest standing height (m) taken for a person.
const PLAUSIBLE: (f64, f64) = (1.2, 2.2);
/// The height the guess aims for (m).
const TYPICAL_HEIGHT: f64 = 1.7;

/// The unit of a clip, as resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Units {
    /// The unit.
    pub unit: Unit,
    /// Whether it was guessed (`--units auto`).
    pub guessed: bool,
    /// The skeleton's rest-pose span, file units (the standing height).
    pub height: f64,
    /// Why the guess is uncertain, when it is.
    pub doubt: Option<String>,
}

impl Units {
    /// Resolves `choice` for `skeleton`, whose file may declare its unit
    /// (`declared`, [`crate::clip::Clip::unit`]): `auto` takes a declared
    /// unit as it is, and guesses only when there is none.
    pub fn resolve(choice: UnitChoice, skeleton: &Skeleton, declared: Option<Unit>) -> Units {
        let height = standing_height(skeleton);
        match (choice, declared) {
            (UnitChoice::Auto, Some(unit)) => Units {
                unit,
                guessed: false,
                height,
                doubt: None,
            },
            (UnitChoice::Fixed(unit), _) => Units {
                unit,
                guessed: false,
                height,
                doubt: None,
            },
            (UnitChoice::Auto, None) => {
                let fit = |u: &Unit| (height * u.metres() / TYPICAL_HEIGHT).ln().abs();
                let unit = *Unit::ALL
                    .iter()
                    .min_by(|a, b| fit(a).total_cmp(&fit(b)))
                    .expect("units are listed");
                let plausible: Vec<&str> = Unit::ALL
                    .iter()
                    .filter(|u| {
                        let h = height * u.metres();
                        (PLAUSIBLE.0..=PLAUSIBLE.1).contains(&h)
                    })
                    .map(|u| u.name())
                    .collect();
                let doubt = match plausible.len() {
                    1 => None,
                    0 => Some(format!(
                        "units: no unit makes the skeleton's standing height of {height:.4} file units \
                         a person's (1.2 to 2.2 m); assumed {} ({:.2} m); --units sets it",
                        unit.name(),
                        height * unit.metres()
                    )),
                    _ => Some(format!(
                        "units: the skeleton's standing height of {height:.4} file units is a person's \
                         in {}; assumed {} ({:.2} m); --units sets it",
                        plausible.join(" or "),
                        unit.name(),
                        height * unit.metres()
                    )),
                };
                Units {
                    unit,
                    guessed: true,
                    height,
                    doubt,
                }
            }
        }
    }

    /// Metres in one file unit.
    pub fn metres_per_unit(&self) -> f64 {
        self.unit.metres()
    }

    /// A length in file units, in centimetres.
    pub fn cm(&self, file_units: f64) -> f64 {
        file_units * self.metres_per_unit() * 100.0
    }

    /// The standing height in metres.
    pub fn height_m(&self) -> f64 {
        self.height * self.metres_per_unit()
    }
}

/// The span of the skeleton's rest pose along its longest axis, file units.
pub fn standing_height(skeleton: &Skeleton) -> f64 {
    let mut world: Vec<DVec3> = Vec::with_capacity(skeleton.joints.len());
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for joint in &skeleton.joints {
        let at = match joint.parent {
            None => DVec3::ZERO,
            Some(p) => world[p] + DVec3::from_array(joint.offset),
        };
        world.push(at);
        lo = lo.min(at);
        hi = hi.max(at);
        if let Some(e) = joint.end_site {
            let end = at + DVec3::from_array(e);
            lo = lo.min(end);
            hi = hi.max(end);
        }
    }
    if world.is_empty() {
        return 0.0;
    }
    (hi - lo).max_element()
}

/// A length given on the command line: `1cm`, `5mm`, `0.02m`, `2in`,
/// `0.5%` (of the standing height), or a plain number in file units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Length {
    /// File units.
    File(f64),
    /// Metres.
    Metres(f64),
    /// A share of the standing height, in percent.
    Percent(f64),
}

impl Length {
    /// Parses `text` for `flag` (named in the error).
    pub fn parse(text: &str, flag: &str) -> Result<Length> {
        let t = text.trim();
        let bad = || {
            Error::Config(format!(
                "{flag} must be a length such as 1cm, 5mm, 0.02m, 1in or 0.5% (of the standing \
                 height), or a plain number in file units, got '{text}'"
            ))
        };
        let (number, suffix) = match t.find(|c: char| c.is_ascii_alphabetic() || c == '%') {
            Some(at) => (&t[..at], &t[at..]),
            None => (t, ""),
        };
        let v: f64 = number.trim().parse().map_err(|_| bad())?;
        if !(v >= 0.0 && v.is_finite()) {
            return Err(Error::Config(format!(
                "{flag} must be a finite length of at least 0, got '{text}'"
            )));
        }
        Ok(match suffix {
            "" => Length::File(v),
            "%" => Length::Percent(v),
            "m" => Length::Metres(v),
            "cm" => Length::Metres(v / 100.0),
            "mm" => Length::Metres(v / 1000.0),
            "in" => Length::Metres(v * 0.0254),
            _ => return Err(bad()),
        })
    }

    /// This length in file units.
    pub fn in_file_units(self, units: &Units) -> f64 {
        match self {
            Length::File(v) => v,
            Length::Metres(m) => m / units.metres_per_unit(),
            Length::Percent(p) => p / 100.0 * units.height,
        }
    }

    /// Whether the length is physical (needs a known unit), not a plain number.
    pub fn is_physical(self) -> bool {
        !matches!(self, Length::File(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::skeleton::Joint;

    fn standing(height: f64) -> Skeleton {
        let joint = |name: &str, parent, offset: [f64; 3], end| Joint {
            name: name.into(),
            parent,
            offset,
            channels: Vec::new(),
            first_column: 0,
            end_site: end,
            line: 0,
        };
        Skeleton {
            joints: vec![
                joint("Hips", None, [0.0; 3], None),
                joint(
                    "Leg",
                    Some(0),
                    [0.0, -0.5 * height, 0.0],
                    Some([0.0, -0.05 * height, 0.0]),
                ),
                joint(
                    "Head",
                    Some(0),
                    [0.0, 0.4 * height, 0.0],
                    Some([0.0, 0.05 * height, 0.0]),
                ),
            ],
        }
    }

    #[test]
    fn the_guess_makes_a_person_of_the_skeleton() {
        for (height, unit) in [
            (1.75, Unit::Metre),
            (172.0, Unit::Centimetre),
            (1650.0, Unit::Millimetre),
            (68.0, Unit::Inch),
            (30.5, Unit::Cmu),
        ] {
            let u = Units::resolve(UnitChoice::Auto, &standing(height), None);
            assert_eq!(u.unit, unit, "{height}");
            assert!((u.height - height).abs() < 1e-9);
            assert_eq!(u.doubt, None, "{height}");
        }
        // A doll of 20 cm, in cm: no unit makes it a person; the guess says so.
        let doll = Units::resolve(UnitChoice::Auto, &standing(20.0), None);
        assert!(doll.doubt.is_some());
        let fixed = Units::resolve(UnitChoice::Fixed(Unit::Centimetre), &standing(20.0), None);
        assert_eq!(
            (fixed.unit, fixed.guessed, fixed.doubt),
            (Unit::Centimetre, false, None)
        );
        // A declared unit is taken by auto with no guess; a fixed one still wins.
        let declared = Units::resolve(UnitChoice::Auto, &standing(20.0), Some(Unit::Metre));
        assert_eq!(
            (declared.unit, declared.guessed, declared.doubt),
            (Unit::Metre, false, None)
        );
        let fixed = Units::resolve(
            UnitChoice::Fixed(Unit::Inch),
            &standing(20.0),
            Some(Unit::Metre),
        );
        assert_eq!(fixed.unit, Unit::Inch);
    }

    #[test]
    fn lengths_parse_and_convert() {
        let u = Units::resolve(UnitChoice::Fixed(Unit::Cmu), &standing(30.0), None);
        let l = |t: &str| Length::parse(t, "--tolerance").unwrap().in_file_units(&u);
        assert!((l("1cm") - 0.01 / (0.0254 / 0.45)).abs() < 1e-12);
        assert!((l("5mm") * 2.0 - l("1cm")).abs() < 1e-12);
        assert!((l("0.02m") - l("2cm")).abs() < 1e-12);
        assert!((l("0.5%") - 0.15).abs() < 1e-12);
        assert_eq!(l("3"), 3.0);
        assert_eq!(l(" 2 cm "), l("2cm"));
        assert!(Length::parse("2ft", "--tolerance").is_err());
        assert_eq!(
            Length::parse("-1cm", "--tolerance")
                .unwrap_err()
                .to_string(),
            "--tolerance must be a finite length of at least 0, got '-1cm'"
        );
    }
}
