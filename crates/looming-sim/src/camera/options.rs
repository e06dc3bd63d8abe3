//! What the sensor adds to the ideal image: pixel integration, blur,
//! brightness changes and noise. Seeded and reproducible.
//!
//! Per frame, in this order:
//!
//! 1. each pixel integrates the texture over its area with `supersampling²`
//!    samples (on top of the mip-map pre-filter);
//! 2. an optional Gaussian blur of `blur_sigma_px` pixels (defocus, motion);
//! 3. brightness: `gray · gain(t) + offset(t)` with
//!    `gain(t) = (1 + gain_rate_per_s · t) · (1 + flicker_amplitude ·
//!    sin(2π t / flicker_period_s))` and `offset(t) = offset_rate_gray_per_s · t`
//!    (t in seconds, the frame's time stamp);
//! 4. additive Gaussian noise of `noise_std_gray` gray levels per pixel,
//!    drawn from a generator seeded by `seed` and the frame index, so any
//!    frame can be re-rendered alone and gives the same image;
//! 5. rounding and clamping to 0..=255.

use super::error::RenderError;

/// Brightness change over time (auto-exposure, clouds, flicker).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrightnessChange {
    /// Relative gain change per second (0.1 = 10 % brighter every second).
    pub gain_rate_per_s: f64,
    /// Offset drift, gray levels per second.
    pub offset_rate_gray_per_s: f64,
    /// Relative amplitude of a sinusoidal gain flicker (0 = none).
    pub flicker_amplitude: f64,
    /// Period of the flicker, s (> 0).
    pub flicker_period_s: f64,
}

impl Default for BrightnessChange {
    /// No change: gain 1, offset 0.
    fn default() -> Self {
        Self {
            gain_rate_per_s: 0.0,
            offset_rate_gray_per_s: 0.0,
            flicker_amplitude: 0.0,
            flicker_period_s: 1.0,
        }
    }
}

impl BrightnessChange {
    /// `(gain, offset)` at time `t_s`.
    pub fn at(&self, t_s: f64) -> (f64, f64) {
        let flicker = 1.0
            + self.flicker_amplitude * (core::f64::consts::TAU * t_s / self.flicker_period_s).sin();
        (
            (1.0 + self.gain_rate_per_s * t_s) * flicker,
            self.offset_rate_gray_per_s * t_s,
        )
    }
}

/// Render options; the default is an ideal, noise-free camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Samples per pixel side (1 = one sample at the pixel centre; 2 = 2×2
    /// box integration…), 1..=8.
    pub supersampling: usize,
    /// Standard deviation of a Gaussian blur, pixels (0 = none), ≤ 20.
    pub blur_sigma_px: f64,
    /// Standard deviation of additive Gaussian pixel noise, gray levels (≥ 0).
    pub noise_std_gray: f64,
    /// Brightness change over time.
    pub brightness: BrightnessChange,
    /// Seed of the pixel noise.
    pub seed: u64,
}

/// Largest supported supersampling factor.
pub const MAX_SUPERSAMPLING: usize = 8;
/// Largest supported blur, pixels.
pub const MAX_BLUR_SIGMA_PX: f64 = 20.0;

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            supersampling: 1,
            blur_sigma_px: 0.0,
            noise_std_gray: 0.0,
            brightness: BrightnessChange::default(),
            seed: 0,
        }
    }
}

impl RenderOptions {
    /// Checks every option's range.
    pub fn validate(&self) -> Result<(), RenderError> {
        let invalid =
            |name: &'static str, value: f64| Err(RenderError::InvalidOption { name, value });
        if !(1..=MAX_SUPERSAMPLING).contains(&self.supersampling) {
            return invalid("supersampling (1..=8)", self.supersampling as f64);
        }
        if !(self.blur_sigma_px.is_finite()
            && (0.0..=MAX_BLUR_SIGMA_PX).contains(&self.blur_sigma_px))
        {
            return invalid("blur sigma (px, 0..=20)", self.blur_sigma_px);
        }
        if !(self.noise_std_gray.is_finite() && self.noise_std_gray >= 0.0) {
            return invalid("noise std (gray levels, >= 0)", self.noise_std_gray);
        }
        let brightness = &self.brightness;
        for (name, value) in [
            ("gain rate (1/s)", brightness.gain_rate_per_s),
            (
                "offset rate (gray levels/s)",
                brightness.offset_rate_gray_per_s,
            ),
            ("flicker amplitude", brightness.flicker_amplitude),
        ] {
            if !value.is_finite() {
                return invalid(name, value);
            }
        }
        if !(brightness.flicker_period_s.is_finite() && brightness.flicker_period_s > 0.0) {
            return invalid("flicker period (s, > 0)", brightness.flicker_period_s);
        }
        Ok(())
    }
}
