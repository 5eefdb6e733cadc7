//! Weighted least-squares polynomial fits with honest (sandwich) error bars.

use faer::Mat;
use faer::prelude::SolveLstsq;

/// A polynomial fitted to measured values: coefficients, their covariance, and the fit quality.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PolyFit {
    /// The powers of $\varepsilon$ fitted, e.g. `[0, 1, 2, 3]` or `[1, 2, 3]`.
    pub powers: Vec<u32>,
    /// The fitted coefficient of each power.
    pub coefficients: Vec<f64>,
    /// Standard error of each coefficient, from the full covariance of the data.
    pub errors: Vec<f64>,
    /// $\chi^2$ of the residuals with the diagonal weights, per degree of freedom (NaN when
    /// there are no spare data points). Near 1 when the polynomial model holds and the data are
    /// uncorrelated; with correlated data read `max_abs_z` instead.
    pub chi2_per_dof: f64,
    /// The largest standardised residual $\lvert r_i\rvert/\sqrt{\mathrm{Cov}(r)_{ii}}$, with
    /// $\mathrm{Cov}(r) = (I - XA)\Sigma(I - XA)^\top$ the residuals' covariance under the
    /// model (0 when the fit interpolates). A few units at most when the model holds.
    pub max_abs_z: f64,
    /// The linear map from the data to the coefficients, row-major `powers.len()` × n:
    /// $\beta_j = \sum_i \texttt{data\_map}_{ji}\,y_i$.
    #[serde(skip)]
    pub data_map: Vec<f64>,
}

impl PolyFit {
    /// The fitted polynomial at `x`.
    pub fn eval(&self, x: f64) -> f64 {
        self.powers
            .iter()
            .zip(&self.coefficients)
            .map(|(&p, c)| c * x.powi(p as i32))
            .sum()
    }

    /// The weights $w_i$ with which the fitted value at `x` depends on the data:
    /// $\hat y(x) = \sum_i w_i y_i$.
    pub fn eval_weights(&self, x: f64) -> Vec<f64> {
        let n = self.data_map.len() / self.powers.len().max(1);
        (0..n)
            .map(|i| {
                self.powers
                    .iter()
                    .enumerate()
                    .map(|(j, &p)| x.powi(p as i32) * self.data_map[j * n + i])
                    .sum()
            })
            .collect()
    }
}

