//! Video files as frame sources, decoded by the installed FFmpeg.
//!
//! Any container and codec FFmpeg decodes works (MP4, MKV, AVI, MOV; H.264,
//! H.265, VP9, AV1, MPEG-4, MJPEG, …). Three processes are driven:
//!
//! 1. `ffprobe` reads the first video stream's codec, frame size (pixels) and
//!    time base (s per time-stamp tick) without decoding;
//! 2. `ffmpeg` decodes that stream and writes every decoded frame as raw
//!    8-bit gray (`-f rawvideo -pix_fmt gray`, full-range luma) to a pipe, in
//!    presentation order, with `-fps_mode passthrough`: no frame is dropped
//!    or duplicated to fit a frame rate;
//! 3. `ffprobe -show_frames` decodes the same stream alongside and writes
//!    each frame's `best_effort_timestamp` (ticks) to a second pipe.
//!
//! Frame k's time is its time stamp × the time base (s), exactly as the
//! container records it (not shifted to start at 0, not from a nominal
//! frame rate), so a variable-frame-rate file keeps its times. Times must
//! increase strictly.
//!
//! Memory stays at one frame: the pipes are read in lockstep, one time stamp
//! and one frame at a time; nothing is written to disk. The decoders'
//! messages are collected on threads (FFmpeg runs with `-v error`, so
//! anything it prints is an error), and any message, a failed exit, or a
//! frame count that differs between the two decoders makes the video an
//! error: a truncated or damaged file is refused, not half read. The child
//! processes are killed and reaped when the source is dropped early.

use std::ffi::OsString;
use std::io::{BufRead, BufReader, ErrorKind, Read};
use std::path::Path;
use std::process::{Child, ChildStdout, Command, ExitStatus, Stdio};
use std::thread::JoinHandle;

use anyhow::{Context, Result, anyhow, bail};

use crate::io::frames::{Frame, FrameOrigin, FrameSource, FrameTruth, MAX_FRAME_PIXELS};

/// The probing and time-stamp program.
const FFPROBE: &str = "ffprobe";
/// The decoding program.
const FFMPEG: &str = "ffmpeg";
/// What to tell a user without FFmpeg.
const INSTALL_HINT: &str = "install FFmpeg to read video files (Debian/Ubuntu: `apt-get install ffmpeg`, macOS: `brew install ffmpeg`) or give a sequence directory";
/// Most decoder message lines kept for the error report.
const MAX_MESSAGE_LINES: usize = 4;
/// Most characters kept of one decoder message line.
const MAX_MESSAGE_CHARS: usize = 240;

/// The video stream's properties, from `ffprobe`.
#[derive(Debug, Clone, PartialEq, Eq)]
struct StreamInfo {
    width_px: usize,
    height_px: usize,
    /// Seconds per time-stamp tick, as numerator and denominator.
    time_base: (i64, i64),
}

/// A video file's frames, decoded by FFmpeg (see the module docs).
#[derive(Debug)]
pub struct VideoFrames {
    name: String,
    stream: StreamInfo,
    decoder: ChildProcess,
    stamps: ChildProcess,
    line: String,
    pixels: Vec<u8>,
    next_index: usize,
    previous_t_s: Option<f64>,
    finished: bool,
}

impl VideoFrames {
    /// Probes `path` and starts decoding it.
    pub fn open(path: &Path) -> Result<Self> {
        let name = path.display().to_string();
        let stream = probe(path, &name)?;
        let input = input_argument(path);
        let decoder = ChildProcess::spawn(
            FFMPEG,
            &[
                "-nostdin".into(),
                "-v".into(),
                "error".into(),
                "-noautorotate".into(),
                "-i".into(),
                input.clone(),
                "-map".into(),
                "0:v:0".into(),
                "-fps_mode".into(),
                "passthrough".into(),
                "-f".into(),
                "rawvideo".into(),
                "-pix_fmt".into(),
                "gray".into(),
                "pipe:1".into(),
            ],
        )?;
        let stamps = ChildProcess::spawn(
            FFPROBE,
            &ffprobe_arguments("frame=best_effort_timestamp", "compact", input),
        )?;
        let frame_bytes = stream.width_px * stream.height_px;
        Ok(Self {
            name,
            stream,
            decoder,
            stamps,
            line: String::new(),
            pixels: vec![0; frame_bytes],
            next_index: 0,
            previous_t_s: None,
            finished: false,
        })
    }

