//! The SI units the FMUs use, with their base-unit exponents (FMI 2.0 section 2.2.2,
//! `<BaseUnit kg= m= s= A= K= mol= cd= rad=>`). A unit not listed here is a build error.

/// (unit name, [(base unit, exponent)]).
pub const UNITS: &[(&str, &[(&str, i32)])] = &[
    ("1", &[]),
    ("m", &[("m", 1)]),
    ("1/m", &[("m", -1)]),
    ("kg", &[("kg", 1)]),
    ("s", &[("s", 1)]),
    ("1/s", &[("s", -1)]),
    ("rad", &[("rad", 1)]),
    ("rad/s", &[("s", -1), ("rad", 1)]),
    ("rad/s2", &[("s", -2), ("rad", 1)]),
    ("rad/s3", &[("s", -3), ("rad", 1)]),
    ("m/s", &[("m", 1), ("s", -1)]),
    ("m/s2", &[("m", 1), ("s", -2)]),
    ("m/s3", &[("m", 1), ("s", -3)]),
    ("m2/s", &[("m", 2), ("s", -1)]),
    ("m/rad", &[("m", 1), ("rad", -1)]),
    ("N", &[("kg", 1), ("m", 1), ("s", -2)]),
    ("N.s", &[("kg", 1), ("m", 1), ("s", -1)]),
    ("N/s", &[("kg", 1), ("m", 1), ("s", -3)]),
    ("N/m", &[("kg", 1), ("s", -2)]),
    ("N.s/m", &[("kg", 1), ("s", -1)]),
    ("N/(m.s)", &[("kg", 1), ("s", -3)]),
    ("N/rad", &[("kg", 1), ("m", 1), ("s", -2), ("rad", -1)]),
    ("N.s/rad", &[("kg", 1), ("m", 1), ("s", -1), ("rad", -1)]),
    ("N/(rad.s)", &[("kg", 1), ("m", 1), ("s", -3), ("rad", -1)]),
    ("kg.m2", &[("kg", 1), ("m", 2)]),
    ("W", &[("kg", 1), ("m", 2), ("s", -3)]),
];

/// The base-unit exponents of `unit`, if it is one of ours.
#[must_use]
pub fn base_units(unit: &str) -> Option<&'static [(&'static str, i32)]> {
    UNITS.iter().find(|(name, _)| *name == unit).map(|(_, exponents)| *exponents)
}

/// The unit of the time derivative of a quantity in `unit` (`der(x)` of a state).
#[must_use]
pub fn derivative_unit(unit: &str) -> Option<&'static str> {
    Some(match unit {
        "m" => "m/s",
        "m/s" => "m/s2",
        "rad" => "rad/s",
        "rad/s" => "rad/s2",
        "N" => "N/s",
        "" => "",
        _ => return None,
    })
}
