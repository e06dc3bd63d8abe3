//! 8-bit grayscale images: a borrowed view and an owned, reusable buffer.
//!
//! Pixel `(x, y)` is at byte `y · stride + x`; `x` grows to the right and
//! `y` downwards, both in pixels, with `(0, 0)` the centre of the top-left
//! pixel.

use alloc::vec::Vec;

use crate::VisionError;

/// A borrowed 8-bit grayscale image: `&[u8]`, width, height and row stride.
///
/// # Examples
///
/// ```
/// use looming_vision::GrayImage;
///
/// let pixels = [0u8, 1, 2, 99, 3, 4, 5, 99]; // 3×2 with a stride of 4
/// let image = GrayImage::new(&pixels, 3, 2, 4)?;
/// assert_eq!(image.get(2, 1), Some(5));
/// assert_eq!(image.row(1), &[3, 4, 5]);
/// assert!(GrayImage::new(&pixels, 3, 3, 4).is_err()); // buffer too short
/// # Ok::<(), looming_vision::VisionError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GrayImage<'a> {
    data: &'a [u8],
    width: usize,
    height: usize,
    stride: usize,
}

impl<'a> GrayImage<'a> {
    /// A view of `data` as `width × height` pixels, rows `stride` bytes
    /// apart. Fails on a zero dimension, a stride below the width, or a
    /// buffer shorter than `(height − 1) · stride + width`.
    pub fn new(
        data: &'a [u8],
        width: usize,
        height: usize,
        stride: usize,
    ) -> Result<Self, VisionError> {
        if width == 0 || height == 0 || width.checked_mul(height).is_none() {
            return Err(VisionError::InvalidDimensions { width, height });
        }
        if stride < width {
            return Err(VisionError::InvalidStride { width, stride });
        }
        let needed = (height - 1)
            .checked_mul(stride)
            .and_then(|n| n.checked_add(width))
            .ok_or(VisionError::InvalidDimensions { width, height })?;
        if data.len() < needed {
            return Err(VisionError::BufferTooSmall {
                needed,
                len: data.len(),
            });
        }
        Ok(Self {
            data,
            width,
            height,
            stride,
        })
    }

    /// A view of a tightly packed buffer (`stride == width`).
    pub fn from_slice(data: &'a [u8], width: usize, height: usize) -> Result<Self, VisionError> {
        Self::new(data, width, height, width)
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Distance between the starts of two rows, in bytes.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// The underlying bytes (including any row padding).
    pub fn data(&self) -> &'a [u8] {
        self.data
    }

    /// Row `y` (exactly `width` pixels). Returns an empty slice for
    /// `y ≥ height`.
    pub fn row(&self, y: usize) -> &'a [u8] {
        if y >= self.height {
            return &[];
        }
        let start = y * self.stride;
        self.data.get(start..start + self.width).unwrap_or(&[])
    }

    /// Pixel `(x, y)`, or `None` outside the image.
    pub fn get(&self, x: usize, y: usize) -> Option<u8> {
        if x >= self.width {
            return None;
        }
        self.row(y).get(x).copied()
    }
}

/// An owned, tightly packed 8-bit grayscale image.
///
/// [`GrayBuffer::resize`] keeps the allocation when the size does not grow,
/// so a buffer reused frame after frame allocates only once.
///
/// # Examples
///
/// ```
/// use looming_vision::GrayBuffer;
///
/// let mut buffer = GrayBuffer::new(4, 3)?;
/// buffer.row_mut(1)[2] = 200;
/// assert_eq!(buffer.view().get(2, 1), Some(200));
/// buffer.resize(4, 3)?; // same size: nothing reallocated, contents kept
/// assert_eq!(buffer.view().get(2, 1), Some(200));
/// # Ok::<(), looming_vision::VisionError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct GrayBuffer {
    data: Vec<u8>,
    width: usize,
    height: usize,
}

impl GrayBuffer {
    /// A black `width × height` image.
    pub fn new(width: usize, height: usize) -> Result<Self, VisionError> {
        let mut buffer = Self::default();
        buffer.resize(width, height)?;
        Ok(buffer)
    }