    /// The next frame's time stamp (ticks) from `ffprobe`, `None` at the end.
    fn next_stamp(&mut self) -> Result<Option<i64>> {
        loop {
            self.line.clear();
            let read = self
                .stamps
                .output()?
                .read_line(&mut self.line)
                .with_context(|| format!("{}: cannot read the time stamps", self.name))?;
            if read == 0 {
                return Ok(None);
            }
            // `frame|best_effort_timestamp=512` (side data may follow).
            let Some(fields) = self.line.trim_end().strip_prefix("frame|") else {
                continue;
            };
            let value = fields
                .split('|')
                .find_map(|field| field.strip_prefix("best_effort_timestamp="))
                .unwrap_or("N/A");
            return value.parse().map(Some).map_err(|_| {
                anyhow!(
                    "{}: frame {} has no time stamp in the container ({value:?})",
                    self.name,
                    self.next_index
                )
            });
        }
    }

    /// Reads the next frame's pixels; `false` at the end of the stream.
    fn read_pixels(&mut self) -> Result<bool> {
        let mut filled = 0;
        let output = self.decoder.output()?;
        while filled < self.pixels.len() {
            match output.read(&mut self.pixels[filled..]) {
                Ok(0) => break,
                Ok(count) => filled += count,
                Err(error) if error.kind() == ErrorKind::Interrupted => {}
                Err(error) => {
                    return Err(error)
                        .with_context(|| format!("{}: cannot read decoded frames", self.name));
                }
            }
        }
        if filled == 0 {
            return Ok(false);
        }
        if filled < self.pixels.len() {
            self.finished = true;
            self.decoder.report(&self.name)?;
            bail!(
                "{} frame {}: the decoder stopped within the frame ({filled} of {} bytes)",
                self.name,
                self.next_index,
                self.pixels.len()
            );
        }
        Ok(true)
    }
}

impl FrameSource for VideoFrames {
    fn input_files(&self) -> Vec<std::path::PathBuf> {
        vec![std::path::PathBuf::from(&self.name)]
    }

    fn next_frame(&mut self) -> Result<Option<Frame<'_>>> {
        if self.finished {
            return Ok(None);
        }
        let stamp = self.next_stamp()?;
        let has_pixels = self.read_pixels()?;
        let index = self.next_index;
        let stamp = match (stamp, has_pixels) {
            (Some(stamp), true) => stamp,
            (None, false) => {
                self.finished = true;
                self.decoder.report(&self.name)?;
                self.stamps.report(&self.name)?;
                if index == 0 {
                    bail!("{}: the video stream has no frames", self.name);
                }
                return Ok(None);
            }
            (stamp, _) => {
                // The one that ended may say why; the other one is killed
                // when the source is dropped.
                self.finished = true;
                let (more, fewer) = if stamp.is_some() {
                    self.decoder.report(&self.name)?;
                    ("time stamps", "decoded frames")
                } else {
                    self.stamps.report(&self.name)?;
                    ("decoded frames", "time stamps")
                };
                bail!(
                    "{}: {index} {fewer} but more {more}: the decoders disagree on the frames",
                    self.name
                );
            }
        };
        let (numerator, denominator) = self.stream.time_base;
        let t_s = stamp as f64 * numerator as f64 / denominator as f64;
        if let Some(previous_t_s) = self.previous_t_s
            && t_s <= previous_t_s
        {
            bail!(
                "{} frame {index}: t = {t_s} s does not increase (previous frame has t = {previous_t_s} s)",
                self.name
            );
        }
        self.previous_t_s = Some(t_s);
        self.next_index += 1;
        Ok(Some(Frame {
            t_s,
            pixels: &self.pixels,
            width_px: self.stream.width_px,
            height_px: self.stream.height_px,
            truth: FrameTruth::default(),
            origin: FrameOrigin::Video {
                name: &self.name,
                index,
            },
        }))
    }

    fn has_truth(&self) -> bool {
        false
    }

    fn frame_count_hint(&self) -> Option<usize> {
        None
    }
}

/// `file:PATH`: FFmpeg then reads a file even when its name looks like an
/// option (`-x.mp4`) or a protocol (`http:…`).
fn input_argument(path: &Path) -> OsString {
    let mut argument = OsString::from("file:");
    argument.push(path.as_os_str());
    argument
}

