//! Frame sources: the frames of a sequence directory or of a video file, one
//! at a time, each with its time stamp.
//!
//! Every command that reads frames takes a [`FrameSource`] from [`open`]: a
//! directory is a sequence directory (see [`crate::io::sequence`]), any other
//! file is a video decoded by FFmpeg (see [`crate::io::video`]). A source
//! yields 8-bit gray frames in time order, with strictly increasing times in
//! seconds taken from the data (`frames.csv`, or the video container's time
//! stamps), and never holds more than the current frame in memory.

use std::fmt;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::io::sequence::SequenceFrames;
use crate::io::video::VideoFrames;

/// Most pixels of a frame looming reads (8192 × 8192), from a sequence's
/// images or a video: refused from the file's header, before decoding.
pub const MAX_FRAME_PIXELS: usize = 1 << 26;

/// Ground truth that comes with a frame (a rendered sequence's
/// `frames.csv`); empty for video.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameTruth {
    /// True height (m), from a `height` column.
    pub height_m: Option<f64>,
    /// True divergence (1/s, < 0 approaching), from a `divergence` column.
    pub divergence_per_s: Option<f64>,
}

/// Where a frame comes from, for error messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameOrigin<'a> {
    /// A sequence directory's frame: `frames.csv line N (file)` or the
    /// image's path.
    Entry(&'a str),
    /// Frame `index` (0 = the first) of the video `name`.
    Video {
        /// The video file as given.
        name: &'a str,
        /// Index of the frame in decoding output order, from 0.
        index: usize,
    },
}

impl fmt::Display for FrameOrigin<'_> {
    fn fmt(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Entry(origin) => formatter.write_str(origin),
            Self::Video { name, index } => write!(formatter, "{name} frame {index}"),
        }
    }
}

/// One decoded frame, borrowed from its source until the next one is read.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// Time stamp (s).
    pub t_s: f64,
    /// Gray values, row-major, rows packed (stride = `width_px`).
    pub pixels: &'a [u8],
    /// Width (pixels).
    pub width_px: usize,
    /// Height (pixels).
    pub height_px: usize,
    /// Ground truth, when the source has it.
    pub truth: FrameTruth,
    /// Where the frame comes from.
    pub origin: FrameOrigin<'a>,
}

/// A stream of gray frames in time order: a lending iterator of
/// `(t_s, frame)`.
pub trait FrameSource {
    /// The next frame, `None` after the last one. An error names the frame
    /// (and the file and line, or the video and the decoder's message).
    fn next_frame(&mut self) -> Result<Option<Frame<'_>>>;

    /// Whether frames come with ground truth (a `height` or `divergence`
    /// column), known before the first frame is read.
    fn has_truth(&self) -> bool;

    /// The number of frames when it is known before decoding (sequence
    /// directories), for progress reports and buffer sizes.
    fn frame_count_hint(&self) -> Option<usize>;

    /// The files this source reads (an output must not replace one; see
    /// [`crate::io::overwrite`]).
    fn input_files(&self) -> Vec<PathBuf>;
}

/// Opens `path` as frames: a directory is a sequence directory (`fps` then
/// times its images when it has no `frames.csv`), any other file a video.
///
/// # Examples
///
/// (The binary crate has no doctests; this is the loop every command runs.)
///
/// ```text
/// let mut frames = io::frames::open(Path::new("flight.mp4"), None)?;
/// while let Some(frame) = frames.next_frame()? {
///     println!("{} s: {}×{}", frame.t_s, frame.width_px, frame.height_px);
/// }
/// ```
pub fn open(path: &Path, fps: Option<f64>) -> Result<Box<dyn FrameSource>> {
    open_with(path, fps, false)
}

/// [`open`]; `allow_outside` lets a sequence's `frames.csv` name images
/// outside its folder (see [`crate::io::sequence::read_sequence_index_with`]).
pub fn open_with(
    path: &Path,
    fps: Option<f64>,
    allow_outside: bool,
) -> Result<Box<dyn FrameSource>> {
    let name = path.display();
    let metadata = std::fs::metadata(path).with_context(|| format!("cannot read {name}"))?;
    if metadata.is_dir() {
        return Ok(Box::new(SequenceFrames::open_with(
            path,
            fps,
            allow_outside,
        )?));
    }
    if let Some(fps) = fps {
        anyhow::bail!(
            "--fps {fps}: a video's frame times come from its container; --fps only times a folder of images without frames.csv"
        );
    }
    Ok(Box::new(VideoFrames::open(path)?))
}
