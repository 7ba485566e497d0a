//! The eigenvalue machinery shared by the closed-loop analysis ([`super::analysis::eigenvalues`])
//! and the H-infinity code ([`super::hinf::riccati::eigenvalues`]): Parlett-Reinsch balancing and
//! the sorted eigenvalues of nalgebra's real Schur form. The two callers differ only in their
//! sweep and iteration limits and in what they do when the Schur iteration stalls.

use super::transfer::C64;
use nalgebra::{DMatrix, Schur};

/// In-place diagonal similarity scaling M -> D^-1 M D with powers of two (as LAPACK's gebal, so
/// exact) that makes the norms of each row and column comparable (Parlett and Reinsch), in at most
/// `max_sweeps` sweeps. Returns the diagonal of D. A row or column whose off-diagonal sum is zero
/// or not finite is left alone.
pub fn balance(m: &mut DMatrix<f64>, max_sweeps: usize) -> Vec<f64> {
    let n = m.nrows();
    let mut d = vec![1.0; n];
    let radix = 2.0f64;
    for _sweep in 0..max_sweeps {
        let mut converged = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += m[(j, i)].abs();
                    r += m[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 || !c.is_finite() || !r.is_finite() {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / radix {
                cc *= radix;
                rr /= radix;
                f *= radix;
            }
            while cc >= rr * radix {
                cc /= radix;
                rr *= radix;
                f /= radix;
            }
            if (cc + rr) < 0.95 * s {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    m[(i, j)] /= f;
                }
                for j in 0..n {
                    m[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    d
}

/// The eigenvalues of `m` from nalgebra's real Schur form (deflation tolerance `eps`, at most
/// `max_iterations` QR steps), sorted by decreasing real part, then by imaginary part; `None` if
/// the iteration does not converge.
pub fn schur_eigenvalues(m: DMatrix<f64>, eps: f64, max_iterations: usize) -> Option<Vec<C64>> {
    let schur = Schur::try_new(m, eps, max_iterations)?;
    let mut ev: Vec<C64> = schur.complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|x, y| y.re.total_cmp(&x.re).then(x.im.total_cmp(&y.im)));
    Some(ev)
}