/// `ffprobe` reading `entries` of the first video stream of `input` in the
/// output format `format`, printing errors only.
fn ffprobe_arguments(entries: &str, format: &str, input: OsString) -> [OsString; 10] {
    [
        "-v".into(),
        "error".into(),
        "-select_streams".into(),
        "v:0".into(),
        "-show_entries".into(),
        entries.into(),
        "-of".into(),
        format.into(),
        "-i".into(),
        input,
    ]
}

/// Codec, size and time base of the first video stream of `path`.
fn probe(path: &Path, name: &str) -> Result<StreamInfo> {
    let mut process = ChildProcess::spawn(
        FFPROBE,
        &ffprobe_arguments(
            "stream=codec_name,codec_tag_string,width,height,time_base",
            "default=noprint_wrappers=1",
            input_argument(path),
        ),
    )?;
    let mut text = String::new();
    process
        .output()?
        .read_to_string(&mut text)
        .with_context(|| format!("{name}: cannot read ffprobe's answer"))?;
    let (status, messages) = process.finish()?;
    if !status.success() || messages.failure.is_some() {
        bail!(
            "{name}: not a video FFmpeg can read (another kind of file, damaged or truncated): {}",
            if messages.first_lines.is_empty() {
                format!("ffprobe failed ({status})")
            } else {
                messages.first_lines.join("; ")
            }
        );
    }
    parse_stream_info(&text).with_context(|| name.to_owned())
}

/// Parses `ffprobe -show_entries stream=… -of default=noprint_wrappers=1`.
fn parse_stream_info(text: &str) -> Result<StreamInfo> {
    let value = |key: &str| {
        text.lines()
            .find_map(|line| line.trim().strip_prefix(key)?.strip_prefix('='))
    };
    let Some(codec) = value("codec_name") else {
        bail!("no video stream");
    };
    if codec == "unknown" {
        bail!(
            "unknown video codec (tag {}): FFmpeg has no decoder for it",
            value("codec_tag_string").unwrap_or("?")
        );
    }
    let size = |key: &str| -> Result<usize> {
        value(key)
            .and_then(|text| text.parse().ok())
            .filter(|&pixels| pixels > 0)
            .ok_or_else(|| anyhow!("the {codec} stream has no valid {key}"))
    };
    let (width_px, height_px) = (size("width")?, size("height")?);
    if width_px.saturating_mul(height_px) > MAX_FRAME_PIXELS {
        bail!(
            "the {codec} stream's {width_px}×{height_px} frames are larger than looming reads (at most {MAX_FRAME_PIXELS} pixels)"
        );
    }
    let time_base = value("time_base")
        .and_then(|text| {
            let (numerator, denominator) = text.split_once('/')?;
            Some((numerator.parse().ok()?, denominator.parse().ok()?))
        })
        .filter(|&(numerator, denominator): &(i64, i64)| numerator > 0 && denominator > 0)
        .ok_or_else(|| anyhow!("the {codec} stream has no valid time base"))?;
    Ok(StreamInfo {
        width_px,
        height_px,
        time_base,
    })
}

/// What a decoder's messages say went wrong, from the most specific.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Failure {
    /// Some error message.
    Damaged,
    /// The file ends too early.
    Truncated,
    /// FFmpeg has no decoder for the codec.
    NoDecoder,
}

impl Failure {
    /// The failure one message line points to.
    fn of(line: &str) -> Self {
        if line.contains("Decoder") && line.contains("not found") {
            Self::NoDecoder
        } else if [
            "partial file",
            "ended prematurely",
            "truncat",
            "End of file",
        ]
        .iter()
        .any(|clue| line.contains(clue))
        {
            Self::Truncated
        } else {
            Self::Damaged
        }
    }

    /// The failure in words.
    fn describe(self) -> &'static str {
        match self {
            Self::Damaged => "the video is damaged or cannot be decoded",
            Self::Truncated => "the video is truncated",
            Self::NoDecoder => "no decoder for this video's codec",
        }
    }
}

/// A decoder's standard error: its first distinct lines and the most
/// specific failure any line points to.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
struct Messages {
    first_lines: Vec<String>,
    failure: Option<Failure>,
}

