//! The error type of the planner.

/// Everything the planner can refuse. Each variant names the offending input and value.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum PlanError {
    /// A setting is outside its allowed range.
    #[error("invalid setting `{field}` = {value}: {bound}")]
    InvalidSetting {
        /// The setting's name as on the command line (`fps`, `speed`, …).
        field: &'static str,
        /// The value given.
        value: f64,
        /// The bound it breaks, in words.
        bound: &'static str,
    },
    /// The text to plan is empty.
    #[error("no letter given: the letters are empty; name them (e.g. N), or give --text or --strokes")]
    EmptyText,
    /// A character has no built-in strokes.
    #[error("unknown letter {letter:?}: built-in letters are A–Z (use --strokes FILE for other shapes)")]
    UnknownLetter {
        /// The character.
        letter: char,
    },
    /// A character of a text that neither the paper's capitals nor the font have.
    #[error(
        "unknown character {ch:?} (U+{code:04X}) in the text: the paper's capitals are A–Z and the {font} font has \
         printable ASCII (space to ~); use --font FILE for another Hershey font",
        code = *ch as u32
    )]
    UnknownGlyph {
        /// The character.
        ch: char,
        /// The font's name.
        font: String,
    },
    /// A Hershey font file that cannot be read.
    #[error("font {what}: {message}")]
    FontFile {
        /// The file (or the built-in font's name).
        what: String,
        /// What is wrong, naming the line.
        message: String,
    },
    /// The shape has no strokes.
    #[error("{what}: no strokes")]
    NoStrokes {
        /// Where the strokes came from.
        what: String,
    },
    /// A shape with more control points than [`crate::letters::MAX_CONTROL_POINTS`].
    #[error(
        "{what}: {count} control points, more than the {} a shape may have",
        crate::letters::MAX_CONTROL_POINTS
    )]
    TooManyPoints {
        /// Where the strokes came from.
        what: String,
        /// How many it has.
        count: usize,
    },
    /// A path that would take more than [`crate::plan::MAX_SETPOINTS`] setpoints to fly.
    #[error(
        "{what}: the path is {length_m:.0} m long, {setpoints:.0} setpoints at {speed_mps} m/s, more than the {} a plan may have",
        crate::plan::MAX_SETPOINTS
    )]
    TooLong {
        /// The shape.
        what: String,
        /// The writing path's length, m.
        length_m: f64,
        /// Its setpoints at the cruise speed.
        setpoints: f64,
        /// The cruise speed, m/s.
        speed_mps: f64,
    },
    /// A stroke has fewer than two control points.
    #[error("{what}: stroke {stroke} has {count} control point(s); a stroke needs at least 2")]
    TooFewPoints {
        /// Where the strokes came from.
        what: String,
        /// 0-based stroke index.
        stroke: usize,
        /// How many it has.
        count: usize,
    },
    /// Two consecutive control points of a stroke coincide, so the stroke has no direction there.
    #[error("{what}: stroke {stroke} has coincident control points {first} and {second} at {point:?}")]
    CoincidentPoints {
        /// Where the strokes came from.
        what: String,
        /// 0-based stroke index.
        stroke: usize,
        /// 0-based index of the first of the two points.
        first: usize,
        /// 0-based index of the second.
        second: usize,
        /// Their position.
        point: [f64; 3],
    },
    /// A control point is not a finite number.
    #[error("{what}: stroke {stroke} point {point} has a coordinate that is not finite or beyond ±{} (fls_core::MAX_COORDINATE)", fls_core::MAX_COORDINATE)]
    NonFinite {
        /// Where the strokes came from.
        what: String,
        /// 0-based stroke index.
        stroke: usize,
        /// 0-based point index.
        point: usize,
    },
    /// A strokes file is not valid JSON or not of the expected shape.
    #[error("{what}: {message}")]
    StrokesFile {
        /// The file.
        what: String,
        /// What is wrong, naming the field or the line and column.
        message: String,
    },
    /// An SVG drawing that cannot be drawn: not SVG, nothing visible to draw, or of zero size.
    #[error("{what}: {problem}")]
    Drawing {
        /// The file.
        what: String,
        /// What is wrong with it, in words.
        problem: String,
    },
    /// A multi-FLS request that cannot be met: more FLSs than the letter can be split for, a
    /// separation the flight volume cannot hold, a setting out of range.
    #[error("{setting} = {value}: {problem}")]
    Fleet {
        /// The setting as on the command line (`--fls`, `--min-separation`, …).
        setting: &'static str,
        /// The value given.
        value: String,
        /// Why it cannot be met.
        problem: String,
    },
    /// A timed multi-FLS plan in which two FLSs come closer than the minimum separation, or one
    /// flies in another's downwash.
    #[error("FLS {a} and FLS {b} at t = {t_s:.2} s: {what} ({distance_m:.3} m)")]
    Separation {
        /// The first FLS (1-based; for downwash, the one below).
        a: usize,
        /// The second FLS (1-based; for downwash, the one above).
        b: usize,
        /// When, s after the plan's start.
        t_s: f64,
        /// The distance that breaks the rule, m (centre to centre, or horizontal for downwash).
        distance_m: f64,
        /// Which rule, in words.
        what: String,
    },
    /// The spline interpolation system is singular (should not happen for distinct points).
    #[error("stroke {stroke}: the interpolating spline could not be computed (singular system)")]
    SingularSpline {
        /// 0-based stroke index.
        stroke: usize,
    },
}
