//! Sequence directory: the frames `looming render` writes and
//! `looming divergence` reads.
//!
//! A folder of images (PNG or JPEG, any colour type or bit depth, read as
//! 8-bit gray) and `frames.csv`: a header row, then one row per frame in
//! time order, with columns `file` (image path, relative to the folder)
//! and `t` (s, strictly increasing). Extra columns are allowed; `height`
//! (m) and `divergence` (1/s), when present, are read as ground truth.
//! `looming render` writes `file,t,height,velocity,divergence,x,y,roll,pitch,yaw`
//! (and `imu.csv` beside it for a tilted flight or with `--imu`).
//!
//! Without `frames.csv`, a frame rate takes every `.png`, `.jpg` and
//! `.jpeg` file of the folder in file-name (byte) order — zero-pad the
//! numbers — at `t = index / fps`.
//!
//! [`SequenceFrames`] reads a sequence directory as a
//! [`crate::io::frames::FrameSource`], one image at a time.
//!
//! Every error names the file, and the `frames.csv` line when there is one.
//! A sequence is written whole or not at all: into a temporary folder next
//! to the destination, renamed into place at the end.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use image::ImageEncoder as _;

use crate::io::atomic::write_atomically;
use crate::io::cleanup::Registration;
use crate::io::csv_table::CsvTable;
use crate::io::frames::{Frame, FrameOrigin, FrameSource, FrameTruth};

/// Name of the index file in a sequence directory.
pub const FRAMES_CSV: &str = "frames.csv";

/// Image extensions taken when there is no `frames.csv` (case-insensitive).
const IMAGE_EXTENSIONS: [&str; 3] = ["png", "jpg", "jpeg"];

/// One frame of a sequence: where its image is, when it was taken, and
/// ground truth when the index has it.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameEntry {
    /// Path of the image file.
    pub path: PathBuf,
    /// Where the frame comes from, for error messages: `frames.csv line N`
    /// or the image's path.
    pub origin: String,
    /// Time stamp (s).
    pub t_s: f64,
    /// True height (m), from a `height` column.
    pub height_m: Option<f64>,
    /// True divergence (1/s), from a `divergence` column.
    pub divergence_per_s: Option<f64>,
}

/// The frames of a sequence directory, in time order (images not decoded).
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceIndex {
    /// The frames, at least one.
    pub frames: Vec<FrameEntry>,
}

/// Lists a sequence directory's frames: from `frames.csv`, or without it
/// every image at `fps` frames per second.
pub fn read_sequence_index(dir: &Path, fps: Option<f64>) -> Result<SequenceIndex> {
    read_sequence_index_with(dir, fps, false)
}

/// [`read_sequence_index`]; `allow_outside` accepts `frames.csv` entries
/// that leave the folder (an absolute path, or `..`), which are refused
/// otherwise.
pub fn read_sequence_index_with(
    dir: &Path,
    fps: Option<f64>,
    allow_outside: bool,
) -> Result<SequenceIndex> {
    let name = dir.display();
    let metadata = std::fs::metadata(dir).with_context(|| format!("cannot read {name}"))?;
    if !metadata.is_dir() {
        bail!("{name} is not a directory");
    }
    let csv_path = dir.join(FRAMES_CSV);
    if csv_path.exists() {
        return read_frames_csv(dir, &csv_path, allow_outside);
    }
    let Some(fps) = fps else {
        bail!(
            "{name} has no {FRAMES_CSV}: add one (columns file,t) or give --fps to take its images in file-name order"
        );
    };
    if !(fps.is_finite() && fps > 0.0) {
        bail!("--fps {fps} must be a finite number > 0");
    }
    let mut paths = Vec::new();
    for item in std::fs::read_dir(dir).with_context(|| format!("cannot list {name}"))? {
        let item = item.with_context(|| format!("cannot list {name}"))?;
        let path = item.path();
        let is_image = path
            .extension()
            .and_then(|extension| extension.to_str())
            .is_some_and(|extension| {
                IMAGE_EXTENSIONS.contains(&extension.to_ascii_lowercase().as_str())
            });
        if is_image && path.is_file() {
            paths.push(path);
        }
    }
    if paths.is_empty() {
        bail!("{name} has no {FRAMES_CSV} and no .png, .jpg or .jpeg images");
    }
    paths.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
    let frames = paths
        .into_iter()
        .enumerate()
        .map(|(index, path)| FrameEntry {
            origin: path.display().to_string(),
            path,
            t_s: index as f64 / fps,
            height_m: None,
            divergence_per_s: None,
        })
        .collect();
    Ok(SequenceIndex { frames })
}

