//! Frame sources: PNG and PGM files, and folders of them (sorted by file name).

use crate::error::{Result, VisionError};
use std::path::{Path, PathBuf};

/// An owned 8-bit grayscale frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GrayFrame {
    /// Row-major pixels, `width * height` bytes.
    pub data: Vec<u8>,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
}

impl GrayFrame {
    /// A view for [`crate::Localizer::process`].
    pub fn view(&self) -> crate::frame::GrayView<'_> {
        // A frame whose public fields were made inconsistent becomes an empty view (no blobs).
        crate::frame::GrayView::new(&self.data, self.width, self.height)
            .unwrap_or(crate::frame::GrayView::EMPTY)
    }
}

/// File extensions read as frames.
pub const FRAME_EXTENSIONS: [&str; 4] = ["png", "pgm", "pnm", "ppm"];

fn is_frame_file(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| FRAME_EXTENSIONS.iter().any(|x| x.eq_ignore_ascii_case(e)))
}

/// Expands files and folders into the list of frame files: a folder contributes its frame files
/// (not recursively) sorted by name; files are kept in the given order.
pub fn list_frames(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let rd = std::fs::read_dir(p).map_err(|source| VisionError::Io { path: p.clone(), source })?;
            let mut files: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && is_frame_file(f))
                .collect();
            files.sort();
            out.extend(files);
        } else if p.is_file() {
            out.push(p.clone());
        } else {
            return Err(VisionError::Image { path: p.clone(), reason: "no such file or folder".into() });
        }
    }
    Ok(out)
}

/// Decodes a PNG or PGM/PNM file to 8-bit gray (colour is converted with the usual luma weights).
pub fn load_gray(path: &Path) -> Result<GrayFrame> {
    let img = image::open(path)
        .map_err(|e| VisionError::Image { path: path.to_path_buf(), reason: e.to_string() })?;
    let g = img.into_luma8();
    let (w, h) = (g.width() as usize, g.height() as usize);
    Ok(GrayFrame { data: g.into_raw(), width: w, height: h })
}
