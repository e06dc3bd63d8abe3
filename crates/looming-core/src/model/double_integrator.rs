//! The vertical double integrator of the paper's Eq. 3.
//!
//! `Ż = Vz`, `V̇z = μ`, with Z the height (m, > 0), Vz = dZ/dt (m/s, < 0
//! descending) and μ the vertical acceleration (m/s², > 0 up, gravity
//! compensated). [`DoubleIntegrator::step`] integrates exactly for an
//! acceleration held constant over the step.

/// Height and vertical velocity of a vehicle moving along the vertical.
///
/// # Examples
///
/// ```
/// use looming_core::model::DoubleIntegrator;
///
/// let mut vehicle = DoubleIntegrator::new(2.0, 0.0);
/// vehicle.step(-1.0, 1.0); // 1 s at −1 m/s²
/// assert_eq!(vehicle.height_m, 1.5);
/// assert_eq!(vehicle.velocity_mps, -1.0);
/// assert!((vehicle.divergence_per_s() - (-1.0 / 1.5)).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoubleIntegrator {
    /// Height Z (m).
    pub height_m: f64,
    /// Vertical velocity Vz (m/s).
    pub velocity_mps: f64,
}

impl DoubleIntegrator {
    /// A vehicle at `height_m` moving at `velocity_mps`.
    pub const fn new(height_m: f64, velocity_mps: f64) -> Self {
        Self {
            height_m,
            velocity_mps,
        }
    }

    /// Advances by `dt_s` seconds with `accel_mps2` held constant (exact).
    pub fn step(&mut self, accel_mps2: f64, dt_s: f64) {
        self.height_m += self.velocity_mps * dt_s + 0.5 * accel_mps2 * dt_s * dt_s;
        self.velocity_mps += accel_mps2 * dt_s;
    }

    /// The true flow divergence `Vz / Z` (1/s, Eq. 1); infinite or NaN at
    /// `Z = 0`.
    pub fn divergence_per_s(&self) -> f64 {
        self.velocity_mps / self.height_m
    }
}
