//! Vehicle models.

mod double_integrator;

pub use double_integrator::DoubleIntegrator;
