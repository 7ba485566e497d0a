//! The unscented Kalman filter with additive noise (Julier and Uhlmann, "A new extension of the
//! Kalman filter to nonlinear systems", SPIE 3068, 1997; the scaled form of Wan and van der Merwe,
//! "The unscented Kalman filter for nonlinear estimation", IEEE AS-SPCC 2000), on fixed-size
//! matrices: a step allocates nothing.
//!
//! ```text
//! sigma points   X_0 = x,  X_i = x + S_i,  X_(n+i) = x - S_i,   S S' = (n + lambda) P  (Cholesky)
//! weights        lambda = alpha^2 (n + kappa) - n
//!                Wm_0 = lambda / (n + lambda),  Wc_0 = Wm_0 + 1 - alpha^2 + beta,  W_i = 1 / (2 (n + lambda))
//! predict        Y_i = f(X_i),  x- = sum Wm_i Y_i,  P- = sum Wc_i (Y_i - x-)(Y_i - x-)' + Q
//! update         Z_i = h(X_i) (points of x-, P-),  z^ = sum Wm_i Z_i
//!                Pzz = sum Wc_i (Z_i - z^)(Z_i - z^)' + R,  Pxz = sum Wc_i (X_i - x-)(Z_i - z^)'
//!                K = Pxz Pzz^-1,  x = x- + K (z - z^),  P = P- - K Pzz K'
//! ```
//!
//! For linear f and h the unscented transform is exact, so the filter's mean and covariance are
//! the Kalman filter's (tested below and by tests/reference/baselines/). Sums over the sigma points
//! take the symmetric pairs first (`weighted_mean`).

use super::DesignError;
use nalgebra::{SMatrix, SVector};

/// The scaling of the sigma points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SigmaScaling {
    pub alpha: f64,
    pub beta: f64,
    pub kappa: f64,
}

/// A filter of N states and M measurements; S = 2 N + 1 sigma points (checked at compile time).
#[derive(Clone, Debug)]
pub struct Ukf<const N: usize, const M: usize, const S: usize> {
    pub x: SVector<f64, N>,
    pub p: SMatrix<f64, N, N>,
    pub q: SMatrix<f64, N, N>,
    pub r: SMatrix<f64, M, M>,
    /// n + lambda.
    spread: f64,
    weights_mean: [f64; S],
    weights_covariance: [f64; S],
    points: [SVector<f64, N>; S],
}

impl<const N: usize, const M: usize, const S: usize> Ukf<N, M, S> {
    const SIGMA_POINTS: () = assert!(S == 2 * N + 1, "S must be 2 N + 1");

    /// A filter at (x0, P0) with the process and measurement noise covariances Q, R.
    ///
    /// # Errors
    /// [`DesignError::InvalidSpecification`] unless n + lambda > 0 and every entry is finite.
    pub fn new(
        x0: SVector<f64, N>,
        p0: SMatrix<f64, N, N>,
        q: SMatrix<f64, N, N>,
        r: SMatrix<f64, M, M>,
        scaling: SigmaScaling,
    ) -> Result<Self, DesignError> {
        let () = Self::SIGMA_POINTS;
        #[allow(clippy::cast_precision_loss)] // a state count
        let n = N as f64;
        let SigmaScaling { alpha, beta, kappa } = scaling;
        let lambda = alpha * alpha * (n + kappa) - n;
        let spread = n + lambda;
        let finite = x0.iter().chain(p0.iter()).chain(q.iter()).chain(r.iter()).all(|v| v.is_finite());
        if !(spread > 0.0 && spread.is_finite() && beta.is_finite() && finite) {
            return Err(DesignError::invalid(format!(
                "the unscented filter needs finite data and n + lambda > 0 (alpha = {alpha}, kappa = {kappa}: {spread})"
            )));
        }
        let mut weights_mean = [0.5 / spread; S];
        let mut weights_covariance = [0.5 / spread; S];
        weights_mean[0] = lambda / spread;
        weights_covariance[0] = lambda / spread + 1.0 - alpha * alpha + beta;
        Ok(Ukf { x: x0, p: p0, q, r, spread, weights_mean, weights_covariance, points: [SVector::zeros(); S] })
    }

    /// The sigma points of (x, P) into `self.points`.
    fn draw(&mut self) -> Result<(), String> {
        let symmetric = (self.p + self.p.transpose()) * (0.5 * self.spread);
        let root =
            nalgebra::Cholesky::new(symmetric).ok_or("the filter covariance is no longer positive definite")?.unpack();
        self.points[0] = self.x;
        for i in 0..N {
            let column = root.column(i);
            self.points[1 + i] = self.x + column;
            self.points[1 + N + i] = self.x - column;
        }
        Ok(())
    }

