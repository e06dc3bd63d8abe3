//! A sequence folder's `frames.csv` (the index `looming divergence` and
//! `render`'s output use) with the bytes as its text, beside two real
//! image files `a.png` and `b.png`: the index reader (names, times, paths
//! inside the folder, the truth columns) and then the frame source over
//! it, which decodes the frames it names.

use looming::io::frames;
use looming::io::sequence::read_sequence_index;

/// A 64×48 gray PNG (a rendered ground patch) the index's rows can name.
const FRAME_PNG: &[u8] = include_bytes!("../../../fuzz/seeds/sequence_image/frame.png");

/// Runs one input (see the module doc).
pub fn run(data: &[u8]) {
    let Ok(dir) = tempfile::tempdir() else { return };
    let seq = dir.path().join("seq");
    let written = std::fs::create_dir(&seq)
        .and_then(|()| std::fs::write(seq.join("a.png"), FRAME_PNG))
        .and_then(|()| std::fs::write(seq.join("b.png"), FRAME_PNG))
        .and_then(|()| std::fs::write(seq.join("frames.csv"), data));
    if written.is_err() {
        return;
    }
    if read_sequence_index(&seq, None).is_err() {
        return;
    }
    let Ok(mut source) = frames::open(&seq, None) else {
        return;
    };
    // At most a few frames: the index may repeat a file many times.
    for _ in 0..4 {
        match source.next_frame() {
            Ok(Some(_)) => {}
            Ok(None) | Err(_) => break,
        }
    }
}
