//! Control design for the half car, without any FMI in it: the methods of section 3 of the paper
//! ("Design and Comparative Analysis of Multiple MIMO Controllers for a Half-Car Suspension
//! System"), as defined exactly in `docs/DESIGNS.md`.
//!
//! Conventions (DESIGNS.md, "Common conventions"): plant x' = A x + B u + E d, y = C x, D = 0,
//! y = [x_b, phi], u = [u1, u2]; error e = r - y; every controller is negative feedback.
//!
//! Every controller is a [`Controller`]: an LTI [`StateSpace`] from its measured signals z and the
//! references r, stacked as [z; r], to u, together with the matrix that takes the plant state to z
//! (C for the output-feedback designs, the identity for the state-feedback one). The FMUs step
//! exactly this system; the analysis closes exactly this system around the plant. Every fallible
//! function returns a [`DesignError`].
//!
//! - [`markov`]: Markov parameters, G(0), relative degree, B* and B-bar (eq. 13).
//! - [`transfer`]: frequency responses, SISO margins, transfer-function coefficients.
//! - [`interconnect`]: series, parallel, feedback, append, the lower LFT, the closed loop.
//! - [`linalg`]: balancing, eigenvalues, the matrix sign function, the Lyapunov equation.
//! - [`centralized_pi`] (section 3.1.1), [`inverse_decoupling`] (3.2.1), [`state_feedback`]
//!   (3.2.2), [`pid`] (3.2.3), [`sequential`] (3.3).
//! - [`hinf`] (sections 3.1.2, 3.2.4): Riccati, H-infinity norm, central controller, gamma
//!   bisection, model reduction, the centralized and decentralized H-infinity designs.
//! - Baselines on the same plant: [`lqr`] (section 8) and [`skyhook`] (9), both a
//!   [`static_feedback`] with a reference feedforward; [`ukf_stc`] (10), the [`super_twisting`]
//!   algorithm on the states of an unscented Kalman filter ([`ukf`]).
//! - [`analysis`]: closed-loop poles, slowest pole, the pole nearest the wheel-hop frequency,
//!   margins per loop, and the sampled-data loop of a co-simulation at step h (`sampled_poles`).
//! - [`bump`]: the exact response of a (closed-loop) system to the road bump of eq. (1).

pub mod analysis;
pub mod bump;
pub mod centralized_pi;
mod error;
pub mod hinf;
pub mod interconnect;
pub mod inverse_decoupling;
pub mod linalg;
pub mod lqr;
pub mod markov;
pub mod pid;
pub mod ride;
pub mod sequential;
pub mod skyhook;
pub mod state_feedback;
pub mod static_feedback;
pub mod super_twisting;
pub mod transfer;
pub mod ukf;
pub mod ukf_stc;

pub use error::DesignError;

use crate::lti::StateSpace;
use nalgebra::DMatrix;

/// A count or index as a float: exact below 2^53, far above any dimension or grid size here.
#[allow(clippy::cast_precision_loss)]
pub(crate) fn count_f64(n: usize) -> f64 {
    n as f64
}

/// ceil(x) as a count, saturating: 0 for a negative or NaN x.
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
pub(crate) fn ceil_count(x: f64) -> usize {
    x.ceil() as usize
}

/// A designed controller: u = K(s) [z; r], z = `measurement` x.
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    /// Inputs [z; r] (z first, then the two references), outputs u = [u1, u2].
    pub system: StateSpace,
    /// z = measurement x (rows: measured signals, columns: plant states).
    pub measurement: DMatrix<f64>,
}

impl Controller {
    /// Number of controller states.
    #[must_use]
    pub fn order(&self) -> usize {
        self.system.states()
    }

    /// Number of measured signals z.
    #[must_use]
    pub fn measured(&self) -> usize {
        self.measurement.nrows()
    }

    /// An output-feedback controller acting on the error: u = K(s) e, e = r - y, with K given from
    /// e to u. Its inputs become [y; r]: B_z = -B_K, B_r = B_K (and the same for D).
    #[must_use]
    pub fn from_error_feedback(k: StateSpace, c: &DMatrix<f64>) -> Controller {
        let ny = k.inputs();
        let n = k.states();
        let nu = k.outputs();
        let (a, kb, kc, kd) = k.into_parts();
        let mut b = DMatrix::zeros(n, 2 * ny);
        b.columns_mut(0, ny).copy_from(&(-&kb));
        b.columns_mut(ny, ny).copy_from(&kb);
        let mut d = DMatrix::zeros(nu, 2 * ny);
        d.columns_mut(0, ny).copy_from(&(-&kd));
        d.columns_mut(ny, ny).copy_from(&kd);
        Controller { system: StateSpace::new_unchecked(a, b, kc, d), measurement: c.clone() }
    }
}