    /// The time update through the model x_(k+1) = f(x_k) (inputs are the caller's to close over).
    ///
    /// # Errors
    /// The covariance has lost positive definiteness, or the prediction is not finite.
    pub fn predict(&mut self, f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>) -> Result<(), String> {
        self.draw()?;
        for point in &mut self.points {
            *point = f(point);
        }
        let mean = weighted_mean(&self.points, &self.weights_mean);
        let mut p = self.q;
        for (point, w) in self.points.iter().zip(&self.weights_covariance) {
            let d = point - mean;
            p += d * d.transpose() * *w;
        }
        if !(mean.iter().chain(p.iter()).all(|v| v.is_finite())) {
            return Err("the filter prediction is not finite".into());
        }
        self.x = mean;
        self.p = p;
        Ok(())
    }

    /// The measurement update with z = h(x) + v.
    ///
    /// # Errors
    /// The covariance has lost positive definiteness, the innovation covariance is singular, or
    /// the estimate is not finite.
    pub fn update(
        &mut self,
        z: &SVector<f64, M>,
        h: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
    ) -> Result<(), String> {
        self.draw()?;
        let mut predicted = [SVector::<f64, M>::zeros(); S];
        for (out, point) in predicted.iter_mut().zip(&self.points) {
            *out = h(point);
        }
        let z_hat = weighted_mean(&predicted, &self.weights_mean);
        let mut p_zz = self.r;
        let mut p_xz = SMatrix::<f64, N, M>::zeros();
        for ((point, zi), w) in self.points.iter().zip(&predicted).zip(&self.weights_covariance) {
            let dz = zi - z_hat;
            p_zz += dz * dz.transpose() * *w;
            p_xz += (point - self.x) * dz.transpose() * *w;
        }
        let p_zz_inverse = p_zz.try_inverse().ok_or("the innovation covariance is singular")?;
        let gain = p_xz * p_zz_inverse;
        let x = self.x + gain * (z - z_hat);
        let p = self.p - gain * p_zz * gain.transpose();
        if !(x.iter().chain(p.iter()).all(|v| v.is_finite())) {
            return Err("the filter estimate is not finite".into());
        }
        self.x = x;
        self.p = (p + p.transpose()) * 0.5;
        Ok(())
    }
}

/// sum W_i X_i with the symmetric points summed in pairs first, W_0 X_0 + W (sum (X_i + X_(N+i))):
/// through a linear map the pair of points about a mean of zero cancels exactly, so a filter at
/// rest stays exactly at rest (and rounding does not seed a switching law's chattering).
fn weighted_mean<const R: usize, const S: usize>(points: &[SVector<f64, R>; S], weights: &[f64; S]) -> SVector<f64, R> {
    let half = S / 2;
    let mut pairs = SVector::<f64, R>::zeros();
    for i in 1..=half {
        pairs += points[i] + points[half + i];
    }
    points[0] * weights[0] + pairs * weights[1 % S]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

    #[test]
    fn on_a_linear_model_the_filter_is_the_kalman_filter() {
        // x' = F x + w, z = H x + v, with the textbook Kalman filter alongside.
        let f = Matrix3::new(1.0, 0.1, 0.005, 0.0, 1.0, 0.1, 0.0, 0.0, 0.95);
        let h = nalgebra::Matrix2x3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        let q = Matrix3::from_diagonal(&Vector3::new(1e-6, 1e-4, 1e-2));
        let r = Matrix2::from_diagonal(&Vector2::new(1e-2, 1e-3));
        let x0 = Vector3::new(0.3, -0.2, 0.1);
        let p0 = Matrix3::identity() * 0.5;
        for scaling in
            [SigmaScaling { alpha: 1.0, beta: 2.0, kappa: 0.0 }, SigmaScaling { alpha: 0.5, beta: 2.0, kappa: 1.0 }]
        {
            let mut ukf = Ukf::<3, 2, 7>::new(x0, p0, q, r, scaling).unwrap();
            let (mut x, mut p) = (x0, p0);
            for k in 0..50 {
                let z = Vector2::new((0.1 * f64::from(k)).sin(), (0.07 * f64::from(k)).cos());
                ukf.update(&z, |s| h * s).unwrap();
                let gain = p * h.transpose() * (h * p * h.transpose() + r).try_inverse().unwrap();
                x += gain * (z - h * x);
                p = (Matrix3::identity() - gain * h) * p;
                assert!((ukf.x - x).amax() < 1e-12 && (ukf.p - p).amax() < 1e-12, "k = {k}");
                ukf.predict(|s| f * s).unwrap();
                x = f * x;
                p = f * p * f.transpose() + q;
            }
        }
    }

    #[test]
    fn a_covariance_that_is_not_positive_definite_is_an_error() {
        let mut ukf = Ukf::<1, 1, 3>::new(
            SVector::zeros(),
            SMatrix::from_element(-1.0),
            SMatrix::zeros(),
            SMatrix::from_element(1.0),
            SigmaScaling { alpha: 1.0, beta: 2.0, kappa: 0.0 },
        )
        .unwrap();
        assert!(ukf.predict(|x| *x).is_err());
    }
}