/// Reads and checks `frames.csv`.
fn read_frames_csv(dir: &Path, csv_path: &Path, allow_outside: bool) -> Result<SequenceIndex> {
    let table = CsvTable::read(csv_path, &["file", "t"])?;
    let (file_column, t_column) = (table.required_column("file")?, table.required_column("t")?);
    let (height_column, divergence_column) = (table.column("height"), table.column("divergence"));
    let optional = |row, index: Option<usize>, column| -> Result<Option<f64>> {
        index.map_or(Ok(None), |index| table.number(row, index, column))
    };

    let mut frames: Vec<FrameEntry> = Vec::with_capacity(table.rows().len());
    for row in table.rows() {
        let file = table.text(row, file_column)?;
        if file.is_empty() {
            bail!("{}: column `file` is empty", table.at(row));
        }
        if !allow_outside && leaves_folder(Path::new(file)) {
            bail!(
                "{}: file {file:?} is outside the sequence folder (an absolute path or `..`): give --allow-outside to read it",
                table.at(row)
            );
        }
        let t_s = table.required_number(row, t_column, "t")?;
        table.check_increasing(row, frames.last().map(|previous| previous.t_s), t_s)?;
        frames.push(FrameEntry {
            path: dir.join(file),
            origin: format!("{} ({file})", table.at(row)),
            t_s,
            height_m: optional(row, height_column, "height")?,
            divergence_per_s: optional(row, divergence_column, "divergence")?,
        });
    }
    if frames.is_empty() {
        bail!("{}: no frames after the header", table.name());
    }
    Ok(SequenceIndex { frames })
}

/// Whether a relative image path leaves its folder: absolute, or with a
/// `..` component anywhere.
fn leaves_folder(file: &Path) -> bool {
    file.components().any(|component| {
        matches!(
            component,
            std::path::Component::ParentDir
                | std::path::Component::RootDir
                | std::path::Component::Prefix(_)
        )
    })
}

/// A decoded 8-bit gray frame, rows packed (stride = width).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GrayFrame {
    /// Gray values, row-major.
    pub data: Vec<u8>,
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
}

/// Most pixels of an image looming decodes (a frame or a texture):
/// 8192 × 8192. The size is read from the file's header and refused before
/// anything is decoded.
pub const MAX_IMAGE_PIXELS: usize = crate::io::frames::MAX_FRAME_PIXELS;

/// Most bytes the image decoder may allocate for one image (a 64-megapixel
/// 16-bit RGBA image needs 512 MiB).
const MAX_DECODE_BYTES: u64 = 512 << 20;

/// Decodes the image file `path` to 8-bit gray, refusing one larger than
/// [`MAX_IMAGE_PIXELS`] from its header, before decoding.
pub fn decode_gray(path: &Path) -> Result<image::GrayImage> {
    let name = path.display();
    let open =
        |limits: image::Limits| -> Result<image::ImageReader<std::io::BufReader<std::fs::File>>> {
            let mut reader = image::ImageReader::open(path)
                .with_context(|| format!("cannot open image {name}"))?
                .with_guessed_format()
                .with_context(|| format!("cannot read image {name}"))?;
            reader.limits(limits);
            Ok(reader)
        };
    // The header first, read without limits, for a message with the size.
    let (width, height) = open(image::Limits::no_limits())?
        .into_dimensions()
        .with_context(|| format!("cannot decode image {name}"))?;
    let pixels = u64::from(width) * u64::from(height);
    if pixels > MAX_IMAGE_PIXELS as u64 {
        bail!(
            "image {name} is {width}×{height} pixels, more than the limit of {MAX_IMAGE_PIXELS} pixels"
        );
    }
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_DECODE_BYTES);
    Ok(open(limits)?
        .decode()
        .with_context(|| format!("cannot decode image {name}"))?
        .into_luma8())
}

/// Decodes frames one by one and checks they all have the first one's size.
#[derive(Debug, Default)]
pub struct FrameLoader {
    size: Option<(usize, usize)>,
}

