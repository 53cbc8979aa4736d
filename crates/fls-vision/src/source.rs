//! Frame sources: where the localizer's frames come from.
//!
//! [`FrameSource`] is the one interface: [`FileSource`] reads PNG and PGM files and folders of
//! them (sorted by file name); [`crate::v4l2`] captures from a Linux V4L2 camera (cargo feature
//! `v4l2`); tests and the simulator can implement it on anything that has 8-bit gray pixels.

use crate::error::{Result, VisionError};
use crate::frame::GrayView;
use std::path::{Path, PathBuf};

/// One frame handed out by a [`FrameSource`], borrowed from the source's buffer until the next
/// call.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// The pixels.
    pub view: GrayView<'a>,
    /// When the frame was captured, s, on the source's own monotonic clock (differences are
    /// meaningful, the epoch is not); `None` when the source does not know (files).
    pub timestamp_s: Option<f64>,
    /// What the frame is called in outputs: the file's path as given, or `DEVICE#N` for the N-th
    /// (0-based) frame of a camera.
    pub name: &'a str,
}

/// A stream of 8-bit grayscale frames.
pub trait FrameSource {
    /// The next frame; `Ok(None)` at the end of a finite source (a camera never ends, it fails).
    ///
    /// # Errors
    /// The source's errors (an undecodable file, a camera that stopped delivering), naming the
    /// file or device.
    fn next_frame(&mut self) -> Result<Option<Frame<'_>>>;
}

impl<S: FrameSource + ?Sized> FrameSource for Box<S> {
    fn next_frame(&mut self) -> Result<Option<Frame<'_>>> {
        (**self).next_frame()
    }
}

/// Frames from PNG/PGM files, in the order of [`list_frames`] (folders sorted by name), decoded one
/// at a time as they are asked for.
#[derive(Debug, Clone)]
pub struct FileSource {
    files: Vec<PathBuf>,
    next: usize,
    current: Option<(GrayFrame, String)>,
}

impl FileSource {
    /// A source over files and folders (expanded by [`list_frames`]).
    ///
    /// # Errors
    /// [`list_frames`]'s: a path that is neither a file nor a folder, an unreadable folder.
    pub fn open(inputs: &[PathBuf]) -> Result<Self> {
        Ok(Self::from_files(list_frames(inputs)?))
    }

    /// A source over exactly these files, in this order.
    pub fn from_files(files: Vec<PathBuf>) -> Self {
        FileSource { files, next: 0, current: None }
    }

    /// The files, in the order they are read.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }
}

impl FrameSource for FileSource {
    fn next_frame(&mut self) -> Result<Option<Frame<'_>>> {
        let Some(path) = self.files.get(self.next) else { return Ok(None) };
        self.next += 1;
        let frame = load_gray(path)?;
        let (frame, name) = self.current.insert((frame, path.display().to_string()));
        Ok(Some(Frame { view: frame.view(), timestamp_s: None, name }))
    }
}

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
    /// An owned copy of a view (rows packed tightly), e.g. to keep a camera frame past the
    /// source's next call.
    pub fn from_view(view: &GrayView<'_>) -> Self {
        let (width, height) = (view.width(), view.height());
        let mut data = Vec::with_capacity(width * height);
        for y in 0..height {
            data.extend_from_slice(view.row(y));
        }
        GrayFrame { data, width, height }
    }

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

/// The largest frame side [`load_gray`] decodes, pixels (camera frames are 640 × 480 to 1280 × 800).
pub const MAX_FRAME_SIDE_PX: u32 = 8192;

/// Decodes a PNG or PGM/PNM file to 8-bit gray (colour is converted with the usual luma weights);
/// a frame larger than [`MAX_FRAME_SIDE_PX`] a side (or one that only declares it) is refused before
/// it is decoded.
pub fn load_gray(path: &Path) -> Result<GrayFrame> {
    let image_err =
        |e: &dyn std::fmt::Display| VisionError::Image { path: path.to_path_buf(), reason: e.to_string() };
    let reader =
        image::ImageReader::open(path).and_then(|r| r.with_guessed_format()).map_err(|e| image_err(&e))?;
    decode_limited(reader, path)
}

