//! Units of the skill language, their dimensions and exact conversions to base units.
//!
//! Base units: N, N·m, mm, rad, s, mm/s, rad/s. Lengths are in millimetres because scenes and
//! contact tolerances are mm-scale.

use std::fmt;

/// A unit as accepted in program text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unit {
    Newton,
    /// Written `N*m`, `N·m` or `Nm`; formatted as `N*m`.
    NewtonMetre,
    Millimetre,
    Metre,
    Degree,
    Radian,
    Second,
    Millisecond,
    MillimetrePerSecond,
    MetrePerSecond,
    DegreePerSecond,
    RadianPerSecond,
}

/// What a quantity measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dimension {
    Force,
    Torque,
    Length,
    Angle,
    Time,
    Velocity,
    AngularVelocity,
}

impl Unit {
    /// Every unit, canonical ones first.
    pub const ALL: [Unit; 12] = [
        Unit::Newton,
        Unit::NewtonMetre,
        Unit::Millimetre,
        Unit::Metre,
        Unit::Degree,
        Unit::Radian,
        Unit::Second,
        Unit::Millisecond,
        Unit::MillimetrePerSecond,
        Unit::MetrePerSecond,
        Unit::DegreePerSecond,
        Unit::RadianPerSecond,
    ];

    /// Parses a unit token as the grammar accepts it.
    pub fn from_symbol(symbol: &str) -> Option<Unit> {
        Some(match symbol {
            "N" => Unit::Newton,
            "N*m" | "N·m" | "Nm" => Unit::NewtonMetre,
            "mm" => Unit::Millimetre,
            "m" => Unit::Metre,
            "deg" => Unit::Degree,
            "rad" => Unit::Radian,
            "s" => Unit::Second,
            "ms" => Unit::Millisecond,
            "mm/s" => Unit::MillimetrePerSecond,
            "m/s" => Unit::MetrePerSecond,
            "deg/s" => Unit::DegreePerSecond,
            "rad/s" => Unit::RadianPerSecond,
            _ => return None,
        })
    }

    /// The canonical spelling (what the formatter writes).
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::Newton => "N",
            Unit::NewtonMetre => "N*m",
            Unit::Millimetre => "mm",
            Unit::Metre => "m",
            Unit::Degree => "deg",
            Unit::Radian => "rad",
            Unit::Second => "s",
            Unit::Millisecond => "ms",
            Unit::MillimetrePerSecond => "mm/s",
            Unit::MetrePerSecond => "m/s",
            Unit::DegreePerSecond => "deg/s",
            Unit::RadianPerSecond => "rad/s",
        }
    }

    pub fn dimension(self) -> Dimension {
        match self {
            Unit::Newton => Dimension::Force,
            Unit::NewtonMetre => Dimension::Torque,
            Unit::Millimetre | Unit::Metre => Dimension::Length,
            Unit::Degree | Unit::Radian => Dimension::Angle,
            Unit::Second | Unit::Millisecond => Dimension::Time,
            Unit::MillimetrePerSecond | Unit::MetrePerSecond => Dimension::Velocity,
            Unit::DegreePerSecond | Unit::RadianPerSecond => Dimension::AngularVelocity,
        }
    }

    /// Converts a value in this unit to the dimension's base unit.
    pub fn to_base(self, value: f64) -> f64 {
        match self {
            Unit::Newton
            | Unit::NewtonMetre
            | Unit::Millimetre
            | Unit::Radian
            | Unit::Second
            | Unit::MillimetrePerSecond
            | Unit::RadianPerSecond => value,
            Unit::Metre | Unit::MetrePerSecond => value * 1000.0,
            Unit::Millisecond => value / 1000.0,
            Unit::Degree | Unit::DegreePerSecond => value.to_radians(),
        }
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

impl Dimension {
    /// The noun for messages ("a force").
    pub fn noun(self) -> &'static str {
        match self {
            Dimension::Force => "a force",
            Dimension::Torque => "a torque",
            Dimension::Length => "a length",
            Dimension::Angle => "an angle",
            Dimension::Time => "a time",
            Dimension::Velocity => "a velocity",
            Dimension::AngularVelocity => "an angular velocity",
        }
    }

    /// The accepted units, for help lines.
    pub fn units(self) -> &'static str {
        match self {
            Dimension::Force => "N",
            Dimension::Torque => "N*m",
            Dimension::Length => "mm or m",
            Dimension::Angle => "deg or rad",
            Dimension::Time => "s or ms",
            Dimension::Velocity => "mm/s or m/s",
            Dimension::AngularVelocity => "deg/s or rad/s",
        }
    }

    /// An example quantity, for help lines.
    pub fn example(self) -> &'static str {
        match self {
            Dimension::Force => "5 N",
            Dimension::Torque => "0.5 N*m",
            Dimension::Length => "10 mm",
            Dimension::Angle => "10 deg",
            Dimension::Time => "2 s",
            Dimension::Velocity => "10 mm/s",
            Dimension::AngularVelocity => "5 deg/s",
        }
    }

    /// The base unit's symbol.
    pub fn base_symbol(self) -> &'static str {
        match self {
            Dimension::Force => "N",
            Dimension::Torque => "N*m",
            Dimension::Length => "mm",
            Dimension::Angle => "rad",
            Dimension::Time => "s",
            Dimension::Velocity => "mm/s",
            Dimension::AngularVelocity => "rad/s",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_spelling_round_trips_through_its_symbol() {
        for symbol in [
            "N", "N*m", "N·m", "Nm", "mm", "m", "deg", "rad", "s", "ms", "mm/s", "m/s", "deg/s",
            "rad/s",
        ] {
            let unit = Unit::from_symbol(symbol).unwrap();
            assert_eq!(Unit::from_symbol(unit.symbol()), Some(unit));
        }
        assert_eq!(Unit::from_symbol("kg"), None);
    }

    #[test]
    fn conversions_to_base_units() {
        assert_eq!(Unit::Metre.to_base(0.25), 250.0);
        assert_eq!(Unit::MetrePerSecond.to_base(0.01), 10.0);
        assert_eq!(Unit::Millisecond.to_base(250.0), 0.25);
        assert!((Unit::Degree.to_base(180.0) - std::f64::consts::PI).abs() < 1e-15);
        assert_eq!(Unit::Newton.dimension(), Dimension::Force);
        assert_eq!(Unit::NewtonMetre.dimension(), Dimension::Torque);
    }
}