    /// Takes ownership of a tightly packed `width × height` pixel vector.
    pub fn from_vec(data: Vec<u8>, width: usize, height: usize) -> Result<Self, VisionError> {
        GrayImage::from_slice(&data, width, height)?;
        let mut data = data;
        data.truncate(width * height);
        Ok(Self {
            data,
            width,
            height,
        })
    }

    /// A packed copy of `image`.
    pub fn from_image(image: GrayImage<'_>) -> Self {
        let mut buffer = Self::default();
        buffer.copy_from(image);
        buffer
    }

    /// Changes the size. When the size is unchanged the pixels are kept and
    /// nothing is allocated; otherwise the contents are unspecified (but
    /// initialised) and the allocation is reused when large enough.
    pub fn resize(&mut self, width: usize, height: usize) -> Result<(), VisionError> {
        let len = width
            .checked_mul(height)
            .filter(|&n| n > 0)
            .ok_or(VisionError::InvalidDimensions { width, height })?;
        if width != self.width || height != self.height {
            self.data.resize(len, 0);
            self.width = width;
            self.height = height;
        }
        Ok(())
    }

    /// Makes this buffer a packed copy of `image`, reusing the allocation:
    /// one copy of the whole frame when `image` is itself packed (the usual
    /// camera frame), row by row otherwise.
    pub fn copy_from(&mut self, image: GrayImage<'_>) {
        let (width, height) = (image.width(), image.height());
        if width == 0 {
            return;
        }
        if width != self.width || height != self.height {
            // A valid view has non-zero dimensions whose product fits.
            self.data.resize(width * height, 0);
            self.width = width;
            self.height = height;
        }
        if image.stride() == width
            && let Some(pixels) = image.data().get(..width * height)
            && pixels.len() == self.data.len()
        {
            self.data.copy_from_slice(pixels);
            return;
        }
        for (y, dst) in self.data.chunks_exact_mut(width).enumerate() {
            dst.copy_from_slice(image.row(y));
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// A borrowed view (stride = width).
    pub fn view(&self) -> GrayImage<'_> {
        GrayImage {
            data: &self.data,
            width: self.width,
            height: self.height,
            stride: self.width,
        }
    }

    /// All pixels, row after row.
    pub fn as_slice(&self) -> &[u8] {
        &self.data
    }

    /// All pixels, row after row, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// Row `y`, mutable (empty for `y ≥ height`).
    pub fn row_mut(&mut self, y: usize) -> &mut [u8] {
        if y >= self.height {
            return &mut [];
        }
        let start = y * self.width;
        let end = start + self.width;
        self.data.get_mut(start..end).unwrap_or(&mut [])
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_geometry() {
        let data = [0u8; 12];
        assert_eq!(
            GrayImage::new(&data, 0, 2, 4),
            Err(VisionError::InvalidDimensions {
                width: 0,
                height: 2
            })
        );
        assert_eq!(
            GrayImage::new(&data, 5, 2, 4),
            Err(VisionError::InvalidStride {
                width: 5,
                stride: 4
            })
        );
        assert_eq!(
            GrayImage::new(&data, 4, 4, 4),
            Err(VisionError::BufferTooSmall {
                needed: 16,
                len: 12
            })
        );
        // The last row needs only `width` bytes, not a whole stride.
        assert!(GrayImage::new(&data, 2, 3, 5).is_ok());
        assert!(GrayImage::new(&data, usize::MAX, usize::MAX, usize::MAX).is_err());
    }

    #[test]
    fn buffer_copies_strided_views_and_reuses_storage() {
        let data = [1u8, 2, 0, 3, 4, 0];
        let view = GrayImage::new(&data, 2, 2, 3).unwrap();
        let mut buffer = GrayBuffer::default();
        buffer.copy_from(view);
        assert_eq!(buffer.as_slice(), &[1, 2, 3, 4]);
        let pointer = buffer.as_slice().as_ptr();
        assert!(buffer.resize(2, 2).is_ok());
        assert_eq!(buffer.as_slice().as_ptr(), pointer);
        assert!(buffer.resize(0, 2).is_err());
        assert!(buffer.row_mut(5).is_empty());
    }
}
