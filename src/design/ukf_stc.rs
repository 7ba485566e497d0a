//! The UKF-STC baseline (DESIGNS.md section 10): super-twisting sliding-mode control of the two
//! decoupled channels x_b and phi, on the states an unscented Kalman filter estimates from the
//! measured x_b, phi and suspension deflections s_f, s_r; a sampled-data controller, period T.
//!
//! Channels (eq. 13, DESIGNS.md section 3): y'' = B-bar x + B* u with B* = C A B, B-bar = C A^2
//! (C A E = 0: the road does not enter y'' directly). Per channel i, e = y - r (r constant):
//!
//! ```text
//! s_i = e_i' + lambda_i e_i                                         sliding surface
//! u   = (B*)^-1 (-B-bar x^ - Lambda C A x^ + v),  v_i = STA(s_i)       equivalent control + super-twisting
//! ```
//!
//! with x^ the filter's estimate after the sample's measurement update: s' = v + rho, rho the
//! estimation error's B-bar (x - x^) + Lambda C A (x - x^), and `super_twisting` gains k1, k2 for
//! a bound L on |rho'| per channel.
//!
//! The filter's model: the plant with the road heights d1, d2 as two more states driven by white
//! road rates of intensity q (ISO 8608's integrated-white-noise road: q = 2 pi^2 Gd(n0) n0^2 v),
//! discretized exactly at T (zero-order hold of u):
//!
//! ```text
//! xi = [x; d],  xi' = F xi + G u + w,  F = [A E; 0 0],  G = [B; 0],  E[w w'] = diag(0, q I) delta
//! xi_(k+1) = Phi xi_k + Gamma u_k,  [Phi Gamma] = expm([F G; 0 0] T),  Q_d = Van Loan (1978)
//! z = [x_b, phi, s_f, s_r] + v,  R = diag(sigma_p^2, sigma_phi^2, sigma_p^2, sigma_p^2)
//! ```
//!
//! Each sample k: measurement update with z_k, u_k from x^_(k|k), the super-twisting integrators
//! to k + 1, and the filter's prediction with u_k.

use super::analysis::{damping_ratio, nearest_pole};
use super::linalg::{eigenvalues, ensure_finite};
use super::markov::decoupling;
use super::super_twisting::{self, Gains};
use super::transfer::C64;
use super::ukf::{SigmaScaling, Ukf};
use super::DesignError;
use crate::halfcar::parameters::state::{PHI, X_B, X_F, X_R};
use crate::halfcar::HalfCarParameters;
use crate::lti::exosystem_transition;
use nalgebra::{DMatrix, SMatrix, SVector};

/// States of the filter: the plant's eight and the two road heights.
pub const STATES: usize = 10;
/// Measured signals: x_b, phi, s_f, s_r.
pub const MEASURED: usize = 4;
/// Sigma points, 2 STATES + 1.
pub const SIGMA_POINTS: usize = 2 * STATES + 1;
/// The filter's initial standard deviation of every state (mixed units): the loop starts at the
/// static equilibrium, which it knows.
pub const INITIAL_STANDARD_DEVIATION: f64 = 1e-4;
/// Sigma-point scaling (Wan and van der Merwe: beta = 2 for Gaussian priors; alpha = 1, kappa = 0
/// keep every weight positive). On this linear model the estimates do not depend on it.
pub const SCALING: SigmaScaling = SigmaScaling { alpha: 1.0, beta: 2.0, kappa: 0.0 };

pub type Filter = Ukf<STATES, MEASURED, SIGMA_POINTS>;

/// The knobs of the design.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UkfStcSpec {
    /// Sample period T, s.
    pub period: f64,
    /// Slopes lambda of the sliding surfaces (x_b, phi), 1/s.
    pub lambda: [f64; 2],
    /// Bounds L on |rho'| (x_b channel m/s^3, phi channel rad/s^3).
    pub perturbation_bound: [f64; 2],
    /// Boundary layers (m/s, rad/s); 0: the super-twisting algorithm itself.
    pub boundary_layer: [f64; 2],
    /// Intensity q of the white road rates, m^2/s.
    pub road_rate_intensity: f64,
    /// Sensor noise standard deviations: displacements (x_b, s_f, s_r), m; pitch, rad.
    pub position_noise: f64,
    pub pitch_noise: f64,
}

