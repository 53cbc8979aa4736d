//! A borrowed 8-bit grayscale frame: the input of the localizer, so that a camera driver, a
//! decoder or the simulator's renderer can hand over its buffer without a copy.

use crate::error::{Result, VisionError};

/// A view of an 8-bit grayscale image, row-major; pixel (x, y) is `data[y * stride + x]` and has
/// its centre at u = x, v = y (the dataset's convention, `ground_truth.json` → `image`).
#[derive(Debug, Clone, Copy)]
pub struct GrayView<'a> {
    data: &'a [u8],
    width: usize,
    height: usize,
    stride: usize,
}

impl GrayView<'static> {
    /// A 0×0 frame.
    pub const EMPTY: GrayView<'static> = GrayView { data: &[], width: 0, height: 0, stride: 0 };
}

impl<'a> GrayView<'a> {
    /// A view of a tightly packed buffer (`stride == width`).
    pub fn new(data: &'a [u8], width: usize, height: usize) -> Result<Self> {
        Self::with_stride(data, width, height, width)
    }

    /// A view with a row stride of `stride` bytes (`stride >= width`).
    pub fn with_stride(data: &'a [u8], width: usize, height: usize, stride: usize) -> Result<Self> {
        let needed = if height == 0 { 0 } else { (height - 1) * stride + width };
        if stride < width || data.len() < needed {
            return Err(VisionError::FrameSize { width, height, stride, needed, got: data.len() });
        }
        Ok(GrayView { data, width, height, stride })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Row `y` (exactly `width` bytes). Panics when `y >= height`, like slice indexing.
    #[inline]
    pub fn row(&self, y: usize) -> &'a [u8] {
        let s = y * self.stride;
        &self.data[s..s + self.width]
    }

    /// The pixel at (x, y), or `None` outside the image.
    #[inline]
    pub fn get(&self, x: isize, y: isize) -> Option<u8> {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return None;
        }
        Some(self.data[y as usize * self.stride + x as usize])
    }
}