/// [`load_gray`] of a frame file's bytes held in memory (the same limits and conversion); `what`
/// names it in errors.
///
/// # Errors
/// [`VisionError::Image`] for bytes that are not a PNG or PGM/PNM frame, or one over the limits.
pub fn decode_gray(bytes: &[u8], what: &Path) -> Result<GrayFrame> {
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| VisionError::Image { path: what.to_path_buf(), reason: e.to_string() })?;
    decode_limited(reader, what)
}

/// Decodes with the frame limits set, so that a header declaring a huge frame is refused before
/// anything is allocated for it.
fn decode_limited<R: std::io::BufRead + std::io::Seek>(
    mut reader: image::ImageReader<R>,
    what: &Path,
) -> Result<GrayFrame> {
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_FRAME_SIDE_PX);
    limits.max_image_height = Some(MAX_FRAME_SIDE_PX);
    limits.max_alloc = Some(256 * 1024 * 1024);
    reader.limits(limits);
    let img = reader
        .decode()
        .map_err(|e| VisionError::Image { path: what.to_path_buf(), reason: e.to_string() })?;
    let g = img.into_luma8();
    let (w, h) = (g.width() as usize, g.height() as usize);
    Ok(GrayFrame { data: g.into_raw(), width: w, height: h })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixtures() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
    }

    fn names(source: &mut FileSource) -> Result<Vec<String>> {
        let mut out = Vec::new();
        while let Some(f) = source.next_frame()? {
            assert_eq!((f.view.width(), f.view.height()), (640, 480));
            out.push(Path::new(f.name).file_name().unwrap().to_string_lossy().into_owned());
        }
        Ok(out)
    }

    #[test]
    fn file_source_reads_a_folder_in_name_order_then_ends() {
        // A folder's directory order is the file system's; the source must sort by name.
        let mut s = FileSource::open(&[fixtures().join("frames")]).unwrap();
        let got = names(&mut s).unwrap();
        let mut sorted = got.clone();
        sorted.sort();
        assert_eq!(got, sorted);
        assert_eq!(got.len(), 14);
        assert_eq!(got[0], "frame_0000.png");
        assert_eq!(got[13], "frame_0123.png");
        assert!(s.next_frame().unwrap().is_none(), "a finite source stays ended");
    }

    #[test]
    fn from_view_packs_strided_rows() {
        let data = [1, 2, 0, 3, 4, 0];
        let v = GrayView::with_stride(&data, 2, 2, 3).unwrap();
        assert_eq!(GrayFrame::from_view(&v), GrayFrame { data: vec![1, 2, 3, 4], width: 2, height: 2 });
    }

    #[test]
    fn file_source_keeps_the_order_of_files_given_and_has_no_timestamps() {
        let f = fixtures().join("frames");
        let mut s = FileSource::open(&[f.join("frame_0003.png"), fixtures().join("frame_0000.pgm")]).unwrap();
        let first = s.next_frame().unwrap().unwrap();
        assert!(first.name.ends_with("frame_0003.png") && first.timestamp_s.is_none());
        assert!(s.next_frame().unwrap().unwrap().name.ends_with("frame_0000.pgm"));
    }

    #[test]
    fn file_source_errors_name_the_file() {
        let dir = std::env::temp_dir().join(format!("fls-vision-source-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("b_broken.png");
        std::fs::write(&bad, b"not a png").unwrap();
        std::fs::copy(fixtures().join("frames/frame_0000.png"), dir.join("a_good.png")).unwrap();
        let mut s = FileSource::open(std::slice::from_ref(&dir)).unwrap();
        assert!(s.next_frame().unwrap().unwrap().name.ends_with("a_good.png"));
        let e = s.next_frame().unwrap_err();
        assert!(e.to_string().contains("b_broken.png"), "{e}");
        assert!(e.is_bad_input());
        let missing = dir.join("missing.png");
        let e = FileSource::open(&[missing]).unwrap_err();
        assert!(e.to_string().contains("missing.png"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn decode_gray_decodes_as_load_gray_and_refuses_a_declared_giant() {
        let path = fixtures().join("frame_0000.pgm");
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(decode_gray(&bytes, &path).unwrap(), load_gray(&path).unwrap());
        // A 100 000 × 100 000 frame declared in 20 bytes is refused from its header.
        let giant = b"P5\n100000 100000\n255\n\0";
        let e = decode_gray(giant, Path::new("giant.pgm")).unwrap_err();
        assert!(e.to_string().contains("giant.pgm"), "{e}");
    }
}