/// Fit $y \approx \sum_j \beta_j x^{p_j}$ by weighted least squares with weights
/// $w_i = 1/\Sigma_{ii}$, and propagate the *full* data covariance $\Sigma$ (row-major,
/// `x.len()`²) to the coefficients: $\mathrm{Cov}\,\beta = A\Sigma A^\top$ with $A$ the linear map
/// from data to coefficients (the "sandwich", correct even though the data are correlated).
///
/// Solved by QR on $x$ scaled to $[0, 1]$. Returns `None` with fewer data points than powers or
/// a zero/non-finite variance.
pub fn weighted_poly_fit(x: &[f64], y: &[f64], cov: &[f64], powers: &[u32]) -> Option<PolyFit> {
    let (n, p) = (x.len(), powers.len());
    if n < p || y.len() != n || cov.len() != n * n {
        return None;
    }
    let scale = x.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    if scale.is_nan() || scale <= 0.0 {
        return None;
    }
    let sw: Vec<f64> = (0..n)
        .map(|i| {
            let v = cov[i * n + i];
            if v > 0.0 && v.is_finite() {
                1.0 / v.sqrt()
            } else {
                f64::NAN
            }
        })
        .collect();
    if sw.iter().any(|w| !w.is_finite()) {
        return None;
    }
    let t: Vec<f64> = x.iter().map(|v| v / scale).collect();
    let design = Mat::from_fn(n, p, |i, j| sw[i] * t[i].powi(powers[j] as i32));
    let qr = design.qr();
    // A = (√W X)⁺ √W: its columns map each datum to the (scaled) coefficients.
    let a: Mat<f64> = qr.solve_lstsq(Mat::from_fn(n, n, |i, j| if i == j { sw[i] } else { 0.0 }));
    let unscale: Vec<f64> = powers.iter().map(|&pw| scale.powi(-(pw as i32))).collect();
    let coefficients: Vec<f64> = (0..p)
        .map(|j| unscale[j] * (0..n).map(|i| a[(j, i)] * y[i]).sum::<f64>())
        .collect();
    let errors: Vec<f64> = (0..p)
        .map(|j| {
            let mut v = 0.0;
            for i in 0..n {
                for k in 0..n {
                    v += a[(j, i)] * cov[i * n + k] * a[(j, k)];
                }
            }
            unscale[j] * v.max(0.0).sqrt()
        })
        .collect();
    let chi2: f64 = (0..n)
        .map(|i| {
            let model: f64 = (0..p)
                .map(|j| coefficients[j] * x[i].powi(powers[j] as i32))
                .sum();
            ((y[i] - model) * sw[i]).powi(2)
        })
        .sum();
    // Residual map R = I − X A (in unscaled x), Cov r = R Σ Rᵀ.
    let xa = |i: usize, k: usize| -> f64 {
        (0..p)
            .map(|j| t[i].powi(powers[j] as i32) * a[(j, k)])
            .sum::<f64>()
    };
    let mut max_abs_z = 0.0f64;
    for i in 0..n {
        let row: Vec<f64> = (0..n)
            .map(|k| if i == k { 1.0 } else { 0.0 } - xa(i, k))
            .collect();
        let mut v = 0.0;
        for k in 0..n {
            for l in 0..n {
                v += row[k] * cov[k * n + l] * row[l];
            }
        }
        let r: f64 = (0..n).map(|k| row[k] * y[k]).sum();
        // A residual whose variance is rounding-small is zero by construction (the fit
        // interpolates that datum); its ratio means nothing.
        if v > 1e-10 * cov[i * n + i] {
            max_abs_z = max_abs_z.max(r.abs() / v.sqrt());
        }
    }
    let dof = n - p;
    let data_map: Vec<f64> = (0..p * n)
        .map(|ji| unscale[ji / n] * a[(ji / n, ji % n)])
        .collect();
    Some(PolyFit {
        data_map,
        max_abs_z,
        powers: powers.to_vec(),
        coefficients,
        errors,
        chi2_per_dof: if dof > 0 { chi2 / dof as f64 } else { f64::NAN },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_an_exact_cubic_and_propagates_variance() {
        let x = [0.0, 0.1, 0.3, 0.5, 1.0, 2.0];
        let y: Vec<f64> = x
            .iter()
            .map(|&e| 1.0 + 6.0 * e + 3.0 * e * e + 4.0 * e * e * e)
            .collect();
        let n = x.len();
        let mut cov = vec![0.0; n * n];
        for i in 0..n {
            cov[i * n + i] = 1e-6;
        }
        let f = weighted_poly_fit(&x, &y, &cov, &[0, 1, 2, 3]).unwrap();
        for (c, e) in f.coefficients.iter().zip([1.0, 6.0, 3.0, 4.0]) {
            assert!((c - e).abs() < 1e-9, "{c} vs {e}");
        }
        assert!(f.errors.iter().all(|e| *e > 0.0 && e.is_finite()));
        // The data map reproduces the fitted values, also when extrapolating.
        for x0 in [0.2, 3.0] {
            let w = f.eval_weights(x0);
            let via_map: f64 = w.iter().zip(&y).map(|(w, y)| w * y).sum();
            assert!((via_map - f.eval(x0)).abs() < 1e-9 * f.eval(x0).abs());
        }
        // One parameter, n equal-variance data: the error of the mean is σ/√n.
        let g = weighted_poly_fit(&x, &y, &cov, &[0]).unwrap();
        assert!((g.errors[0] - 1e-3 / (n as f64).sqrt()).abs() < 1e-12);
        // Fully correlated data: the mean is no better than one datum.
        let corr = vec![1e-6; n * n];
        let h = weighted_poly_fit(&x, &y, &corr, &[0]).unwrap();
        assert!((h.errors[0] - 1e-3).abs() < 1e-12);
    }
}
