//! Ride comfort, road holding and suspension working space of the half car, and the road
//! profiles that excite it; library code without any FMI in it.
//!
//! - [`road`]: road profiles h(x) with their exact slopes dh/dx as functions of the distance x:
//!   the paper's cosine bump (eq. 1) and a pothole, a sine and a swept sine in space, a measured
//!   (distance, height) table; [`iso8608`]: ISO 8608 random roads of class A to H, reproducible
//!   bit for bit from a seed.
//! - [`weighting`]: the ISO 2631-1 frequency weighting Wk and the weighted RMS acceleration;
//!   [`comfort`]: the comfort reactions of ISO 2631-1 Annex C to a weighted RMS.
//! - [`metrics`]: the seat acceleration a_b - l phi'', the dynamic tyre load over the static load
//!   (road holding), the suspension working space, from simulated traces.
//! - [`response`]: frequency responses from the road to the ride quantities of the linear model,
//!   open loop or closed with a [`crate::design::Controller`], the rear road input a wheelbase
//!   later, H(jw) = H_front(jw) + H_rear(jw) e^(-jw tau), tau = (b1 + b2) / v.
//!
//! Sign conventions of the plant (`crate::halfcar::parameters`): heights up positive, phi
//! positive nose down, the front suspension attachment at x_b - b1 phi and the rear one at
//! x_b + b2 phi; a point l ahead of the centre of mass moves by x_b - l phi.

pub mod comfort;
pub mod iso8608;
pub mod iso8608_band;
pub mod metrics;
pub mod response;
pub mod road;
pub mod weighting;

use crate::lti::StateSpace;
use nalgebra::DMatrix;
use weighting::Section;

/// The four matrices of a state-space system, (A, B, C, D): the one place this module reads
/// them.
pub(crate) fn state_space_parts(system: &StateSpace) -> (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>) {
    (system.a(), system.b(), system.c(), system.d())
}

/// x' = A x + B u, y = C x + D u from its matrices (shapes consistent by construction): the one
/// place this module builds one.
pub(crate) fn state_space(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> StateSpace {
    StateSpace::new_unchecked(a, b, c, d)
}

/// A cascade of second-order sections (b2 s^2 + b1 s + b0) / (s^2 + (w/q) s + w^2), the first
/// section's output driving the second, and so on. Each section has the states z = [w x1, x1']
/// of its controllable canonical form (x1'' = -w^2 x1 - (w/q) x1' + u), which keeps the entries
/// of A of the order of w:
///
/// ```text
/// z1' = w z2,   z2' = -w z1 - (w/q) z2 + u,   y = (b0 - b2 w^2)/w z1 + (b1 - b2 w/q) z2 + b2 u
/// ```
pub(crate) fn realize(sections: &[Section]) -> StateSpace {
    let mut a = DMatrix::zeros(0, 0);
    let mut b = DMatrix::zeros(0, 1);
    let mut c = DMatrix::zeros(1, 0);
    let mut d = DMatrix::from_element(1, 1, 1.0);
    for s in sections {
        let n = a.nrows();
        let (w, q, [b0, b1, b2]) = (s.w, s.q, s.b);
        let a_s = DMatrix::from_row_slice(2, 2, &[0.0, w, -w, -w / q]);
        let b_s = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let c_s = DMatrix::from_row_slice(1, 2, &[(b0 - b2 * w * w) / w, b1 - b2 * w / q]);
        let mut a_new = DMatrix::zeros(n + 2, n + 2);
        a_new.view_mut((0, 0), (n, n)).copy_from(&a);
        a_new.view_mut((n, 0), (2, n)).copy_from(&(&b_s * &c));
        a_new.view_mut((n, n), (2, 2)).copy_from(&a_s);
        let mut b_new = DMatrix::zeros(n + 2, 1);
        b_new.view_mut((0, 0), (n, 1)).copy_from(&b);
        b_new.view_mut((n, 0), (2, 1)).copy_from(&(&b_s * &d));
        let mut c_new = DMatrix::zeros(1, n + 2);
        c_new.view_mut((0, 0), (1, n)).copy_from(&(&c * b2));
        c_new.view_mut((0, n), (1, 2)).copy_from(&c_s);
        d *= b2;
        (a, b, c) = (a_new, b_new, c_new);
    }
    state_space(a, b, c, d)
}
