//! Height from the gain at an oscillation onset: `Z = slope · K + offset`.
//!
//! The loop model gives `slope = 1/g_c` and `offset = 0`
//! ([`OnsetCalibration::from_model`]). A detector reports the onset a
//! little after the critical gain is passed (the oscillation has to grow
//! above its threshold), and a real vehicle's delay and lags are known
//! only roughly, so a vehicle is calibrated from hover tests at known
//! heights: [`OnsetCalibration::fit`] fits slope and offset by least
//! squares and the relative spread of the heights about the fit, which
//! becomes the variance handed to the estimator. (Paparazzi's
//! `optical_flow_hover.c` uses a fixed fit of the same form for its
//! AR.Drone.)

use super::{LoopModel, OscillationError};

/// One hover test: the gain at the detected onset and the true height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationPoint {
    /// Gain at the detected onset (m/s).
    pub gain: f64,
    /// True height (m).
    pub height_m: f64,
}

/// `Z = slope_s · K + offset_m`, with a relative standard deviation.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct OnsetCalibration {
    /// Metres of height per unit gain (s).
    pub slope_s: f64,
    /// Height at zero gain (m).
    #[cfg_attr(feature = "serde", serde(default))]
    pub offset_m: f64,
    /// Standard deviation of a height from the onset, relative to the
    /// height (> 0).
    pub relative_std: f64,
}

impl OnsetCalibration {
    /// The loop model's relation, `Z = K/g_c`, trusted to `relative_std`.
    pub fn from_model(model: &LoopModel, relative_std: f64) -> Result<Self, OscillationError> {
        let calibration = Self {
            slope_s: 1.0 / model.critical_gain_per_m()?,
            offset_m: 0.0,
            relative_std,
        };
        calibration.validate()?;
        Ok(calibration)
    }

    /// The least-squares line through `points` (at least two, at different
    /// gains) in relative terms (weights 1/Z²), with the RMS relative
    /// residual as its spread (over `n − 2` degrees of freedom, at least
    /// 1 %; with two points the spread is that floor).
    pub fn fit(points: &[CalibrationPoint]) -> Result<Self, OscillationError> {
        check_points(points)?;
        let n = points.len() as f64;
        let too_few = OscillationError::TooFewCalibrationPoints {
            count: points.len(),
        };
        if points.len() < 2 {
            return Err(too_few);
        }
        // Weights 1/Z²: the residuals that count are the relative ones.
        let weight = |p: &CalibrationPoint| 1.0 / (p.height_m * p.height_m);
        let total: f64 = points.iter().map(weight).sum();
        let mean_k = points.iter().map(|p| weight(p) * p.gain).sum::<f64>() / total;
        let mean_z = points.iter().map(|p| weight(p) * p.height_m).sum::<f64>() / total;
        let sxx: f64 = points
            .iter()
            .map(|p| weight(p) * (p.gain - mean_k) * (p.gain - mean_k))
            .sum();
        let sxz: f64 = points
            .iter()
            .map(|p| weight(p) * (p.gain - mean_k) * (p.height_m - mean_z))
            .sum();
        if sxx <= 1e-12 * mean_k * mean_k * total {
            return Err(too_few);
        }
        let slope_s = sxz / sxx;
        let offset_m = mean_z - slope_s * mean_k;
        let relative_sq: f64 = points
            .iter()
            .map(|p| {
                let relative = (slope_s * p.gain + offset_m - p.height_m) / p.height_m;
                relative * relative
            })
            .sum();
        let relative_std = if points.len() > 2 {
            libm::sqrt(relative_sq / (n - 2.0)).max(MIN_RELATIVE_STD)
        } else {
            MIN_RELATIVE_STD
        };
        let calibration = Self {
            slope_s,
            offset_m,
            relative_std,
        };
        calibration.validate()?;
        Ok(calibration)
    }

    /// The line through the origin, `Z = slope · K`, fitted to `points`
    /// (at least one) in relative terms: the loop model's form, whose onset
    /// gain reads high by a factor that depends on the gain's growth, not
    /// on the height (docs/oscillation.md). One parameter instead of two:
    /// with a handful of hover tests a free offset mostly fits their noise,
    /// and that offset weighs most at the lowest heights. The spread is
    /// the RMS relative residual over `n − 1` degrees of freedom (at least
    /// 1 %; with one point the floor).
    ///
    /// Minimises `Σ ((slope · K − Z) / Z)²`: `slope = Σ r / Σ r²`, with
    /// `r = K / Z`.
    pub fn fit_through_origin(points: &[CalibrationPoint]) -> Result<Self, OscillationError> {
        check_points(points)?;
        if points.is_empty() {
            return Err(OscillationError::TooFewCalibrationPoints { count: 0 });
        }
        let ratio = |p: &CalibrationPoint| p.gain / p.height_m;
        let sum: f64 = points.iter().map(ratio).sum();
        let sum_sq: f64 = points.iter().map(|p| ratio(p) * ratio(p)).sum();
        let slope_s = sum / sum_sq;
        let relative_sq: f64 = points
            .iter()
            .map(|p| (slope_s * ratio(p) - 1.0) * (slope_s * ratio(p) - 1.0))
            .sum();
        let relative_std = if points.len() > 1 {
            libm::sqrt(relative_sq / (points.len() as f64 - 1.0)).max(MIN_RELATIVE_STD)
        } else {
            MIN_RELATIVE_STD
        };
        let calibration = Self {
            slope_s,
            offset_m: 0.0,
            relative_std,
        };
        calibration.validate()?;
        Ok(calibration)
    }

