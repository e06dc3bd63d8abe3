//! How a pair's distance change becomes a divergence sample.
//!
//! For a pair of tracked points `d_prev` and `d_curr` apart (pixels) in the
//! previous and the current frame, `dt` seconds apart:
//!
//! - [`RatioForm::Eq14`], the paper's Eq. 14: `(d_prev − d_curr) / d_prev / dt`
//!   `= (1 − s) / dt` with `s = d_curr / d_prev = Z_prev / Z_curr`. For a
//!   constant `Vz` over the interval it is exactly `Vz / Z_curr`, the
//!   divergence at the later frame. For a constant divergence `D` it reads
//!   `(1 − e^(−D·dt)) / dt`: at `D = −0.5 /s` and 30 fps, −0.5042 /s (0.8 %
//!   more than `D`), the error growing with `|D|·dt`.
//! - [`RatioForm::LogRatio`]: `−ln(d_curr / d_prev) / dt = ln(Z_curr / Z_prev) / dt`,
//!   the mean of `Vz / Z` over the interval, exact for a constant divergence
//!   at any `|D|·dt`; for a constant `Vz` it is the divergence at about the
//!   middle of the interval (to second order in `D·dt`).
//!
//! Both are decreasing functions of the squared distance ratio
//! `q = d_curr² / d_prev²`, so order statistics (the median) can be taken
//! on `q` and converted once. Units: the sample (dimensionless, per frame
//! interval); the estimators divide by `dt` (1/s, negative approaching).

/// Which pair ratio the pair estimators average (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum RatioForm {
    /// The paper's Eq. 14, `(d_prev − d_curr) / d_prev`.
    #[default]
    Eq14,
    /// The exact log ratio `−ln(d_curr / d_prev)`.
    LogRatio,
}

impl RatioForm {
    /// The sample of a pair whose squared distance ratio is
    /// `q = d_curr² / d_prev²` (> 0): `1 − √q` or `−ln(q) / 2`.
    #[inline]
    pub fn from_square_ratio(self, q: f64) -> f64 {
        match self {
            Self::Eq14 => 1.0 - libm::sqrt(q),
            Self::LogRatio => -0.5 * libm::log(q),
        }
    }

    /// The sample of a pair `d_prev` and `d_curr` apart (both > 0).
    #[inline]
    pub fn from_distances(self, d_prev: f64, d_curr: f64) -> f64 {
        match self {
            Self::Eq14 => (d_prev - d_curr) / d_prev,
            Self::LogRatio => -libm::log(d_curr / d_prev),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_agree_with_their_definitions() {
        let (d_prev, d_curr) = (100.0, 101.0);
        let q = (d_curr / d_prev) * (d_curr / d_prev);
        for form in [RatioForm::Eq14, RatioForm::LogRatio] {
            let a = form.from_square_ratio(q);
            let b = form.from_distances(d_prev, d_curr);
            assert!((a - b).abs() < 1e-14, "{form:?}: {a} {b}");
        }
        assert!((RatioForm::Eq14.from_distances(d_prev, d_curr) + 0.01).abs() < 1e-14);
        assert!((RatioForm::LogRatio.from_distances(d_prev, d_curr) + 1.01f64.ln()).abs() < 1e-14);
    }

    /// Constant divergence: the log ratio is exact, Eq. 14 is off by
    /// about `D²·dt / 2`.
    #[test]
    fn log_ratio_is_exact_for_a_constant_divergence() {
        let (d, dt) = (-0.5f64, 1.0 / 30.0);
        // Z_curr = Z_prev·e^(D·dt); image distances scale by Z_prev / Z_curr.
        let s = (-d * dt).exp();
        let log = RatioForm::LogRatio.from_distances(1.0, s) / dt;
        let eq14 = RatioForm::Eq14.from_distances(1.0, s) / dt;
        assert!((log - d).abs() < 1e-12, "{log}");
        assert!((eq14 - -0.5042).abs() < 1e-4, "{eq14}");
    }
}