/// The design, ready to sample.
#[derive(Clone, Debug)]
pub struct UkfStcDesign {
    pub spec: UkfStcSpec,
    pub gains: [Gains; 2],
    phi: SMatrix<f64, STATES, STATES>,
    gamma: SMatrix<f64, STATES, 2>,
    q: SMatrix<f64, STATES, STATES>,
    r: SMatrix<f64, MEASURED, MEASURED>,
    h: SMatrix<f64, MEASURED, STATES>,
    /// y = C x and y' = C A x on the filter state.
    c: SMatrix<f64, 2, STATES>,
    ca: SMatrix<f64, 2, STATES>,
    b_bar: SMatrix<f64, 2, STATES>,
    b_star_inverse: SMatrix<f64, 2, 2>,
    /// The poles of the ideal sliding motion (see [`UkfStcDesign::sliding_poles`]).
    pub sliding_poles: Vec<C64>,
}

/// What a sample holds between samples: the filter and the super-twisting integrators.
#[derive(Clone, Debug)]
pub struct UkfStcState {
    pub filter: Filter,
    pub integrators: [f64; 2],
}

/// One sample's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub u: [f64; 2],
    pub s: [f64; 2],
}

fn fixed<const R: usize, const C: usize>(m: &DMatrix<f64>) -> Result<SMatrix<f64, R, C>, DesignError> {
    if m.shape() != (R, C) {
        return Err(DesignError::invalid(format!(
            "internal: a {}x{} matrix where {R}x{C} is needed",
            m.nrows(),
            m.ncols()
        )));
    }
    Ok(SMatrix::from_fn(|i, j| m[(i, j)]))
}

impl UkfStcSpec {
    /// # Errors
    /// [`DesignError::InvalidSpecification`] for a knob out of its range.
    pub fn validate(&self) -> Result<(), DesignError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let ok = positive(self.period)
            && self.lambda.iter().all(|l| positive(*l))
            && self.perturbation_bound.iter().all(|l| positive(*l))
            && self.boundary_layer.iter().all(|e| e.is_finite() && *e >= 0.0)
            && positive(self.road_rate_intensity)
            && positive(self.position_noise)
            && positive(self.pitch_noise);
        if ok {
            Ok(())
        } else {
            Err(DesignError::invalid(format!("the UKF-STC knobs must be positive (boundary layers >= 0): {self:?}")))
        }
    }
}