impl Messages {
    /// Reads `stderr` to its end (so the child never blocks on a full
    /// pipe), keeping what the report needs.
    fn collect(stderr: impl Read, input: &str) -> Self {
        let mut messages = Self::default();
        for line in BufReader::new(stderr).lines() {
            let Ok(line) = line else { break };
            let line = tidy_message(&line, input);
            if line.is_empty() {
                continue;
            }
            messages.failure = messages.failure.max(Some(Failure::of(&line)));
            if messages.first_lines.len() < MAX_MESSAGE_LINES
                && !messages.first_lines.contains(&line)
            {
                messages.first_lines.push(line);
            }
        }
        messages
    }
}

/// `[h264 @ 0x55…] Invalid NAL unit` → `h264: Invalid NAL unit`, without
/// the `file:NAME: ` that FFmpeg puts before messages about the `input`
/// (the error names the file already).
fn tidy_message(line: &str, input: &str) -> String {
    let line = line.trim();
    let line = line
        .strip_prefix(input)
        .and_then(|rest| rest.strip_prefix(": "))
        .unwrap_or(line);
    let tidied = line
        .strip_prefix('[')
        .and_then(|rest| rest.split_once("] "))
        .and_then(|(tag, message)| {
            let (component, _address) = tag.split_once(" @ ")?;
            Some(if component == "NULL" {
                message.to_owned()
            } else {
                format!("{component}: {message}")
            })
        })
        .unwrap_or_else(|| line.to_owned());
    tidied.chars().take(MAX_MESSAGE_CHARS).collect()
}

/// A child process whose standard output we read and whose standard error
/// is collected on a thread; killed and reaped if dropped before
/// [`ChildProcess::finish`].
#[derive(Debug)]
struct ChildProcess {
    program: &'static str,
    child: Child,
    output: Option<BufReader<ChildStdout>>,
    messages: Option<JoinHandle<Messages>>,
    reaped: bool,
}

impl ChildProcess {
    /// Starts `program` with piped standard output and error.
    fn spawn(program: &'static str, arguments: &[OsString]) -> Result<Self> {
        let mut child = Command::new(program)
            .args(arguments)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|error| {
                if error.kind() == ErrorKind::NotFound {
                    anyhow!("{program} not found: {INSTALL_HINT}")
                } else {
                    anyhow!("cannot run {program}: {error}")
                }
            })?;
        let input = arguments
            .iter()
            .filter_map(|argument| argument.to_str())
            .find(|argument| argument.starts_with("file:"))
            .unwrap_or("")
            .to_owned();
        let messages = child
            .stderr
            .take()
            .map(|stderr| std::thread::spawn(move || Messages::collect(stderr, &input)));
        let output = child.stdout.take().map(BufReader::new);
        Ok(Self {
            program,
            child,
            output,
            messages,
            reaped: false,
        })
    }

    /// The child's standard output, until [`ChildProcess::finish`].
    fn output(&mut self) -> Result<&mut BufReader<ChildStdout>> {
        self.output
            .as_mut()
            .ok_or_else(|| anyhow!("{} has already exited", self.program))
    }

    /// Waits for the child to exit: its status and its messages.
    fn finish(&mut self) -> Result<(ExitStatus, Messages)> {
        // Closing our end of its output first: a child still writing ends
        // (broken pipe) instead of blocking forever.
        drop(self.output.take());
        let status = self
            .child
            .wait()
            .with_context(|| format!("cannot wait for {}", self.program))?;
        self.reaped = true;
        let messages = self
            .messages
            .take()
            .and_then(|handle| handle.join().ok())
            .unwrap_or_default();
        Ok((status, messages))
    }

    /// Waits for the child and turns its messages or a failed exit into an
    /// error about the video `name`.
    fn report(&mut self, name: &str) -> Result<()> {
        let (status, messages) = self.finish()?;
        if let Some(failure) = messages.failure {
            let text = messages.first_lines.join("; ");
            if text.contains("Unrecognized option 'fps_mode'") {
                bail!("{name}: this ffmpeg is too old (5.1 or newer needed): {INSTALL_HINT}");
            }
            bail!("{name}: {}: {text}", failure.describe());
        }
        if !status.success() {
            bail!("{name}: {} failed ({status})", self.program);
        }
        Ok(())
    }
}

