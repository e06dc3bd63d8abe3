//! The vision flags shared by the commands that read frames: how many
//! corners, the tracker's window and pyramid levels, the divergence
//! estimator and the tracks a frame needs, turned into the vision crate's
//! [`PipelineConfig`]. Every default is the library's
//! (`PipelineConfig::default()`), so a command without these flags runs
//! exactly the pipeline the simulator and the Python binding run.

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use looming_vision::{
    AdaptiveThreshold, DivergenceMethod, FlowFitConfig, PairsConfig, PipelineConfig, RobustConfig,
    RobustStatistic,
};

/// Share of the ratios the `trimmed-mean` estimator drops at each end.
const TRIM_FRACTION: f64 = 0.25;

/// The vision pipeline's settings on the command line.
#[derive(Debug, Clone, Default, Args)]
pub struct VisionArgs {
    /// Vision: corners kept per frame, strongest first and spread over the
    /// image (1..=1024; the adaptive FAST threshold aims at 1.2–4× as
    /// many candidates) [default: the library's, 50].
    #[arg(long, value_name = "N")]
    pub corners: Option<usize>,
    /// Vision: Lucas–Kanade window side (pixels, odd, 3..=63) [default: 11].
    #[arg(long, value_name = "PX")]
    pub window: Option<usize>,
    /// Vision: pyramid levels the tracker uses, full resolution included
    /// (at least 1) [default: 3].
    #[arg(long, value_name = "N")]
    pub levels: Option<usize>,
    /// Vision: divergence estimator over the tracked corners [default: median].
    #[arg(long, value_enum)]
    pub estimator: Option<EstimatorKind>,
    /// Vision: fewest surviving tracks for a measurement (at least 1)
    /// [default: 6].
    #[arg(long, value_name = "N")]
    pub min_tracks: Option<usize>,
}

/// The divergence estimators of `looming_vision::divergence`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EstimatorKind {
    /// Median of the pair ratios over pairs at least 20 px apart (the default).
    Median,
    /// Mean of the middle half of the pair ratios (20 px baseline).
    TrimmedMean,
    /// The paper's Eq. 14: plain mean over all corner pairs.
    PairsMean,
    /// RANSAC affine flow-field fit; the divergence is its trace.
    FlowFit,
}

impl EstimatorKind {
    /// The library's settings for this estimator.
    pub fn method(self) -> DivergenceMethod {
        match self {
            Self::Median => DivergenceMethod::Robust(RobustConfig::default()),
            Self::TrimmedMean => DivergenceMethod::Robust(RobustConfig {
                statistic: RobustStatistic::TrimmedMean {
                    trim_fraction: TRIM_FRACTION,
                },
                ..RobustConfig::default()
            }),
            Self::PairsMean => DivergenceMethod::PairsMean(PairsConfig::default()),
            Self::FlowFit => DivergenceMethod::FlowFit(FlowFitConfig::default()),
        }
    }
}

impl VisionArgs {
    /// Whether any vision flag was given.
    pub fn is_given(&self) -> bool {
        self.corners.is_some()
            || self.window.is_some()
            || self.levels.is_some()
            || self.estimator.is_some()
            || self.min_tracks.is_some()
    }

    /// The pipeline settings: the library's defaults with the flags given
    /// applied, checked (an impossible value names its flag).
    pub fn pipeline_config(&self) -> Result<PipelineConfig> {
        let mut config = PipelineConfig::default();
        if let Some(corners) = self.corners {
            if !(1..=MAX_CORNERS).contains(&corners) {
                anyhow::bail!("--corners {corners}: give 1 to {MAX_CORNERS}");
            }
            config.fast.max_corners = corners;
            let band = AdaptiveThreshold::default();
            if let Some(adaptive) = &mut config.fast.adaptive {
                adaptive.target_min = band.target_min.max(corners + corners / 5);
                adaptive.target_max = band.target_max.max(4 * corners);
            }
            config
                .fast
                .validate()
                .with_context(|| format!("--corners {corners}"))?;
        }
        if let Some(window) = self.window {
            config.lk.window_size = window;
            config
                .lk
                .validate()
                .with_context(|| format!("--window {window}"))?;
        }
        if let Some(levels) = self.levels {
            config.lk.levels = levels;
            config
                .lk
                .validate()
                .with_context(|| format!("--levels {levels}"))?;
        }
        if let Some(estimator) = self.estimator {
            config.divergence = estimator.method();
        }
        if let Some(min_tracks) = self.min_tracks {
            config.min_tracks = min_tracks;
            config
                .validate()
                .with_context(|| format!("--min-tracks {min_tracks}"))?;
        }
        config.validate().context("vision settings")?;
        Ok(config)
    }
}

/// Most corners `--corners` accepts: beyond, FAST's candidate band and
/// the pair estimators' work grow without a gain in accuracy.
pub const MAX_CORNERS: usize = 1024;

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn no_flag_is_the_library_default() {
        assert_eq!(
            VisionArgs::default().pipeline_config().unwrap(),
            PipelineConfig::default()
        );
    }

    #[test]
    fn flags_reach_the_pipeline() {
        let args = VisionArgs {
            corners: Some(100),
            window: Some(15),
            levels: Some(2),
            estimator: Some(EstimatorKind::PairsMean),
            min_tracks: Some(10),
        };
        let config = args.pipeline_config().unwrap();
        assert_eq!(config.fast.max_corners, 100);
        let adaptive = config.fast.adaptive.unwrap();
        assert_eq!((adaptive.target_min, adaptive.target_max), (120, 400));
        assert_eq!((config.lk.window_size, config.lk.levels), (15, 2));
        assert_eq!(
            config.divergence,
            DivergenceMethod::PairsMean(PairsConfig::default())
        );
        assert_eq!(config.min_tracks, 10);
    }

    #[test]
    fn impossible_values_name_their_flag() {
        let error = |args: VisionArgs| format!("{:#}", args.pipeline_config().unwrap_err());
        let even = VisionArgs {
            window: Some(10),
            ..VisionArgs::default()
        };
        assert!(error(even).starts_with("--window 10"));
        let deep = VisionArgs {
            levels: Some(0),
            ..VisionArgs::default()
        };
        assert!(error(deep).starts_with("--levels 0"));
        let many = VisionArgs {
            corners: Some(5000),
            ..VisionArgs::default()
        };
        assert!(error(many).starts_with("--corners 5000"));
        let none = VisionArgs {
            min_tracks: Some(0),
            ..VisionArgs::default()
        };
        assert!(error(none).starts_with("--min-tracks 0"));
    }
}
