//! A Linux V4L2 camera as a [`FrameSource`]: the real drone's downward camera.
//!
//! [`V4l2Source`] (cargo feature `v4l2`, on the `linuxvideo` crate, pure Rust: it makes the
//! ioctls, this crate stays free of `unsafe`) opens `/dev/videoN`, checks that it is a capture
//! device with streaming I/O, negotiates a grayscale pixel format, the size and the frame rate,
//! and streams through memory-mapped buffers. Each frame's luma bytes are copied into the source's
//! own buffer (≈ 0.3 MB at 640×480, a few tens of µs), because the driver's buffer must be handed
//! back before the localizer runs.
//!
//! **Formats**, in order of preference ([`PREFERRED_FOURCCS`]): `GREY` (8-bit luma, what a mono
//! global-shutter sensor such as the reference's OV9281 gives; UVC's `Y800`/`Y8` arrive as
//! `GREY`), then `YUYV` and `UYVY` (packed 4:2:2, whose Y bytes are the gray image). Anything else
//! (MJPG, Bayer, 10-bit packed) is refused with an error listing what the device offers.
//!
//! **Size**: the camera config's intrinsics are calibrated for one image size, so a driver that
//! answers with another size is an error, not a silent rescale.
//!
//! **Timestamps**: `linuxvideo` 0.3 does not expose the driver's buffer timestamp, so a frame's
//! time is when it was dequeued (monotonic), at most one frame period plus the wait granularity
//! ([`WAIT_POLL`]) after the exposure.
//!
//! The format choice and the luma copy are plain functions ([`choose_fourcc`], [`copy_luma`]),
//! compiled and tested without the feature.

use crate::error::{Result, VisionError};
#[cfg(feature = "v4l2")]
use crate::source::{Frame, FrameSource};
#[cfg(feature = "v4l2")]
use crate::GrayView;
#[cfg(feature = "v4l2")]
use std::path::{Path, PathBuf};
use std::time::Duration;

/// V4L2's 8-bit greyscale fourcc.
pub const FOURCC_GREY: [u8; 4] = *b"GREY";
/// Packed 4:2:2, Y0 U Y1 V.
pub const FOURCC_YUYV: [u8; 4] = *b"YUYV";
/// Packed 4:2:2, U Y0 V Y1.
pub const FOURCC_UYVY: [u8; 4] = *b"UYVY";
/// The accepted formats, best first: 8-bit luma names (V4L2's `GREY`; `Y800` and `Y8` as some
/// drivers spell it), then the packed 4:2:2 formats whose Y bytes are taken.
pub const PREFERRED_FOURCCS: [[u8; 4]; 5] = [FOURCC_GREY, *b"Y800", *b"Y8  ", FOURCC_YUYV, FOURCC_UYVY];

/// How often a frame wait looks for a filled buffer. 0.5 ms: small against the 8.3 ms frame
/// period at 120 Hz, and waiting in steps (not in a blocking dequeue) lets a stalled camera time
/// out instead of hanging the loop.
pub const WAIT_POLL: Duration = Duration::from_micros(500);

/// Where the luma bytes are in a pixel format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LumaLayout {
    /// One byte per pixel, the luma.
    Gray8,
    /// Two bytes per pixel, luma first (`YUYV`).
    LumaFirst422,
    /// Two bytes per pixel, luma second (`UYVY`).
    LumaSecond422,
}

impl LumaLayout {
    /// The layout of an accepted fourcc, `None` for any other.
    pub fn from_fourcc(fourcc: [u8; 4]) -> Option<Self> {
        match &fourcc {
            b"GREY" | b"Y800" | b"Y8  " => Some(LumaLayout::Gray8),
            b"YUYV" => Some(LumaLayout::LumaFirst422),
            b"UYVY" => Some(LumaLayout::LumaSecond422),
            _ => None,
        }
    }

    /// Bytes per pixel.
    pub fn bytes_per_pixel(self) -> usize {
        match self {
            LumaLayout::Gray8 => 1,
            LumaLayout::LumaFirst422 | LumaLayout::LumaSecond422 => 2,
        }
    }
}

