//! The comfort reactions of ISO 2631-1:1997 Annex C.2.3 to a frequency-weighted RMS acceleration
//! a_w (m/s^2) in public transport, as the standard lists them (the ranges overlap):
//!
//! ```text
//! a_w < 0.315            not uncomfortable
//! 0.315 .. 0.63          a little uncomfortable
//! 0.5   .. 1             fairly uncomfortable
//! 0.8   .. 1.6           uncomfortable
//! 1.25  .. 2.5           very uncomfortable
//! a_w > 2                extremely uncomfortable
//! ```

/// One reaction of ISO 2631-1 Annex C.2.3: its name and the range of a_w (m/s^2) it covers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComfortBand {
    pub name: &'static str,
    pub low: f64,
    pub high: f64,
}

/// The six reactions of ISO 2631-1:1997 Annex C.2.3, in increasing a_w.
pub const BANDS: [ComfortBand; 6] = [
    ComfortBand { name: "not uncomfortable", low: 0.0, high: 0.315 },
    ComfortBand { name: "a little uncomfortable", low: 0.315, high: 0.63 },
    ComfortBand { name: "fairly uncomfortable", low: 0.5, high: 1.0 },
    ComfortBand { name: "uncomfortable", low: 0.8, high: 1.6 },
    ComfortBand { name: "very uncomfortable", low: 1.25, high: 2.5 },
    ComfortBand { name: "extremely uncomfortable", low: 2.0, high: f64::INFINITY },
];

/// The reactions whose range holds `a_w` (one, or two where the standard's ranges overlap), each
/// range closed below and open above; none for a negative or non-finite value.
#[must_use]
pub fn bands(a_w: f64) -> Vec<&'static ComfortBand> {
    if !(a_w.is_finite() && a_w >= 0.0) {
        return Vec::new();
    }
    BANDS.iter().filter(|b| a_w >= b.low && a_w < b.high).collect()
}

/// The reactions of [`bands`] joined by " / ", e.g. "a little / fairly uncomfortable" for
/// 0.55 m/s^2; "-" for no value.
#[must_use]
pub fn describe(a_w: f64) -> String {
    let found = bands(a_w);
    match found.as_slice() {
        [] => "-".into(),
        [one] => one.name.into(),
        [first, rest @ ..] => {
            let mut text = first.name.trim_end_matches(" uncomfortable").to_string();
            for band in rest {
                text.push_str(" / ");
                text.push_str(band.name);
            }
            text
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_overlapping_ranges_of_the_standard_give_two_reactions() {
        assert_eq!(describe(0.2), "not uncomfortable");
        assert_eq!(describe(0.4), "a little uncomfortable");
        assert_eq!(describe(0.55), "a little / fairly uncomfortable");
        assert_eq!(describe(0.9), "fairly / uncomfortable");
        assert_eq!(describe(1.3), "uncomfortable / very uncomfortable");
        assert_eq!(describe(2.2), "very / extremely uncomfortable");
        assert_eq!(describe(3.0), "extremely uncomfortable");
        assert_eq!(describe(f64::NAN), "-");
        // The boundaries: closed below, open above.
        assert_eq!(describe(0.315), "a little uncomfortable");
        assert_eq!(describe(0.63), "fairly uncomfortable");
    }
}