impl FrameLoader {
    /// Decodes the image of `entry` to 8-bit gray.
    pub fn load(&mut self, entry: &FrameEntry) -> Result<GrayFrame> {
        let origin = &entry.origin;
        let path = entry.path.display();
        let decoded = decode_gray(&entry.path).with_context(|| origin.clone())?;
        let (width, height) = (decoded.width() as usize, decoded.height() as usize);
        match self.size {
            None => self.size = Some((width, height)),
            Some((first_width, first_height)) if (first_width, first_height) != (width, height) => {
                bail!(
                    "{origin}: image {path} is {width}×{height} pixels, but the first frame is {first_width}×{first_height}"
                );
            }
            Some(_) => {}
        }
        if width == 0 || height == 0 {
            bail!("{origin}: image {path} is empty");
        }
        Ok(GrayFrame {
            data: decoded.into_raw(),
            width,
            height,
        })
    }
}

/// A sequence directory as a [`FrameSource`]: its index read up front,
/// images decoded one at a time.
#[derive(Debug)]
pub struct SequenceFrames {
    /// `frames.csv`, when the sequence has one.
    index_file: Option<PathBuf>,
    frames: Vec<FrameEntry>,
    loader: FrameLoader,
    next_index: usize,
    current: Option<GrayFrame>,
    has_truth: bool,
}

impl SequenceFrames {
    /// Reads the index of the sequence directory `dir` (see
    /// [`read_sequence_index`]); images are decoded as they are read.
    pub fn open(dir: &Path, fps: Option<f64>) -> Result<Self> {
        Self::open_with(dir, fps, false)
    }

    /// [`Self::open`], with `allow_outside` as in
    /// [`read_sequence_index_with`].
    pub fn open_with(dir: &Path, fps: Option<f64>, allow_outside: bool) -> Result<Self> {
        let index = read_sequence_index_with(dir, fps, allow_outside)?;
        let csv_path = dir.join(FRAMES_CSV);
        let has_truth = index
            .frames
            .iter()
            .any(|frame| frame.height_m.is_some() || frame.divergence_per_s.is_some());
        Ok(Self {
            index_file: csv_path.is_file().then_some(csv_path),
            frames: index.frames,
            loader: FrameLoader::default(),
            next_index: 0,
            current: None,
            has_truth,
        })
    }
}

impl FrameSource for SequenceFrames {
    fn next_frame(&mut self) -> Result<Option<Frame<'_>>> {
        let Some(entry) = self.frames.get(self.next_index) else {
            return Ok(None);
        };
        self.next_index += 1;
        let image = self.current.insert(self.loader.load(entry)?);
        Ok(Some(Frame {
            t_s: entry.t_s,
            pixels: &image.data,
            width_px: image.width,
            height_px: image.height,
            truth: FrameTruth {
                height_m: entry.height_m,
                divergence_per_s: entry.divergence_per_s,
            },
            origin: FrameOrigin::Entry(&entry.origin),
        }))
    }

    fn has_truth(&self) -> bool {
        self.has_truth
    }

    fn frame_count_hint(&self) -> Option<usize> {
        Some(self.frames.len())
    }

    fn input_files(&self) -> Vec<PathBuf> {
        self.index_file
            .iter()
            .cloned()
            .chain(self.frames.iter().map(|frame| frame.path.clone()))
            .collect()
    }
}

/// Ground truth of one rendered frame, a row of `frames.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthRow {
    /// Time (s).
    pub t_s: f64,
    /// Height Z (m).
    pub height_m: f64,
    /// Vertical velocity Vz (m/s, < 0 descending).
    pub velocity_mps: f64,
    /// Divergence Vz / Z (1/s, < 0 approaching).
    pub divergence_per_s: f64,
    /// Horizontal camera position (m).
    pub x_m: f64,
    /// Horizontal camera position (m).
    pub y_m: f64,
    /// Camera roll (rad, see `looming_sim::attitude`).
    pub roll_rad: f64,
    /// Camera pitch (rad).
    pub pitch_rad: f64,
    /// Camera yaw (rad).
    pub yaw_rad: f64,
}

/// The file `looming render` writes into every sequence it makes: the
/// names of the files it wrote, one per line. `render --force` replaces a
/// folder only when it has this file and nothing the file does not list.
pub const RENDER_MANIFEST: &str = ".looming-render";

/// Writes a sequence directory whole or not at all.
///
/// Frames go to a hidden temporary folder next to the destination;
/// [`SequenceWriter::finish`] writes `frames.csv` and the manifest
/// ([`RENDER_MANIFEST`]) and renames the folder into place. Dropped without
/// `finish`, or on Ctrl-C, the temporary folder is removed.
#[derive(Debug)]
pub struct SequenceWriter {
    destination: PathBuf,
    replace: bool,
    staging: tempfile::TempDir,
    csv: String,
    written: Vec<String>,
    _registration: Registration,
}