impl Drop for ChildProcess {
    fn drop(&mut self) {
        if !self.reaped {
            // Stopped early (an error, or the caller stopped reading): end
            // the child and collect its exit so no zombie is left.
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn parses_stream_info() {
        let text =
            "codec_name=h264\ncodec_tag_string=avc1\nwidth=320\nheight=240\ntime_base=1/15360\n";
        assert_eq!(
            parse_stream_info(text).unwrap(),
            StreamInfo {
                width_px: 320,
                height_px: 240,
                time_base: (1, 15360)
            }
        );
    }

    #[test]
    fn refuses_unknown_codecs_and_missing_fields() {
        let error = |text: &str| format!("{:#}", parse_stream_info(text).unwrap_err());
        assert!(error("").contains("no video stream"));
        let unknown = error("codec_name=unknown\ncodec_tag_string=ZZZZ\nwidth=4\nheight=4\n");
        assert!(
            unknown.contains("unknown video codec") && unknown.contains("ZZZZ"),
            "{unknown}"
        );
        assert!(
            error("codec_name=h264\nwidth=0\nheight=4\ntime_base=1/30\n").contains("width"),
            "zero width"
        );
        assert!(
            error("codec_name=h264\nwidth=4\nheight=4\ntime_base=0/0\n").contains("time base"),
            "zero time base"
        );
        assert!(
            error("codec_name=h264\nwidth=100000\nheight=100000\ntime_base=1/30\n")
                .contains("larger than looming reads"),
            "absurd frame size"
        );
    }

    #[test]
    fn tidies_decoder_messages() {
        let input = "file:a.mp4";
        assert_eq!(
            tidy_message(
                "[h264 @ 0x5559075513] Invalid NAL unit size (653 > 409).\n",
                input
            ),
            "h264: Invalid NAL unit size (653 > 409)."
        );
        assert_eq!(
            tidy_message("[NULL @ 0x55] missing picture", input),
            "missing picture"
        );
        assert_eq!(
            tidy_message("file:a.mp4: Invalid data found", input),
            "Invalid data found"
        );
        assert_eq!(tidy_message("  plain message ", input), "plain message");
        assert_eq!(
            tidy_message(&"x".repeat(1000), input).len(),
            MAX_MESSAGE_CHARS,
            "long lines are cut"
        );
    }

    #[test]
    fn keeps_the_first_lines_and_the_most_specific_failure() {
        let stderr = "[h264 @ 0x1] Invalid NAL unit size\n\n[h264 @ 0x1] Invalid NAL unit size\n\
                      [h264 @ 0x1] a\n[h264 @ 0x1] b\n[h264 @ 0x1] c\n\
                      [mov @ 0x2] stream 0, offset 0x3da8f: partial file\n";
        let messages = Messages::collect(stderr.as_bytes(), "file:a.mp4");
        assert_eq!(
            messages.first_lines,
            [
                "h264: Invalid NAL unit size",
                "h264: a",
                "h264: b",
                "h264: c"
            ]
        );
        assert_eq!(messages.failure, Some(Failure::Truncated));
        let codec = Messages::collect(
            "Decoder (codec none) not found for input stream #0:0\n".as_bytes(),
            "",
        );
        assert_eq!(codec.failure, Some(Failure::NoDecoder));
        assert_eq!(
            Messages::collect("".as_bytes(), "").failure,
            None,
            "silence is success"
        );
    }

    /// A child dropped before it ends is killed and reaped: no process
    /// (not even a zombie) is left with its id.
    #[cfg(target_os = "linux")]
    #[test]
    fn dropped_children_are_killed_and_reaped() {
        let process = ChildProcess::spawn("sleep", &["30".into()]).unwrap();
        let proc_entry = std::path::PathBuf::from(format!("/proc/{}", process.child.id()));
        assert!(proc_entry.exists());
        drop(process);
        assert!(
            !proc_entry.exists(),
            "{} still exists",
            proc_entry.display()
        );
        let missing = ChildProcess::spawn("looming-no-such-program", &[]).unwrap_err();
        assert!(format!("{missing}").contains("install FFmpeg"));
    }

    #[test]
    fn input_is_always_a_file() {
        assert_eq!(
            input_argument(Path::new("-x.mp4")),
            OsString::from("file:-x.mp4")
        );
    }
}