/// A fourcc as text (`"YUYV"`; unprintable bytes as `?`).
pub fn fourcc_text(fourcc: [u8; 4]) -> String {
    fourcc.iter().map(|&b| if b.is_ascii_graphic() || b == b' ' { b as char } else { '?' }).collect()
}

/// The best accepted format among those a device offers (in [`PREFERRED_FOURCCS`] order), or
/// `None` when it offers none of them.
pub fn choose_fourcc(offered: &[[u8; 4]]) -> Option<[u8; 4]> {
    PREFERRED_FOURCCS.iter().copied().find(|f| offered.contains(f))
}

/// Copies the luma of a `width`×`height` image with rows `stride_bytes` apart from `src` into
/// `dst` (tightly packed, `width * height` bytes; `dst` is reused). `false` when `src` is too short
/// for the declared size (a truncated buffer).
pub fn copy_luma(
    layout: LumaLayout,
    src: &[u8],
    width: usize,
    height: usize,
    stride_bytes: usize,
    dst: &mut Vec<u8>,
) -> bool {
    let row_bytes = width * layout.bytes_per_pixel();
    let needed = if height == 0 { 0 } else { (height - 1) * stride_bytes + row_bytes };
    if stride_bytes < row_bytes || src.len() < needed {
        return false;
    }
    dst.clear();
    dst.reserve(width * height);
    for y in 0..height {
        let row = &src[y * stride_bytes..y * stride_bytes + row_bytes];
        match layout {
            LumaLayout::Gray8 => dst.extend_from_slice(row),
            LumaLayout::LumaFirst422 => dst.extend(row.iter().step_by(2)),
            LumaLayout::LumaSecond422 => dst.extend(row.iter().skip(1).step_by(2)),
        }
    }
    true
}

/// What to ask the camera for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaptureParams {
    /// Image width, pixels. Default 640 (the reference cameras' calibrated size, DESIGN §5).
    pub width_px: u32,
    /// Image height, pixels. Default 480.
    pub height_px: u32,
    /// Frame rate, Hz. Default 120 (paper §2, DESIGN §5). A driver that cannot set the rate keeps
    /// its own ([`V4l2Source::rate_hz`] says which).
    pub rate_hz: f64,
    /// Longest wait for a frame before the source fails, s. Default 1.0, the reference
    /// controller's position-loss failsafe (DESIGN §5): a camera silent that long has lost the
    /// flight anyway.
    pub frame_timeout_s: f64,
}

impl Default for CaptureParams {
    fn default() -> Self {
        CaptureParams { width_px: 640, height_px: 480, rate_hz: 120.0, frame_timeout_s: 1.0 }
    }
}

impl CaptureParams {
    /// Checks every field's bounds; the error names the field and the value.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &'static str, value: String, reason: &str| {
            Err(VisionError::InvalidSetting { field, value, reason: reason.into() })
        };
        if !(1..=16384).contains(&self.width_px) {
            return bad("width_px", self.width_px.to_string(), "must be 1..=16384");
        }
        if !(1..=16384).contains(&self.height_px) {
            return bad("height_px", self.height_px.to_string(), "must be 1..=16384");
        }
        if !(self.rate_hz > 0.0 && self.rate_hz <= 10_000.0) {
            return bad("rate_hz", self.rate_hz.to_string(), "must be > 0 and <= 10000");
        }
        if !(self.frame_timeout_s > 0.0 && self.frame_timeout_s.is_finite()) {
            return bad("frame_timeout_s", self.frame_timeout_s.to_string(), "must be finite and > 0");
        }
        Ok(())
    }
}

/// A V4L2 capture device streaming 8-bit gray frames.
#[cfg(feature = "v4l2")]
pub struct V4l2Source {
    device: PathBuf,
    stream: linuxvideo::stream::ReadStream,
    layout: LumaLayout,
    fourcc: [u8; 4],
    width: usize,
    height: usize,
    stride_bytes: usize,
    rate_hz: Option<f64>,
    timeout: Duration,
    buffer: Vec<u8>,
    name: String,
    started: std::time::Instant,
    sequence: u64,
    corrupt_frames: u64,
}

#[cfg(feature = "v4l2")]
impl std::fmt::Debug for V4l2Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("V4l2Source")
            .field("device", &self.device)
            .field("format", &fourcc_text(self.fourcc))
            .field("width", &self.width)
            .field("height", &self.height)
            .field("rate_hz", &self.rate_hz)
            .finish_non_exhaustive()
    }
}

