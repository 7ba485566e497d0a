//! The magnitude of each state of a linear system driven by the road bump of eq. (1), per segment
//! of the road between two time events (a wheel getting on or off the bump): the nominal values of
//! the continuous states (FMI 2.0 section 2.2.7 `nominal`, section 3.2.2
//! fmi2GetNominalsOfContinuousStates), which importers turn into absolute tolerances
//! (atol_i = rtol nominal_i).
//!
//! ```text
//! x' = A x + E d(t),  x = 0 until the first wheel meets the bump,
//! d_w(t) = H/2 (1 - cos(omega (t - t_w)))  while wheel w is on the bump, else 0
//! ```
//! Over a segment in which each wheel stays on or off the bump, the exosystem
//! w = [1, cos_f, sin_f, cos_r, sin_r] (w' = S w, d = G w) makes the sampled propagation exact
//! (`crate::design::bump`).

use super::road::RoadBump;
use crate::design::bump::BumpPropagator;
use nalgebra::DMatrix;

/// Samples of the response per segment.
const SAMPLES: usize = 256;

/// A state whose peak is below this fraction of the largest peak of the plant's states is one the
/// bump does not reach (its response is rounding): it keeps FMI's default nominal 1.
const UNREACHED: f64 = 1e-9;

/// The road's segments and the peak |x_i| of the response from rest in each.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentPeaks {
    /// Start of every segment but the first (the distinct breakpoints of the bump, sorted); the
    /// first segment is the time before any wheel reaches the bump.
    pub starts: Vec<f64>,
    /// `peaks[s][i]`: peak |x_i| over segment s (segment 0: the system at rest, all 0).
    pub peaks: Vec<Vec<f64>>,
}

impl SegmentPeaks {
    /// The segment `time` lies in (a segment includes its start).
    pub fn segment(&self, time: f64) -> usize {
        self.starts.partition_point(|start| *start <= time)
    }

    /// The largest peak of the first `states` states in any segment.
    pub fn largest(&self, states: usize) -> f64 {
        self.peaks.iter().flat_map(|p| p.iter().take(states)).fold(0.0, |m, p| m.max(*p))
    }

    /// The peak of state `i` over all segments.
    pub fn overall(&self, i: usize) -> f64 {
        self.peaks.iter().map(|p| p.get(i).copied().unwrap_or(0.0)).fold(0.0, f64::max)
    }
}

/// The nominal of a state from its peak: the peak, capped at FMI's default 1 (so that a nominal
/// only ever tightens an importer's tolerance: a state larger than 1 is left to the relative
/// tolerance), and 1 for a state the bump does not reach (below [`UNREACHED`] of `plant_scale`,
/// the largest peak of the plant's states, whose units are physical) or a non-finite one.
pub fn nominal_from_peak(peak: f64, plant_scale: f64) -> f64 {
    if peak.is_finite() && peak > 0.0 && peak >= UNREACHED * plant_scale {
        peak.min(1.0)
    } else {
        1.0
    }
}

/// The peaks of the response of x' = A x + E d to the bump, per segment; the last segment is
/// followed for `tail` seconds after the last breakpoint. The response is
/// [`crate::design::bump::BumpPropagator`]'s, [`SAMPLES`] steps per segment.
///
/// # Errors
/// A and E that do not fit (A n x n, E n x 2).
pub fn bump_response_peaks(
    a: &DMatrix<f64>,
    e: &DMatrix<f64>,
    bump: &RoadBump,
    tail: f64,
) -> Result<SegmentPeaks, String> {
    let mut starts: Vec<f64> = bump.breakpoints().to_vec();
    starts.sort_by(f64::total_cmp);
    starts.dedup();
    let mut propagator = BumpPropagator::new(a, e, bump).map_err(|e| e.to_string())?;
    let mut peaks = vec![vec![0.0; a.nrows()]];
    // at rest until the first breakpoint
    if let Some(first) = starts.first() {
        propagator.advance(*first, *first);
    }
    for (k, from) in starts.iter().enumerate() {
        let to = starts.get(k + 1).copied().unwrap_or(from + tail);
        let tau = (to - from) / SAMPLES as f64;
        let mut peak: Vec<f64> = propagator.state().map(f64::abs).collect();
        for step in 1..=SAMPLES {
            propagator.advance(from + step as f64 * tau, tau);
            for (p, v) in peak.iter_mut().zip(propagator.state()) {
                *p = p.max(v.abs());
            }
        }
        peaks.push(peak);
    }
    Ok(SegmentPeaks { starts, peaks })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_first_order_lag_peaks_at_its_static_response_to_a_long_bump() {
        // x' = -k x + k d: a lag of 1 ms under a 1 s bump follows it, peak H at mid-bump.
        let k = 1000.0;
        let a = DMatrix::from_element(1, 1, -k);
        let e = DMatrix::from_row_slice(1, 2, &[k, 0.0]);
        let bump = RoadBump::new(0.2, 10.0, 10.0, 1.0, 1.0, true);
        let peaks = bump_response_peaks(&a, &e, &bump, 1.0).unwrap();
        assert_eq!(peaks.starts, vec![1.0, 1.1, 2.0, 2.1]);
        assert_eq!(peaks.peaks[0], vec![0.0]);
        // the front wheel is on from 1 to 2 s: the lag follows H/2 (1 - cos) to within k^-1 omega
        assert!((peaks.peaks[1][0] - 0.2 * 0.5 * (1.0 - (2.0 * std::f64::consts::PI * 0.1).cos())).abs() < 1e-3);
        assert!((peaks.overall(0) - 0.2).abs() < 2e-3, "{}", peaks.overall(0));
        assert_eq!(peaks.segment(0.5), 0);
        assert_eq!(peaks.segment(1.0), 1);
        assert_eq!(peaks.segment(5.0), 4);
    }

    #[test]
    fn an_unreached_state_keeps_the_default_nominal() {
        assert_eq!(nominal_from_peak(1e-7, 1e-2), 1e-7);
        assert_eq!(nominal_from_peak(4.8e13, 1e-2), 1.0);
        assert_eq!(nominal_from_peak(1e-20, 1e-2), 1.0);
        assert_eq!(nominal_from_peak(0.0, 0.0), 1.0);
        assert_eq!(nominal_from_peak(f64::NAN, 1.0), 1.0);
    }
}
