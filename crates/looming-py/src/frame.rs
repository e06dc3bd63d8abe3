//! A NumPy array as the vision chain's borrowed gray image.
//!
//! A frame is a 2-D `numpy.uint8` array indexed `[row, column]`, row 0 at
//! the top (`height × width` pixels, 0 = black). It is read in place,
//! without a copy, whenever its pixels within a row are adjacent (column
//! stride 1) and its rows go downwards in memory at least a row apart: a
//! C-contiguous array, and a crop such as `frame[10:230, 20:300]`, whose
//! row stride is passed on to [`GrayImage`]. Any other layout (a transposed
//! or column-subsampled view, negative or zero strides) is copied once
//! into a buffer that the caller keeps, so that a warm pipeline does not
//! allocate either way.

use looming_vision::{GrayImage, VisionError};
use numpy::{
    PyArray2, PyArrayDescrMethods, PyArrayMethods as _, PyReadonlyArray2, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// Checks that `frame` is a 2-D `numpy.uint8` array and borrows it for
/// reading: `TypeError` for anything that is not a `uint8` ndarray,
/// `ValueError` for another number of dimensions (a colour image must be
/// converted to gray first) or an array that is being written elsewhere.
pub fn borrow_frame<'py>(frame: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArray2<'py, u8>> {
    let py = frame.py();
    let Ok(untyped) = frame.cast::<PyUntypedArray>() else {
        let type_name = frame.get_type().name()?;
        return Err(PyTypeError::new_err(format!(
            "frame must be a 2-D numpy.uint8 array, got {type_name}"
        )));
    };
    let dtype = untyped.dtype();
    if !dtype.is_equiv_to(&numpy::dtype::<u8>(py)) {
        return Err(PyTypeError::new_err(format!(
            "frame must be a numpy.uint8 array (8-bit gray), got dtype {}; \
             convert it first, e.g. frame.astype(numpy.uint8)",
            dtype.str()?
        )));
    }
    if untyped.ndim() != 2 {
        return Err(PyValueError::new_err(format!(
            "frame must be a 2-D array (height × width, gray), got {} dimensions with shape {:?}",
            untyped.ndim(),
            untyped.shape()
        )));
    }
    let typed = frame.cast::<PyArray2<u8>>()?;
    typed
        .try_readonly()
        .map_err(|error| PyValueError::new_err(format!("frame cannot be read: {error}")))
}

/// How the pixels of a frame are laid out in memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// Rows `row_stride` bytes apart, pixels adjacent within a row: read in
    /// place.
    Rows {
        /// Bytes from one row to the next (≥ the width).
        row_stride: usize,
    },
    /// Anything else: copied.
    Other,
}

/// The layout of a `height × width` array with NumPy `strides` (bytes).
pub fn layout(width: usize, height: usize, strides: [isize; 2]) -> Layout {
    let [row_stride, column_stride] = strides;
    if width == 0 || height == 0 {
        // Nothing to read; GrayImage refuses the dimensions.
        return Layout::Rows { row_stride: width };
    }
    match usize::try_from(row_stride) {
        Ok(row_stride)
            if (column_stride == 1 || width == 1) && (row_stride >= width || height == 1) =>
        {
            Layout::Rows {
                row_stride: row_stride.max(width),
            }
        }
        _ => Layout::Other,
    }
}

/// The frame as a [`GrayImage`]: in place when its [`layout`] allows,
/// else copied into `scratch` (which keeps its capacity from call to call).
pub fn gray_image<'a>(
    frame: &'a PyReadonlyArray2<'_, u8>,
    scratch: &'a mut Vec<u8>,
) -> Result<GrayImage<'a>, VisionError> {
    let shape = frame.shape();
    let (height, width) = (shape[0], shape[1]);
    let strides = frame.strides();
    match layout(width, height, [strides[0], strides[1]]) {
        Layout::Rows { row_stride } => match frame.as_slice() {
            Ok(contiguous) => GrayImage::new(contiguous, width, height, width),
            Err(_) => GrayImage::new(strided_rows(frame, row_stride), width, height, row_stride),
        },
        Layout::Other => {
            scratch.clear();
            scratch.reserve(width * height);
            for row in frame.as_array().rows() {
                scratch.extend(row.iter());
            }
            GrayImage::new(scratch, width, height, width)
        }
    }
}

/// The bytes from a row-strided frame's first pixel to its last.
#[allow(unsafe_code)]
fn strided_rows<'a>(frame: &'a PyReadonlyArray2<'_, u8>, row_stride: usize) -> &'a [u8] {
    let shape = frame.shape();
    let (height, width) = (shape[0], shape[1]);
    // `layout` returned `Rows`: both dimensions are at least 1.
    let len = (height - 1) * row_stride + width;
    let first = frame.data().cast_const();
    // SAFETY: the array's strides are (row_stride, 1) with row_stride ≥
    // width (checked by `layout`), so its elements lie in the address range
    // [first, first + len), which is one range of the buffer the array
    // views (NumPy arrays view one buffer; the bytes between two rows of a
    // crop are pixels of the array it was cut from). `frame` is a
    // read-only borrow registered with rust-numpy's borrow checker, which
    // refuses writable borrows from Rust while it lives, and the returned
    // slice lives no longer than it.
    unsafe { std::slice::from_raw_parts(first, len) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contiguous_and_cropped_arrays_are_read_in_place() {
        assert_eq!(layout(320, 240, [320, 1]), Layout::Rows { row_stride: 320 });
        // frame[10:230, 20:300] of a 320-wide frame.
        assert_eq!(layout(280, 220, [320, 1]), Layout::Rows { row_stride: 320 });
        // One row: the row stride does not matter.
        assert_eq!(layout(5, 1, [0, 1]), Layout::Rows { row_stride: 5 });
    }

    #[test]
    fn transposed_subsampled_flipped_and_broadcast_arrays_are_copied() {
        assert_eq!(layout(240, 320, [1, 240]), Layout::Other); // frame.T
        assert_eq!(layout(160, 240, [320, 2]), Layout::Other); // frame[:, ::2]
        assert_eq!(layout(320, 240, [-320, 1]), Layout::Other); // frame[::-1]
        assert_eq!(layout(320, 240, [0, 1]), Layout::Other); // broadcast row
    }
}