#[cfg(feature = "v4l2")]
fn camera_err(device: &Path, reason: impl Into<String>) -> VisionError {
    VisionError::Camera { device: device.to_path_buf(), reason: reason.into() }
}

/// Opens `path` and checks that it is a single-planar V4L2 capture device with streaming I/O.
#[cfg(feature = "v4l2")]
fn open_capture_device(path: &Path) -> Result<linuxvideo::Device> {
    use linuxvideo::{CapabilityFlags, Device};
    let dev = Device::open(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            return VisionError::NoSuchCamera { device: path.to_path_buf() };
        }
        camera_err(
            path,
            match e.kind() {
                std::io::ErrorKind::PermissionDenied => {
                    "permission denied (is the user in the `video` group?)".to_string()
                }
                _ if e.raw_os_error() == Some(ENOTTY) => "not a V4L2 device".to_string(),
                _ => format!("cannot open: {e}"),
            },
        )
    })?;
    let caps = dev
        .capabilities()
        .map_err(|e| camera_err(path, format!("querying capabilities: {e}")))?
        .device_capabilities();
    if !caps.contains(CapabilityFlags::VIDEO_CAPTURE) {
        let why = if caps.contains(CapabilityFlags::VIDEO_CAPTURE_MPLANE) {
            "a multi-planar capture device, which is not supported (use the single-planar node)"
        } else {
            "not a video capture device"
        };
        return Err(camera_err(path, why));
    }
    if !caps.contains(CapabilityFlags::STREAMING) {
        return Err(camera_err(path, "the device has no streaming I/O"));
    }
    Ok(dev)
}

/// The formats a device offers, for messages: `GREY, YUYV`, or `none`.
#[cfg(feature = "v4l2")]
fn formats_text(offered: &[[u8; 4]]) -> String {
    if offered.is_empty() {
        "none".to_string()
    } else {
        offered.iter().map(|f| fourcc_text(*f)).collect::<Vec<_>>().join(", ")
    }
}

/// Linux's ENOTTY: the ioctl is not for this kind of file (not a V4L2 node).
#[cfg(feature = "v4l2")]
const ENOTTY: i32 = 25;

#[cfg(feature = "v4l2")]
impl V4l2Source {
    /// Opens `device` (e.g. `/dev/video0`) and starts streaming in the best accepted format at
    /// the requested size and rate.
    ///
    /// # Errors
    /// [`VisionError::InvalidSetting`] for bad `params`; [`VisionError::Camera`], naming the
    /// device, when it is missing, not accessible, not a V4L2 capture device with streaming I/O,
    /// offers no accepted format (the error lists the ones it offers), or refuses the size.
    pub fn open(device: impl AsRef<Path>, params: &CaptureParams) -> Result<Self> {
        use linuxvideo::format::{PixFormat, PixelFormat};
        use linuxvideo::{BufType, Fract};

        params.validate()?;
        let path = device.as_ref();
        let dev = open_capture_device(path)?;
        let offered: Vec<[u8; 4]> = dev
            .formats(BufType::VIDEO_CAPTURE)
            .map(|f| f.map(|f| f.pixel_format().as_fourcc()))
            .collect::<std::io::Result<_>>()
            .map_err(|e| camera_err(path, format!("listing formats: {e}")))?;
        let offered_text = || formats_text(&offered);
        let fourcc = choose_fourcc(&offered).ok_or_else(|| {
            camera_err(
                path,
                format!(
                    "no grayscale format: the device offers {}; fls needs GREY (Y8) or YUYV/UYVY",
                    offered_text()
                ),
            )
        })?;
        let layout = LumaLayout::from_fourcc(fourcc).unwrap_or(LumaLayout::Gray8);
        let want = PixFormat::new(params.width_px, params.height_px, PixelFormat::from_fourcc(fourcc));
        let capture = dev.video_capture(want).map_err(|e| {
            camera_err(
                path,
                format!(
                    "format {} {}x{} refused: {e}",
                    fourcc_text(fourcc),
                    params.width_px,
                    params.height_px
                ),
            )
        })?;
        let got = capture.format();
        let (got_fourcc, got_w, got_h, got_stride) =
            (got.pixel_format().as_fourcc(), got.width(), got.height(), got.bytes_per_line());
        if got_fourcc != fourcc {
            return Err(camera_err(
                path,
                format!(
                    "asked for {}, the driver chose {} (offered: {})",
                    fourcc_text(fourcc),
                    fourcc_text(got_fourcc),
                    offered_text()
                ),
            ));
        }
        if (got_w, got_h) != (params.width_px, params.height_px) {
            return Err(camera_err(
                path,
                format!(
                    "asked for {}x{}, the driver gives {}x{}; the camera config is calibrated for \
                     one size, so request a size the camera has",
                    params.width_px, params.height_px, got_w, got_h
                ),
            ));
        }
        // Frame interval 1/rate s; drivers without VIDIOC_S_PARM keep theirs (not fatal).
        let denominator = params.rate_hz.round().max(1.0) as u32;
        let rate_hz = capture
            .set_frame_interval(Fract::new(1, denominator))
            .ok()
            .filter(|f| f.numerator() > 0)
            .map(|f| f64::from(f.denominator()) / f64::from(f.numerator()));
        let (width, height) = (got_w as usize, got_h as usize);
        let stride_bytes = match got_stride as usize {
            0 => width * layout.bytes_per_pixel(),
            s => s,
        };
        let stream =
            capture.into_stream().map_err(|e| camera_err(path, format!("starting the stream: {e}")))?;
        Ok(V4l2Source {
            device: path.to_path_buf(),
            stream,
            layout,
            fourcc,
            width,
            height,
            stride_bytes,
            rate_hz,
            timeout: Duration::from_secs_f64(params.frame_timeout_s),
            buffer: Vec::with_capacity(width * height),
            name: String::new(),
            started: std::time::Instant::now(),
            sequence: 0,
            corrupt_frames: 0,
        })
    }