impl SequenceWriter {
    /// Prepares to write `destination`, which must not exist or be an
    /// empty folder — unless `replace`, when a folder that a previous
    /// `looming render` wrote (it has the manifest, and nothing else than
    /// what the manifest lists) is replaced, only once the new one is
    /// complete. Any other folder is refused.
    pub fn create(destination: &Path, replace: bool) -> Result<Self> {
        let name = destination.display();
        if let Ok(metadata) = std::fs::symlink_metadata(destination) {
            if !metadata.is_dir() {
                bail!("{name} exists and is not a directory");
            }
            let empty = std::fs::read_dir(destination)
                .with_context(|| format!("cannot list {name}"))?
                .next()
                .is_none();
            if !empty && !replace {
                bail!("{name} exists and is not empty (give --force to replace it)");
            }
            if !empty {
                check_rendered_folder(destination)?;
            }
        }
        let parent = crate::io::atomic::parent_folder(destination);
        let mut builder = tempfile::Builder::new();
        builder.prefix(".looming-sequence-");
        if let Some(permissions) = crate::io::atomic::new_folder_permissions() {
            builder.permissions(permissions);
        }
        let staging = builder.tempdir_in(parent).map_err(|error| {
            anyhow::anyhow!(
                "cannot write {name}: cannot create a folder in {}: {}",
                parent.display(),
                crate::io::atomic::plain(&error)
            )
        })?;
        let registration = Registration::new(staging.path());
        Ok(Self {
            destination: destination.to_path_buf(),
            replace,
            staging,
            csv: String::from("file,t,height,velocity,divergence,x,y,roll,pitch,yaw\n"),
            written: Vec::new(),
            _registration: registration,
        })
    }

    /// Encodes one gray frame as PNG under `file_name` and records its row.
    pub fn write_frame(
        &mut self,
        file_name: &str,
        gray: &[u8],
        width: usize,
        height: usize,
        truth: &TruthRow,
    ) -> Result<()> {
        let mut png = Vec::new();
        let (width_u32, height_u32) = (u32::try_from(width)?, u32::try_from(height)?);
        image::codecs::png::PngEncoder::new(&mut png)
            .write_image(gray, width_u32, height_u32, image::ExtendedColorType::L8)
            .with_context(|| format!("cannot encode {file_name}"))?;
        write_atomically(&self.staging.path().join(file_name), &png)?;
        self.written.push(file_name.to_owned());
        self.csv.push_str(&format!(
            "{file_name},{},{},{},{},{},{},{},{},{}\n",
            truth.t_s,
            truth.height_m,
            truth.velocity_mps,
            truth.divergence_per_s,
            truth.x_m,
            truth.y_m,
            truth.roll_rad,
            truth.pitch_rad,
            truth.yaw_rad
        ));
        Ok(())
    }

    /// Writes another file of the sequence (e.g. `imu.csv`) into the folder.
    pub fn write_file(&mut self, file_name: &str, contents: &[u8]) -> Result<()> {
        write_atomically(&self.staging.path().join(file_name), contents)?;
        self.written.push(file_name.to_owned());
        Ok(())
    }

    /// Writes `frames.csv` and moves the finished folder into place.
    pub fn finish(self) -> Result<()> {
        let name = self.destination.display();
        write_atomically(&self.staging.path().join(FRAMES_CSV), self.csv.as_bytes())?;
        let mut manifest = String::from(FRAMES_CSV);
        manifest.push('\n');
        for file in &self.written {
            manifest.push_str(file);
            manifest.push('\n');
        }
        write_atomically(
            &self.staging.path().join(RENDER_MANIFEST),
            manifest.as_bytes(),
        )?;
        let non_empty =
            std::fs::read_dir(&self.destination).is_ok_and(|mut listing| listing.next().is_some());
        if !(self.replace && non_empty) {
            // Renaming over an empty folder replaces it.
            return std::fs::rename(self.staging.path(), &self.destination)
                .with_context(|| format!("cannot write {name}"));
        }
        // Checked again: files may have appeared since `create`.
        check_rendered_folder(&self.destination)?;
        // Move the old folder aside, the new one in, then delete the old one
        // (dropping `aside`); put the old one back if the swap fails.
        let aside = tempfile::Builder::new()
            .prefix(".looming-replaced-")
            .tempdir_in(self.staging.path().parent().unwrap_or(Path::new(".")))
            .with_context(|| format!("cannot replace {name}"))?;
        let old = aside.path().join("old");
        std::fs::rename(&self.destination, &old)
            .with_context(|| format!("cannot replace {name}"))?;
        if let Err(error) = std::fs::rename(self.staging.path(), &self.destination) {
            let _ = std::fs::rename(&old, &self.destination);
            return Err(error).with_context(|| format!("cannot replace {name}"));
        }
        Ok(())
    }
}