impl UkfStcDesign {
    /// The design of the module docs for the plant of `p`.
    ///
    /// # Errors
    /// As [`UkfStcSpec::validate`], [`decoupling`], [`super_twisting::gains`]; a non-finite
    /// discretization.
    pub fn new(p: &HalfCarParameters, spec: UkfStcSpec) -> Result<UkfStcDesign, DesignError> {
        spec.validate()?;
        let plant = p.matrices();
        let (a, b, e) = (plant.system.a(), plant.system.b(), &plant.e);
        let dec = decoupling(&plant.system)?;
        let n = a.nrows();
        // F = [A E; 0 0], G = [B; 0]
        let mut f = DMatrix::zeros(STATES, STATES);
        f.view_mut((0, 0), (n, n)).copy_from(a);
        f.view_mut((0, n), (n, 2)).copy_from(e);
        let mut g = DMatrix::zeros(STATES, 2);
        g.view_mut((0, 0), (n, 2)).copy_from(b);
        let transition = exosystem_transition(&f, &g, &DMatrix::zeros(2, 2), spec.period);
        ensure_finite("the filter's discretization", &transition)?;
        let phi = fixed::<STATES, STATES>(&transition.columns(0, STATES).into_owned())?;
        let gamma = fixed::<STATES, 2>(&transition.columns(STATES, 2).into_owned())?;
        // Van Loan: expm([-F Qc; 0 F'] T) = [. M12; 0 M22], Q_d = M22' M12
        let mut qc = DMatrix::zeros(STATES, STATES);
        qc[(n, n)] = spec.road_rate_intensity;
        qc[(n + 1, n + 1)] = spec.road_rate_intensity;
        let mut van_loan = DMatrix::zeros(2 * STATES, 2 * STATES);
        van_loan.view_mut((0, 0), (STATES, STATES)).copy_from(&(-&f));
        van_loan.view_mut((0, STATES), (STATES, STATES)).copy_from(&qc);
        van_loan.view_mut((STATES, STATES), (STATES, STATES)).copy_from(&f.transpose());
        let exp = (van_loan * spec.period).exp();
        let m12 = exp.view((0, STATES), (STATES, STATES)).into_owned();
        let m22 = exp.view((STATES, STATES), (STATES, STATES)).into_owned();
        let qd = m22.transpose() * m12;
        let qd = (&qd + qd.transpose()) * 0.5;
        ensure_finite("the filter's process noise", &qd)?;
        // z = [x_b, phi, s_f, s_r]
        let mut h = SMatrix::<f64, MEASURED, STATES>::zeros();
        h[(0, X_B)] = 1.0;
        h[(1, PHI)] = 1.0;
        for (row, wheel, lever) in [(2, X_F, -p.b1), (3, X_R, p.b2)] {
            h[(row, X_B)] = 1.0;
            h[(row, PHI)] = lever;
            h[(row, wheel)] = -1.0;
        }
        let (sp, sphi) = (spec.position_noise, spec.pitch_noise);
        let r = SMatrix::<f64, MEASURED, MEASURED>::from_diagonal(&nalgebra::Vector4::new(
            sp * sp,
            sphi * sphi,
            sp * sp,
            sp * sp,
        ));
        let pad = |m: &DMatrix<f64>| -> Result<SMatrix<f64, 2, STATES>, DesignError> {
            let mut out = SMatrix::<f64, 2, STATES>::zeros();
            if m.shape() != (2, n) {
                return Err(DesignError::invalid("internal: a channel row that does not fit the plant"));
            }
            for i in 0..2 {
                for j in 0..n {
                    out[(i, j)] = m[(i, j)];
                }
            }
            Ok(out)
        };
        let ca = plant.system.c() * a;
        let gains =
            [super_twisting::gains(spec.perturbation_bound[0])?, super_twisting::gains(spec.perturbation_bound[1])?];
        let sliding_poles = sliding_poles(&plant.system, &dec.b_star_inverse, &dec.b_bar, &ca, spec.lambda)?;
        Ok(UkfStcDesign {
            spec,
            gains,
            phi,
            gamma,
            q: fixed::<STATES, STATES>(&qd)?,
            r,
            h,
            c: pad(plant.system.c())?,
            ca: pad(&ca)?,
            b_bar: pad(&dec.b_bar)?,
            b_star_inverse: fixed::<2, 2>(&dec.b_star_inverse)?,
            sliding_poles,
        })
    }

    /// The state at the first sample: the filter at the equilibrium, the integrators at 0.
    ///
    /// # Errors
    /// As [`Ukf::new`].
    pub fn initial_state(&self) -> Result<UkfStcState, DesignError> {
        let p0 = SMatrix::<f64, STATES, STATES>::identity() * (INITIAL_STANDARD_DEVIATION * INITIAL_STANDARD_DEVIATION);
        let filter = Filter::new(SVector::zeros(), p0, self.q, self.r, SCALING)?;
        Ok(UkfStcState { filter, integrators: [0.0; 2] })
    }

    /// One sample with the measurement z = [x_b, phi, s_f, s_r] and the references r = [x_b_ref,
    /// phi_ref]: updates `state` to the next sample and returns u (held until then) and s.
    ///
    /// # Errors
    /// The filter's (covariance lost, not finite) or a non-finite force.
    pub fn sample(&self, state: &mut UkfStcState, z: &[f64; MEASURED], r: &[f64; 2]) -> Result<Sample, String> {
        let h = self.h;
        state.filter.update(&SVector::from(*z), |xi| h * xi)?;
        let x = state.filter.x;
        let (y, rate, drift) = (self.c * x, self.ca * x, self.b_bar * x);
        let mut v = SVector::<f64, 2>::zeros();
        let mut s = [0.0; 2];
        let mut integrators = state.integrators;
        for i in 0..2 {
            let lambda = self.spec.lambda[i];
            s[i] = rate[i] + lambda * (y[i] - r[i]);
            let (v_sta, next) = super_twisting::sample(
                self.gains[i],
                s[i],
                state.integrators[i],
                self.spec.period,
                self.spec.boundary_layer[i],
            );
            v[i] = -drift[i] - lambda * rate[i] + v_sta;
            integrators[i] = next;
        }
        let u = self.b_star_inverse * v;
        if !(u.iter().all(|f| f.is_finite())) {
            return Err("the commanded force is not finite".into());
        }
        // the integrators move on with the force the sample applies, and the filter predicts with it
        state.integrators = integrators;
        let (phi, gamma) = (self.phi, self.gamma);
        state.filter.predict(|xi| phi * xi + gamma * u)?;
        Ok(Sample { u: [u[0], u[1]], s })
    }
}

