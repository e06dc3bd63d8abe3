//! What a simulation records: one [`Sample`] per sensor sample, grouped in
//! one [`RunTrace`] per run (a scenario may hold several landings).

/// The state of the loop at one sensor sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time since the start of the run (s).
    pub t_s: f64,
    /// True height (m).
    pub height_m: f64,
    /// True vertical velocity (m/s).
    pub velocity_mps: f64,
    /// True divergence Vz/Z (1/s).
    pub divergence_per_s: f64,
    /// Divergence the pilot flew on (1/s): the sensor's, through the
    /// loop's low-pass; `None` if it could not measure. The estimator
    /// takes the raw one (its `innovation_per_s` is against that).
    pub divergence_measured_per_s: Option<f64>,
    /// EKF height estimate after this sample (m).
    pub height_est_m: f64,
    /// EKF velocity estimate after this sample (m/s).
    pub velocity_est_mps: f64,
    /// Acceleration-bias estimate (m/s²), for the three-state filter.
    pub accel_bias_est_mps2: Option<f64>,
    /// EKF innovation at this sample (1/s).
    pub innovation_per_s: Option<f64>,
    /// Commanded acceleration from this sample to the next (m/s²).
    pub accel_cmd_mps2: f64,
    /// Reference height the controller tracks (m), if any.
    pub height_ref_m: Option<f64>,
    /// Which phase of the strategy produced the command.
    pub phase: &'static str,
    /// Corners detected by the vision (camera sensor only).
    pub corners: Option<usize>,
    /// Corners tracked by the vision (camera sensor only).
    pub tracked: Option<usize>,
    /// Divergence gain flown (m/s), for the gain strategies.
    pub gain: Option<f64>,
    /// The oscillation detector's covariance, for the gain strategies.
    pub oscillation_covariance: Option<f64>,
    /// Height the strategy measured from its gain at this sample (m),
    /// handed to the estimator.
    pub height_observed_m: Option<f64>,
}

/// Ground contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touchdown {
    /// Time of contact since the start of the run (s).
    pub time_s: f64,
    /// Speed at contact, |Vz| (m/s).
    pub speed_mps: f64,
}

/// One run of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct RunTrace {
    /// Run name (the scenario's name, or the landing's within it).
    pub name: String,
    /// One sample per sensor sample, in time order.
    pub samples: Vec<Sample>,
    /// Ground contact, if the vehicle touched down.
    pub touchdown: Option<Touchdown>,
}