/// Refuses to replace the non-empty folder `folder` unless a previous
/// `looming render` wrote everything in it (see [`RENDER_MANIFEST`]).
fn check_rendered_folder(folder: &Path) -> Result<()> {
    let name = folder.display();
    let manifest_path = folder.join(RENDER_MANIFEST);
    let Ok(manifest) = std::fs::read_to_string(&manifest_path) else {
        bail!(
            "{name} was not written by looming render (it has no {RENDER_MANIFEST}): --force only replaces a rendered sequence; delete the folder yourself or choose another"
        );
    };
    let listed: std::collections::HashSet<&str> = manifest.lines().collect();
    for item in std::fs::read_dir(folder).with_context(|| format!("cannot list {name}"))? {
        let item = item.with_context(|| format!("cannot list {name}"))?;
        let file_name = item.file_name();
        let file_name = file_name.to_string_lossy();
        if file_name != RENDER_MANIFEST && !listed.contains(file_name.as_ref()) {
            bail!(
                "{name} holds {file_name}, which looming render did not write: not replacing the folder (move that file out, or choose another folder)"
            );
        }
    }
    Ok(())
}

/// File name of frame `index` of `count`: `frame_00042.png`, zero-padded
/// (at least five digits) so that file-name order is time order.
pub fn frame_file_name(index: usize, count: usize) -> String {
    let digits = count.saturating_sub(1).to_string().len().max(5);
    format!("frame_{index:0digits$}.png")
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn write_png(path: &Path, width: u32, height: u32) {
        let image =
            image::GrayImage::from_fn(width, height, |x, y| image::Luma([(x * 7 + y * 3) as u8]));
        image.save(path).unwrap();
    }

    fn error_of(result: Result<impl std::fmt::Debug>) -> String {
        format!("{:#}", result.unwrap_err())
    }

    #[test]
    fn reads_frames_csv_with_truth_and_extra_columns() {
        let dir = tempfile::tempdir().unwrap();
        write_png(&dir.path().join("a.png"), 8, 6);
        write_png(&dir.path().join("b.png"), 8, 6);
        std::fs::write(
            dir.path().join(FRAMES_CSV),
            "note,file,t,height\nx,a.png,0.5,2\ny,b.png,0.6,\n",
        )
        .unwrap();
        let index = read_sequence_index(dir.path(), Some(99.0)).unwrap();
        assert_eq!(index.frames.len(), 2);
        assert_eq!(index.frames[1].t_s, 0.6);
        assert_eq!(index.frames[0].height_m, Some(2.0));
        assert_eq!(index.frames[1].height_m, None);
        let mut loader = FrameLoader::default();
        let frame = loader.load(&index.frames[0]).unwrap();
        assert_eq!((frame.width, frame.height, frame.data.len()), (8, 6, 48));
        assert_eq!(frame.data[9], 7 + 3);
    }

    #[test]
    fn takes_images_in_name_order_at_a_frame_rate() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["b.PNG", "a.png", "c.jpg"] {
            let image = image::RgbImage::from_pixel(4, 4, image::Rgb([200, 100, 0]));
            image
                .save_with_format(
                    dir.path().join(name),
                    if name.ends_with("jpg") {
                        image::ImageFormat::Jpeg
                    } else {
                        image::ImageFormat::Png
                    },
                )
                .unwrap();
        }
        std::fs::write(dir.path().join("notes.txt"), "not an image").unwrap();
        let index = read_sequence_index(dir.path(), Some(10.0)).unwrap();
        let names: Vec<_> = index
            .frames
            .iter()
            .map(|f| f.path.file_name().unwrap().to_owned())
            .collect();
        assert_eq!(names, ["a.png", "b.PNG", "c.jpg"]);
        assert!((index.frames[2].t_s - 0.2).abs() < 1e-12);
        let mut loader = FrameLoader::default();
        for frame in &index.frames {
            assert_eq!(loader.load(frame).unwrap().data.len(), 16);
        }
    }

    #[test]
    fn errors_name_the_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join(FRAMES_CSV);
        let error = error_of(read_sequence_index(dir.path(), None));
        assert!(
            error.contains("no frames.csv") && error.contains("--fps"),
            "{error}"
        );
        let error = error_of(read_sequence_index(dir.path(), Some(30.0)));
        assert!(error.contains("no .png"), "{error}");
        std::fs::write(&csv, "file,t\na.png,0\nb.png,zero\n").unwrap();
        let error = error_of(read_sequence_index(dir.path(), None));
        assert!(
            error.contains("frames.csv line 3") && error.contains("\"zero\""),
            "{error}"
        );
        std::fs::write(&csv, "file,t\na.png,0\nb.png,0\n").unwrap();
        let error = error_of(read_sequence_index(dir.path(), None));
        assert!(
            error.contains("frames.csv line 3") && error.contains("does not increase"),
            "{error}"
        );
        std::fs::write(&csv, "file,time\na.png,0\n").unwrap();
        let error = error_of(read_sequence_index(dir.path(), None));
        assert!(error.contains("missing column `t`"), "{error}");
        std::fs::write(&csv, "file,t\n").unwrap();
        let error = error_of(read_sequence_index(dir.path(), None));
        assert!(error.contains("no frames"), "{error}");

        write_png(&dir.path().join("a.png"), 8, 6);
        write_png(&dir.path().join("c.png"), 6, 8);
        std::fs::write(dir.path().join("d.png"), b"\x89PNG broken").unwrap();
        std::fs::write(&csv, "file,t\na.png,0\nb.png,1\nc.png,2\nd.png,3\n").unwrap();
        let index = read_sequence_index(dir.path(), None).unwrap();
        let mut loader = FrameLoader::default();
        loader.load(&index.frames[0]).unwrap();
        let error = error_of(loader.load(&index.frames[1]));
        assert!(
            error.contains("line 3 (b.png)") && error.contains("cannot open"),
            "{error}"
        );
        let error = error_of(loader.load(&index.frames[2]));
        assert!(
            error.contains("line 4 (c.png)") && error.contains("6×8"),
            "{error}"
        );
        let error = error_of(loader.load(&index.frames[3]));
        assert!(
            error.contains("line 5 (d.png)") && error.contains("cannot"),
            "{error}"
        );
    }

    #[test]
    fn writer_is_whole_or_nothing_and_refuses_to_clobber() {
        let parent = tempfile::tempdir().unwrap();
        let destination = parent.path().join("sequence");
        let truth = TruthRow {
            t_s: 0.0,
            height_m: 1.0,
            velocity_mps: -0.1,
            divergence_per_s: -0.1,
            x_m: 0.0,
            y_m: 0.0,
            roll_rad: 0.0,
            pitch_rad: 0.0,
            yaw_rad: 0.0,
        };
        {
            let mut writer = SequenceWriter::create(&destination, false).unwrap();
            writer
                .write_frame("frame_00000.png", &[7; 12], 4, 3, &truth)
                .unwrap();
            // Dropped without finishing: nothing appears.
        }
        assert!(!destination.exists());
        assert_eq!(std::fs::read_dir(parent.path()).unwrap().count(), 0);
        let mut writer = SequenceWriter::create(&destination, false).unwrap();
        writer
            .write_frame("frame_00000.png", &[7; 12], 4, 3, &truth)
            .unwrap();
        writer.write_file("imu.csv", b"t\n0\n").unwrap();
        writer.finish().unwrap();
        assert_eq!(
            std::fs::read(destination.join("imu.csv")).unwrap(),
            b"t\n0\n"
        );
        let index = read_sequence_index(&destination, None).unwrap();
        assert_eq!(index.frames[0].divergence_per_s, Some(-0.1));
        let error = error_of(SequenceWriter::create(&destination, false));
        assert!(
            error.contains("not empty") && error.contains("--force"),
            "{error}"
        );
        let mut writer = SequenceWriter::create(&destination, true).unwrap();
        writer
            .write_frame("frame_00000.png", &[9; 12], 4, 3, &truth)
            .unwrap();
        writer.finish().unwrap();
        let frame = FrameLoader::default()
            .load(&read_sequence_index(&destination, None).unwrap().frames[0])
            .unwrap();
        assert_eq!(frame.data, vec![9; 12]);
        // Only the sequence is left in the parent folder.
        assert_eq!(std::fs::read_dir(parent.path()).unwrap().count(), 1);
    }

    #[test]
    fn frame_names_sort_in_time_order() {
        assert_eq!(frame_file_name(3, 10), "frame_00003.png");
        assert_eq!(frame_file_name(3, 1_000_000), "frame_000003.png");
    }
}