/// The poles of the ideal sliding motion: the equivalent control with s_i' = -lambda_i s_i in
/// place of the super-twisting (each channel e'' + 2 lambda e' + lambda^2 e = 0, whose subspace
/// s = 0 is the sliding motion e' = -lambda e) and exact states. The other four are the plant's
/// zero dynamics, its transmission zeros (among them the undamped +-j sqrt(k_tf / m_wf)).
fn sliding_poles(
    plant: &crate::lti::StateSpace,
    b_star_inverse: &DMatrix<f64>,
    b_bar: &DMatrix<f64>,
    ca: &DMatrix<f64>,
    lambda: [f64; 2],
) -> Result<Vec<C64>, DesignError> {
    let l = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&lambda));
    let k = b_star_inverse * (b_bar + &l * ca * 2.0 + &l * &l * plant.c());
    eigenvalues(&(plant.a() - plant.b() * k))
}

impl UkfStcDesign {
    /// The largest real part of the sliding motion's poles, and the pole nearest j `wheel_hop`
    /// with its damping ratio.
    ///
    /// # Errors
    /// [`DesignError::NumericalFailure`] if there is no pole in the upper half-plane.
    pub fn sliding_report(&self, wheel_hop: f64) -> Result<(f64, C64, f64), DesignError> {
        let slowest = self.sliding_poles.iter().map(|p| p.re).fold(f64::NEG_INFINITY, f64::max);
        let near = nearest_pole(&self.sliding_poles, C64::new(0.0, wheel_hop))
            .ok_or_else(|| DesignError::numerical("no sliding pole in the upper half-plane"))?;
        Ok((slowest, near, damping_ratio(near)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> UkfStcSpec {
        UkfStcSpec {
            period: 1e-3,
            lambda: [10.0, 10.0],
            perturbation_bound: [15.0, 12.0],
            boundary_layer: [0.0, 0.0],
            road_rate_intensity: 0.86,
            position_noise: 1e-4,
            pitch_noise: 1e-4,
        }
    }

    #[test]
    fn the_ideal_sliding_motion_keeps_the_undamped_wheel_hop_zero() {
        let p = HalfCarParameters::default();
        let d = UkfStcDesign::new(&p, spec()).unwrap();
        let (slowest, near, zeta) = d.sliding_report(p.wheel_hop_frequency()).unwrap();
        assert!((near.im - p.wheel_hop_frequency()).abs() < 1e-6 * near.im, "{near}");
        assert!(zeta.abs() < 1e-9 && slowest.abs() < 1e-6, "{zeta} {slowest}");
        // -lambda twice per channel, and the other transmission zeros -5.391 +- 37.404j
        let count_at =
            |target: C64, within: f64| d.sliding_poles.iter().filter(|p| (**p - target).norm() < within).count();
        assert_eq!(count_at(C64::new(-10.0, 0.0), 1e-3), 4, "{:?}", d.sliding_poles);
        assert_eq!(count_at(C64::new(-5.391, 37.404), 1e-2), 1, "{:?}", d.sliding_poles);
    }

    #[test]
    fn at_rest_the_controller_stays_exactly_at_rest() {
        let p = HalfCarParameters::default();
        let d = UkfStcDesign::new(&p, spec()).unwrap();
        let mut state = d.initial_state().unwrap();
        for _ in 0..100 {
            let sample = d.sample(&mut state, &[0.0; 4], &[0.0, 0.0]).unwrap();
            assert_eq!(sample.u, [0.0, 0.0], "{sample:?}");
        }
    }

    #[test]
    fn a_knob_out_of_range_is_refused() {
        let p = HalfCarParameters::default();
        let mut bad = spec();
        bad.period = 0.0;
        assert!(UkfStcDesign::new(&p, bad).is_err());
        bad = spec();
        bad.boundary_layer[1] = -1.0;
        assert!(UkfStcDesign::new(&p, bad).is_err());
    }
}