    /// The negotiated pixel format, e.g. `"GREY"`.
    pub fn format(&self) -> String {
        fourcc_text(self.fourcc)
    }

    /// Image width and height, pixels.
    pub fn size_px(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The frame rate the driver confirmed, Hz; `None` when it could not be set.
    pub fn rate_hz(&self) -> Option<f64> {
        self.rate_hz
    }

    /// Buffers the driver flagged as corrupt or delivered short, skipped so far.
    pub fn corrupt_frames(&self) -> u64 {
        self.corrupt_frames
    }

    /// The device node.
    pub fn device(&self) -> &Path {
        &self.device
    }

    /// What the camera streams, in words: `/dev/video0 streaming GREY 640x480 at 120.0 Hz`.
    pub fn describe(&self) -> String {
        let rate = self.rate_hz.map_or("the driver's rate".to_string(), |r| format!("{r:.1} Hz"));
        format!(
            "{} streaming {} {}x{} at {rate}",
            self.device.display(),
            self.format(),
            self.width,
            self.height
        )
    }
}

#[cfg(feature = "v4l2")]
impl FrameSource for V4l2Source {
    fn next_frame(&mut self) -> Result<Option<Frame<'_>>> {
        use std::fmt::Write as _;
        let deadline = std::time::Instant::now() + self.timeout;
        loop {
            let blocks =
                self.stream.will_block().map_err(|e| camera_err(&self.device, format!("waiting: {e}")))?;
            if blocks {
                if std::time::Instant::now() > deadline {
                    return Err(camera_err(
                        &self.device,
                        format!(
                            "no frame for {:.1} s (camera stalled or unplugged)",
                            self.timeout.as_secs_f64()
                        ),
                    ));
                }
                std::thread::sleep(WAIT_POLL);
                continue;
            }
            let (layout, w, h, stride) = (self.layout, self.width, self.height, self.stride_bytes);
            let buffer = &mut self.buffer;
            let ok = self
                .stream
                .dequeue(|buf| Ok(!buf.is_error() && copy_luma(layout, &buf, w, h, stride, buffer)))
                .map_err(|e| camera_err(&self.device, format!("reading a frame: {e}")))?;
            let t_s = self.started.elapsed().as_secs_f64();
            if !ok {
                self.corrupt_frames += 1;
                continue;
            }
            self.name.clear();
            let _ = write!(self.name, "{}#{}", self.device.display(), self.sequence);
            self.sequence += 1;
            let view = GrayView::new(&self.buffer, self.width, self.height)?;
            return Ok(Some(Frame { view, timestamp_s: Some(t_s), name: &self.name }));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grey_is_preferred_then_yuyv_and_other_formats_are_refused() {
        assert_eq!(choose_fourcc(&[*b"MJPG", FOURCC_YUYV, FOURCC_GREY]), Some(FOURCC_GREY));
        assert_eq!(choose_fourcc(&[*b"MJPG", FOURCC_UYVY, FOURCC_YUYV]), Some(FOURCC_YUYV));
        assert_eq!(choose_fourcc(&[*b"Y800"]), Some(*b"Y800"));
        assert_eq!(choose_fourcc(&[*b"MJPG", *b"BA81", *b"Y10P"]), None);
        assert_eq!(choose_fourcc(&[]), None);
        assert_eq!(LumaLayout::from_fourcc(*b"MJPG"), None);
        assert_eq!(fourcc_text(*b"Y8  "), "Y8  ");
        assert_eq!(fourcc_text([0x59, 0x31, 0x30, 0x01]), "Y10?");
    }

    #[test]
    fn luma_is_copied_row_by_row_skipping_the_stride_padding() {
        // 3×2 GREY with 2 bytes of padding per row.
        let src = [1, 2, 3, 0, 0, 4, 5, 6];
        let mut dst = vec![9; 100];
        assert!(copy_luma(LumaLayout::Gray8, &src, 3, 2, 5, &mut dst));
        assert_eq!(dst, [1, 2, 3, 4, 5, 6]);
        // 2×2 YUYV: Y0 U Y1 V per pixel pair; UYVY: U Y0 V Y1.
        let yuyv = [10, 128, 11, 129, 12, 130, 13, 131];
        assert!(copy_luma(LumaLayout::LumaFirst422, &yuyv, 2, 2, 4, &mut dst));
        assert_eq!(dst, [10, 11, 12, 13]);
        let uyvy = [128, 10, 129, 11, 130, 12, 131, 13];
        assert!(copy_luma(LumaLayout::LumaSecond422, &uyvy, 2, 2, 4, &mut dst));
        assert_eq!(dst, [10, 11, 12, 13]);
        // A truncated buffer or a stride shorter than a row is refused, never read past.
        assert!(!copy_luma(LumaLayout::Gray8, &src[..7], 3, 2, 5, &mut dst));
        assert!(!copy_luma(LumaLayout::LumaFirst422, &yuyv, 2, 2, 3, &mut dst));
    }

    #[test]
    fn capture_params_name_the_bad_field() {
        assert!(CaptureParams::default().validate().is_ok());
        let e = CaptureParams { rate_hz: 0.0, ..CaptureParams::default() }.validate().unwrap_err();
        assert!(e.to_string().contains("rate_hz"), "{e}");
        let e = CaptureParams { width_px: 0, ..CaptureParams::default() }.validate().unwrap_err();
        assert!(e.to_string().contains("width_px"), "{e}");
    }

    #[cfg(feature = "v4l2")]
    #[test]
    fn opening_a_missing_device_names_the_path() {
        let e = V4l2Source::open("/dev/video-fls-missing-97", &CaptureParams::default()).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("/dev/video-fls-missing-97") && text.contains("no such device"), "{text}");
        assert!(matches!(e, VisionError::NoSuchCamera { .. }));
        assert!(e.is_bad_input(), "a missing device is the user's to fix");
    }

    #[cfg(feature = "v4l2")]
    #[test]
    fn opening_a_file_that_is_not_a_camera_says_so() {
        let path = std::env::temp_dir().join(format!("fls-v4l2-not-a-camera-{}", std::process::id()));
        std::fs::write(&path, b"plain file").unwrap();
        let e = V4l2Source::open(&path, &CaptureParams::default()).unwrap_err().to_string();
        let _ = std::fs::remove_file(&path);
        assert!(e.contains(&path.display().to_string()) && e.contains("not a V4L2 device"), "{e}");
        assert!(!VisionError::Camera { device: path, reason: String::new() }.is_bad_input());
    }
}