    /// Checks the fields: a positive finite slope and spread, a finite
    /// offset.
    pub fn validate(&self) -> Result<(), OscillationError> {
        let invalid = |parameter, value| OscillationError::InvalidConfig { parameter, value };
        if !(self.slope_s.is_finite() && self.slope_s > 0.0) {
            return Err(invalid("slope_s", self.slope_s));
        }
        if !self.offset_m.is_finite() {
            return Err(invalid("offset_m", self.offset_m));
        }
        if !(self.relative_std.is_finite() && self.relative_std > 0.0) {
            return Err(invalid("relative_std", self.relative_std));
        }
        Ok(())
    }

    /// The height (m) at an onset with gain `gain` (m/s).
    pub fn height_m(&self, gain: f64) -> f64 {
        self.slope_s * gain + self.offset_m
    }

    /// The variance (m²) of that height.
    pub fn variance_m2(&self, height_m: f64) -> f64 {
        let std_m = self.relative_std * height_m.abs();
        std_m * std_m
    }
}

/// The smallest relative spread a fit reports (1 %): a few hover tests
/// never prove better.
const MIN_RELATIVE_STD: f64 = 0.01;

/// Every point's gain and height finite and positive.
fn check_points(points: &[CalibrationPoint]) -> Result<(), OscillationError> {
    for point in points {
        if !(point.gain.is_finite() && point.gain > 0.0) {
            return Err(OscillationError::NonFiniteSample {
                input: "calibration gain",
                value: point.gain,
            });
        }
        if !(point.height_m.is_finite() && point.height_m > 0.0) {
            return Err(OscillationError::NonFiniteSample {
                input: "calibration height",
                value: point.height_m,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn fits_a_line_and_its_spread() {
        let points: [CalibrationPoint; 4] = core::array::from_fn(|i| {
            let height_m = 1.0 + i as f64;
            // 2 % high and low in turn around Z = 0.08 K + 0.1.
            let wobble = if i % 2 == 0 { 1.02 } else { 0.98 };
            CalibrationPoint {
                gain: (height_m * wobble - 0.1) / 0.08,
                height_m,
            }
        });
        let fit = OnsetCalibration::fit(&points).unwrap();
        assert!((fit.slope_s - 0.08).abs() < 0.005, "{fit:?}");
        assert!(
            fit.relative_std > 0.01 && fit.relative_std < 0.04,
            "{fit:?}"
        );
        let exact = [
            CalibrationPoint {
                gain: 10.0,
                height_m: 1.0,
            },
            CalibrationPoint {
                gain: 30.0,
                height_m: 3.0,
            },
        ];
        let fit = OnsetCalibration::fit(&exact).unwrap();
        assert!((fit.height_m(50.0) - 5.0).abs() < 1e-9);
        assert!((fit.variance_m2(5.0) - 0.0025).abs() < 1e-12);
    }

    /// Through the origin: the slope minimises the relative residuals (its
    /// cost is below that of slopes 0.1 % either side), the
    /// offset is 0, the spread counts n − 1 degrees of freedom, and bad
    /// points are refused as by `fit`.
    #[test]
    fn fits_a_line_through_the_origin() {
        let points = [(20.0, 1.0), (41.0, 2.0), (58.0, 3.0), (82.0, 4.0)]
            .map(|(gain, height_m)| CalibrationPoint { gain, height_m });
        let fit = OnsetCalibration::fit_through_origin(&points).unwrap();
        assert_eq!(fit.offset_m, 0.0);
        let cost = |slope: f64| {
            points
                .iter()
                .map(|p| ((slope * p.gain - p.height_m) / p.height_m).powi(2))
                .sum::<f64>()
        };
        for nearby in [0.999, 1.001] {
            assert!(cost(fit.slope_s) < cost(fit.slope_s * nearby));
        }
        let spread = (cost(fit.slope_s) / 3.0).sqrt();
        assert!((fit.relative_std - spread).abs() < 1e-15, "{fit:?}");
        assert!((fit.height_m(41.0) - 41.0 * fit.slope_s).abs() < 1e-15);
        // Exact points: the slope exactly, the spread at its floor.
        let exact =
            [(10.0, 0.5), (40.0, 2.0)].map(|(gain, height_m)| CalibrationPoint { gain, height_m });
        let fit = OnsetCalibration::fit_through_origin(&exact).unwrap();
        assert!((fit.slope_s - 0.05).abs() < 1e-15);
        assert_eq!(fit.relative_std, MIN_RELATIVE_STD);
        let one = OnsetCalibration::fit_through_origin(&exact[..1]).unwrap();
        assert_eq!(one.relative_std, MIN_RELATIVE_STD);
        assert!(matches!(
            OnsetCalibration::fit_through_origin(&[]),
            Err(OscillationError::TooFewCalibrationPoints { count: 0 })
        ));
        let bad = [CalibrationPoint {
            gain: f64::NAN,
            height_m: 1.0,
        }];
        assert!(OnsetCalibration::fit_through_origin(&bad).is_err());
    }

    #[test]
    fn refuses_what_cannot_be_fitted() {
        let one = [CalibrationPoint {
            gain: 10.0,
            height_m: 1.0,
        }];
        assert!(OnsetCalibration::fit(&one).is_err());
        let same_gain = [one[0], one[0]];
        assert!(OnsetCalibration::fit(&same_gain).is_err());
        let bad = [
            one[0],
            CalibrationPoint {
                gain: f64::NAN,
                height_m: 2.0,
            },
        ];
        assert!(OnsetCalibration::fit(&bad).is_err());
    }

    /// The fit is the weighted least-squares line (weights 1/Z²) from the
    /// normal equations, and its spread the RMS relative residual over
    /// n − 2 degrees of freedom.
    #[test]
    fn the_fit_is_the_weighted_least_squares_line() {
        let points = [
            (5.0, 0.6),
            (9.0, 0.95),
            (14.0, 1.5),
            (20.0, 1.9),
            (31.0, 3.2),
        ]
        .map(|(gain, height_m)| CalibrationPoint { gain, height_m });
        let fit = OnsetCalibration::fit(&points).unwrap();
        let (mut s_kk, mut s_k, mut s_1, mut s_kz, mut s_z) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for p in &points {
            let w = 1.0 / (p.height_m * p.height_m);
            s_kk += w * p.gain * p.gain;
            s_k += w * p.gain;
            s_1 += w;
            s_kz += w * p.gain * p.height_m;
            s_z += w * p.height_m;
        }
        let determinant = s_kk * s_1 - s_k * s_k;
        let slope_s = (s_kz * s_1 - s_k * s_z) / determinant;
        let offset_m = (s_kk * s_z - s_k * s_kz) / determinant;
        assert!(
            (fit.slope_s - slope_s).abs() < 1e-12,
            "{fit:?} vs {slope_s}"
        );
        assert!(
            (fit.offset_m - offset_m).abs() < 1e-12,
            "{fit:?} vs {offset_m}"
        );
        let sum_sq: f64 = points
            .iter()
            .map(|p| ((slope_s * p.gain + offset_m - p.height_m) / p.height_m).powi(2))
            .sum();
        let spread = (sum_sq / 3.0).sqrt();
        assert!(spread > MIN_RELATIVE_STD);
        assert!(
            (fit.relative_std - spread).abs() < 1e-12,
            "{fit:?} vs {spread}"
        );
        assert!((fit.height_m(10.0) - (10.0 * slope_s + offset_m)).abs() < 1e-12);
        // The fields' domains.
        for (slope_s, offset_m, relative_std) in [
            (0.0, 0.0, 0.05),
            (f64::NAN, 0.0, 0.05),
            (0.1, f64::INFINITY, 0.05),
            (0.1, 0.0, 0.0),
            (0.1, 0.0, f64::INFINITY),
        ] {
            let calibration = OnsetCalibration {
                slope_s,
                offset_m,
                relative_std,
            };
            assert!(calibration.validate().is_err(), "{calibration:?}");
        }
        // Each kind of bad point is named.
        for (gain, height_m, input) in [
            (-1.0, 1.0, "calibration gain"),
            (0.0, 1.0, "calibration gain"),
            (10.0, 0.0, "calibration height"),
            (10.0, f64::INFINITY, "calibration height"),
        ] {
            let bad = [points[0], CalibrationPoint { gain, height_m }];
            assert!(
                matches!(OnsetCalibration::fit(&bad), Err(OscillationError::NonFiniteSample { input: named, .. }) if named == input),
                "{gain} {height_m}"
            );
        }
    }
}
