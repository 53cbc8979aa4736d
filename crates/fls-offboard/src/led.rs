//! The light: a trait with backends, and what it shows when. [`LogLed`] records what it was told
//! (the simulator and tests); [`ws2812`] encodes colours for a WS2812 ("NeoPixel") strip driven
//! over Linux SPI, like the reference's NeoPixel strip; the SPI device itself is behind the
//! `spidev` cargo feature.
//!
//! [`LedPlan`] says which colour and brightness each lit fragment of a trajectory shows (the
//! paper's future work asks for colour and intensity): a default [`LedStyle`] plus
//! [`FragmentStyle`] overrides. An override names its fragment either as `lit: k`, the k-th LIT
//! fragment of the trajectory counted from 0 in flight order (DARK and RETURN fragments are not
//! counted: `lit: 0` is the first stroke), or as `fragment: i`, the index of the fragment among all
//! of them (`segments[i]` of the reference JSON, DESIGN §3), which must be LIT. DARK and RETURN
//! fragments are always dark. [`LedPlan::resolve`] applies a plan to one trajectory.

use fls_core::vehicle::LedCommand;
use fls_core::{SegmentState, Trajectory};
use serde::{Deserialize, Serialize};

/// An LED error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LedError {
    /// The device could not be opened or written.
    #[error("LED device {device}: {source}")]
    Device {
        /// The device path.
        device: String,
        /// What the operating system said.
        source: std::io::Error,
    },
}

/// A plan that cannot be applied: the error names the plan's field (its JSON path, e.g.
/// `fragments[1].brightness`), the value and the rule it breaks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LedPlanError {
    /// A field of the plan is out of range or names a fragment the trajectory does not light.
    #[error("{path} = {value}: {bound}")]
    Invalid {
        /// Where in the plan, as a JSON path (`default.brightness`, `fragments[2].lit`).
        path: String,
        /// The offending value, as text.
        value: String,
        /// The rule it breaks.
        bound: String,
    },
}

impl LedPlanError {
    fn invalid(path: impl Into<String>, value: impl ToString, bound: impl Into<String>) -> Self {
        Self::Invalid { path: path.into(), value: value.to_string(), bound: bound.into() }
    }
}

/// What the light shows while it is on: a colour and a brightness.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LedStyle {
    /// Colour, 8-bit RGB. Default white (the paper's light).
    pub rgb: [u8; 3],
    /// Brightness, 0–1; the strip shows `rgb × brightness` ([`ws2812::scaled_rgb`]). Default 1.
    /// 0 is allowed: the fragment still counts as lit (the log's `led` is 1), it just shows nothing.
    pub brightness: f32,
}

impl LedStyle {
    /// White at full brightness, the paper's light.
    pub const WHITE: LedStyle = LedStyle { rgb: [255, 255, 255], brightness: 1.0 };

    /// The command that shows this style.
    pub fn command(&self) -> LedCommand {
        LedCommand { on: true, rgb: self.rgb, brightness: self.brightness }
    }

    /// Checks the brightness; `path` names the style in the error (`default`, `fragments[3]`).
    fn validate(&self, path: &str) -> Result<(), LedPlanError> {
        check_brightness(self.brightness, &format!("{path}.brightness"))
    }
}

impl Default for LedStyle {
    fn default() -> Self {
        Self::WHITE
    }
}

fn check_brightness(b: f32, path: &str) -> Result<(), LedPlanError> {
    if b.is_finite() && (0.0..=1.0).contains(&b) {
        Ok(())
    } else {
        Err(LedPlanError::invalid(path, b, "brightness must be between 0 and 1"))
    }
}

/// One fragment's style: which fragment (exactly one of `lit` and `fragment`) and what differs from
/// the plan's default (at least one of `rgb` and `brightness`; the other is the default's).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FragmentStyle {
    /// The k-th LIT fragment of the trajectory, counted from 0 in flight order over the LIT
    /// fragments only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lit: Option<usize>,
    /// The fragment's index among all fragments (`segments[i]` of the reference JSON), from 0;
    /// it must be LIT.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fragment: Option<usize>,
    /// Colour, 8-bit RGB; `None`: the default's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rgb: Option<[u8; 3]>,
    /// Brightness, 0–1; `None`: the default's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub brightness: Option<f32>,
}

/// The light's colour and brightness per fragment: a default for every LIT fragment and overrides
/// for some. The default plan is white at full brightness everywhere, as the paper flew.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LedPlan {
    /// The style of every LIT fragment without an override. Default [`LedStyle::WHITE`].
    pub default: LedStyle,
    /// Overrides, each naming one LIT fragment; no fragment may be named twice. Default none.
    pub fragments: Vec<FragmentStyle>,
}

/// A plan applied to one trajectory: the style of each fragment (`None` for DARK and RETURN).
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedLedPlan {
    /// One entry per fragment of the trajectory, in order.
    pub by_fragment: Vec<Option<LedStyle>>,
}

/// What one LIT fragment shows (for run summaries: a run says what it showed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LitFragmentStyle {
    /// Index among all fragments (`segments[i]`).
    pub fragment: usize,
    /// Index among the LIT fragments.
    pub lit: usize,
    /// Colour, 8-bit RGB.
    pub rgb: [u8; 3],
    /// Brightness, 0–1.
    pub brightness: f32,
}

impl LedPlan {
    /// One style for every LIT fragment.
    pub fn uniform(style: LedStyle) -> Self {
        Self { default: style, fragments: Vec::new() }
    }

    /// Checks what can be checked without a trajectory: brightnesses in 0–1, each override naming
    /// exactly one fragment and changing something. Errors name the JSON path of the field.
    pub fn validate(&self) -> Result<(), LedPlanError> {
        self.default.validate("default")?;
        for (i, o) in self.fragments.iter().enumerate() {
            let path = format!("fragments[{i}]");
            match (o.lit, o.fragment) {
                (None, None) => {
                    return Err(LedPlanError::invalid(
                        &path,
                        "{…}",
                        "names no fragment: give `lit` (the k-th lit fragment, from 0) or `fragment` (the index in the trajectory's segments)",
                    ))
                }
                (Some(k), Some(f)) => {
                    return Err(LedPlanError::invalid(
                        &path,
                        format!("{{\"lit\": {k}, \"fragment\": {f}}}"),
                        "names its fragment twice: give either `lit` or `fragment`",
                    ))
                }
                _ => {}
            }
            if o.rgb.is_none() && o.brightness.is_none() {
                return Err(LedPlanError::invalid(
                    &path,
                    "{…}",
                    "changes nothing: give `rgb`, `brightness` or both",
                ));
            }
            if let Some(b) = o.brightness {
                check_brightness(b, &format!("{path}.brightness"))?;
            }
        }
        Ok(())
    }

    /// Applies the plan to `trajectory`: every LIT fragment gets the default or its override,
    /// every other fragment none. Errors name the override (its JSON path) whose fragment does not
    /// exist, is not LIT, or is already named by an earlier override.
    pub fn resolve(&self, trajectory: &Trajectory) -> Result<ResolvedLedPlan, LedPlanError> {
        self.validate()?;
        let states: Vec<SegmentState> = trajectory.fragments.iter().map(|f| f.state).collect();
        let lit: Vec<usize> = (0..states.len()).filter(|&i| states[i].is_lit()).collect();
        let mut by_fragment: Vec<Option<LedStyle>> =
            states.iter().map(|s| s.is_lit().then_some(self.default)).collect();
        let mut named_by: Vec<Option<usize>> = vec![None; states.len()];
        for (i, o) in self.fragments.iter().enumerate() {
            let f = match (o.lit, o.fragment) {
                (Some(k), None) => *lit.get(k).ok_or_else(|| {
                    LedPlanError::invalid(
                        format!("fragments[{i}].lit"),
                        k,
                        match lit.len() {
                            0 => "the trajectory has no lit fragment".to_string(),
                            n => format!("the trajectory has {n} lit fragments (lit 0–{})", n - 1),
                        },
                    )
                })?,
                (None, Some(f)) => {
                    let path = format!("fragments[{i}].fragment");
                    let Some(state) = states.get(f) else {
                        return Err(LedPlanError::invalid(
                            path,
                            f,
                            format!(
                                "the trajectory has {} fragments (0–{})",
                                states.len(),
                                states.len().saturating_sub(1)
                            ),
                        ));
                    };
                    if !state.is_lit() {
                        let list: Vec<String> = lit.iter().map(usize::to_string).collect();
                        return Err(LedPlanError::invalid(
                            path,
                            f,
                            format!(
                                "fragment {f} is {}, not LIT (the lit fragments are {}); only lit fragments show light",
                                state.as_str(),
                                if list.is_empty() { "none".to_string() } else { list.join(", ") }
                            ),
                        ));
                    }
                    f
                }
                // `validate` has refused these.
                _ => {
                    return Err(LedPlanError::invalid(
                        format!("fragments[{i}]"),
                        "{…}",
                        "give exactly one of `lit` and `fragment`",
                    ))
                }
            };
            if let Some(first) = named_by[f] {
                return Err(LedPlanError::invalid(
                    format!("fragments[{i}]"),
                    format!("fragment {f}"),
                    format!("fragment {f} is already styled by fragments[{first}]; name each fragment once"),
                ));
            }
            named_by[f] = Some(i);
            by_fragment[f] = Some(LedStyle {
                rgb: o.rgb.unwrap_or(self.default.rgb),
                brightness: o.brightness.unwrap_or(self.default.brightness),
            });
        }
        Ok(ResolvedLedPlan { by_fragment })
    }
}

impl ResolvedLedPlan {
    /// The style of fragment `fragment`; `None` for DARK and RETURN fragments (and past the end).
    pub fn style(&self, fragment: usize) -> Option<LedStyle> {
        self.by_fragment.get(fragment).copied().flatten()
    }

    /// The command shown during fragment `fragment`: its style, or [`LedCommand::OFF`].
    pub fn command(&self, fragment: usize) -> LedCommand {
        self.style(fragment).map_or(LedCommand::OFF, |s| s.command())
    }

    /// The style of each LIT fragment, in order.
    pub fn lit_styles(&self) -> Vec<LitFragmentStyle> {
        self.by_fragment
            .iter()
            .enumerate()
            .filter_map(|(fragment, s)| s.map(|s| (fragment, s)))
            .enumerate()
            .map(|(lit, (fragment, s))| LitFragmentStyle {
                fragment,
                lit,
                rgb: s.rgb,
                brightness: s.brightness,
            })
            .collect()
    }
}

/// Something that shows an [`LedCommand`].
pub trait Led: Send {
    /// Shows `cmd` now.
    ///
    /// # Errors
    /// The backend's device error.
    fn set(&mut self, cmd: LedCommand) -> Result<(), LedError>;
}

/// An LED that only remembers its commands (with the caller's time stamps left to the log).
#[derive(Debug, Default, Clone)]
pub struct LogLed {
    /// Every command, in order.
    pub commands: Vec<LedCommand>,
}

impl Led for LogLed {
    fn set(&mut self, cmd: LedCommand) -> Result<(), LedError> {
        self.commands.push(cmd);
        Ok(())
    }
}

/// WS2812 bit encoding for an SPI bus clocked at 2.4 MHz: each colour bit becomes 3 SPI bits,
/// `110` for a 1 and `100` for a 0 (≈ 0.83 µs/0.42 µs high within the 1.25 µs bit the WS2812B
/// datasheet asks for, T0H 0.4 µs, T1H 0.8 µs, ±150 ns). Bytes go out in the strip's G, R, B order,
/// most significant bit first, and a run of zero bytes (≥ 50 µs low) latches the colours.
pub mod ws2812 {
    use fls_core::vehicle::LedCommand;

    /// The SPI clock this encoding assumes, Hz.
    pub const SPI_CLOCK_HZ: u32 = 2_400_000;
    /// Zero bytes after the data: 20 bytes at 2.4 MHz are 67 µs low, past the 50 µs reset time.
    pub const RESET_BYTES: usize = 20;

    /// The colour actually sent for a command: RGB scaled by brightness (rounded), or black when off.
    pub fn scaled_rgb(cmd: &LedCommand) -> [u8; 3] {
        if !cmd.on {
            return [0, 0, 0];
        }
        let b = cmd.brightness.clamp(0.0, 1.0);
        cmd.rgb.map(|c| (f32::from(c) * b).round() as u8)
    }

    /// The 3 SPI bytes of one colour byte (8 bits × 3 SPI bits = 24 bits).
    pub fn encode_byte(value: u8) -> [u8; 3] {
        let mut bits: u32 = 0;
        for i in (0..8).rev() {
            bits = (bits << 3) | if value >> i & 1 == 1 { 0b110 } else { 0b100 };
        }
        [(bits >> 16) as u8, (bits >> 8) as u8, bits as u8]
    }

    /// The SPI frame that shows `cmd` on every one of `n_leds` LEDs, with the latch gap.
    pub fn encode_frame(cmd: &LedCommand, n_leds: usize) -> Vec<u8> {
        let [r, g, b] = scaled_rgb(cmd);
        let mut out = Vec::with_capacity(n_leds * 9 + RESET_BYTES);
        for _ in 0..n_leds {
            for byte in [g, r, b] {
                out.extend_from_slice(&encode_byte(byte));
            }
        }
        out.resize(out.len() + RESET_BYTES, 0);
        out
    }
}

/// A WS2812 strip on a Linux SPI device (`/dev/spidev0.0`), e.g. on the Pi 5's MOSI pin.
#[cfg(feature = "spidev")]
pub struct SpiWs2812 {
    device: String,
    spi: spidev::Spidev,
    n_leds: usize,
}

#[cfg(feature = "spidev")]
impl SpiWs2812 {
    /// Opens `device` at [`ws2812::SPI_CLOCK_HZ`], mode 0.
    ///
    /// # Errors
    /// [`LedError::Device`].
    pub fn open(device: &str, n_leds: usize) -> Result<Self, LedError> {
        let err = |source| LedError::Device { device: device.to_string(), source };
        let mut spi = spidev::Spidev::open(device).map_err(err)?;
        let options = spidev::SpidevOptions::new()
            .bits_per_word(8)
            .max_speed_hz(ws2812::SPI_CLOCK_HZ)
            .mode(spidev::SpiModeFlags::SPI_MODE_0)
            .build();
        spi.configure(&options).map_err(err)?;
        Ok(Self { device: device.to_string(), spi, n_leds })
    }
}

#[cfg(feature = "spidev")]
impl Led for SpiWs2812 {
    fn set(&mut self, cmd: LedCommand) -> Result<(), LedError> {
        use std::io::Write;
        let frame = ws2812::encode_frame(&cmd, self.n_leds);
        self.spi.write_all(&frame).map_err(|source| LedError::Device { device: self.device.clone(), source })
    }
}

#[cfg(test)]
mod tests {
    use super::ws2812::*;
    use super::*;

    #[cfg(feature = "spidev")]
    #[test]
    fn opening_a_missing_spi_device_names_it() {
        let e = SpiWs2812::open("/dev/spidev-fls-test-missing", 8).err().unwrap().to_string();
        assert!(e.contains("/dev/spidev-fls-test-missing"), "{e}");
    }

    #[test]
    fn ws2812_bits() {
        // 0x00 → 100 100 100 100 100 100 100 100; 0xFF → 110 × 8; 0x80 → 110 then 100 × 7.
        assert_eq!(encode_byte(0x00), [0b1001_0010, 0b0100_1001, 0b0010_0100]);
        assert_eq!(encode_byte(0xFF), [0b1101_1011, 0b0110_1101, 0b1011_0110]);
        assert_eq!(encode_byte(0x80), [0b1101_0010, 0b0100_1001, 0b0010_0100]);
        assert_eq!(encode_byte(0x01), [0b1001_0010, 0b0100_1001, 0b0010_0110]);
    }

    #[test]
    fn ws2812_frame_is_grb_scaled_and_latched() {
        let cmd = LedCommand { on: true, rgb: [255, 0, 100], brightness: 0.5 };
        assert_eq!(scaled_rgb(&cmd), [128, 0, 50]);
        let f = encode_frame(&cmd, 2);
        assert_eq!(f.len(), 2 * 9 + RESET_BYTES);
        assert_eq!(&f[0..3], &encode_byte(0)); // green first
        assert_eq!(&f[3..6], &encode_byte(128));
        assert_eq!(&f[6..9], &encode_byte(50));
        assert_eq!(&f[9..18], &f[0..9]);
        assert!(f[18..].iter().all(|&b| b == 0));
        assert_eq!(scaled_rgb(&LedCommand::OFF), [0, 0, 0]);
        assert_eq!(scaled_rgb(&LedCommand { on: false, ..LedCommand::WHITE }), [0, 0, 0]);
    }

    /// LIT, LIT, DARK, LIT, RETURN: lit 0, 1, 2 are fragments 0, 1, 3.
    fn five_fragments() -> Trajectory {
        use fls_core::Fragment;
        use nalgebra::{Point3, Vector3};
        let frag = |state, x: f64| Fragment {
            state,
            positions: vec![Point3::new(x, 0.0, 0.1)],
            velocities: vec![Vector3::zeros()],
            accelerations: None,
        };
        Trajectory {
            fps: 30.0,
            reference_duration_s: 0.0,
            start_position: Point3::origin(),
            fragments: vec![
                frag(SegmentState::Lit, 0.1),
                frag(SegmentState::Lit, 0.2),
                frag(SegmentState::Dark, 0.3),
                frag(SegmentState::Lit, 0.4),
                frag(SegmentState::Return, 0.0),
            ],
            meta: Default::default(),
        }
    }

    fn lit(k: usize) -> FragmentStyle {
        FragmentStyle { lit: Some(k), ..Default::default() }
    }

    fn fragment(i: usize) -> FragmentStyle {
        FragmentStyle { fragment: Some(i), ..Default::default() }
    }

    #[test]
    fn plan_resolves_defaults_and_overrides_by_lit_rank_and_by_fragment_index() {
        let t = five_fragments();
        let plan = LedPlan {
            default: LedStyle { rgb: [10, 20, 30], brightness: 0.8 },
            fragments: vec![
                FragmentStyle { rgb: Some([255, 0, 0]), ..lit(1) },
                FragmentStyle { brightness: Some(0.25), ..fragment(3) },
            ],
        };
        let r = plan.resolve(&t).unwrap();
        assert_eq!(r.style(0), Some(LedStyle { rgb: [10, 20, 30], brightness: 0.8 }));
        assert_eq!(r.style(1), Some(LedStyle { rgb: [255, 0, 0], brightness: 0.8 }));
        assert_eq!(r.style(2), None);
        assert_eq!(r.style(3), Some(LedStyle { rgb: [10, 20, 30], brightness: 0.25 }));
        assert_eq!(r.style(4), None);
        assert_eq!(r.style(99), None);
        assert_eq!(r.command(2), LedCommand::OFF);
        assert_eq!(r.command(1), LedCommand { on: true, rgb: [255, 0, 0], brightness: 0.8 });
        let lits = r.lit_styles();
        assert_eq!(
            lits.iter().map(|l| (l.fragment, l.lit)).collect::<Vec<_>>(),
            vec![(0, 0), (1, 1), (3, 2)]
        );
        assert_eq!(lits[2].brightness, 0.25);
        // The default plan: white everywhere lit, as the paper flew.
        let r = LedPlan::default().resolve(&t).unwrap();
        assert_eq!(
            r.by_fragment,
            vec![Some(LedStyle::WHITE), Some(LedStyle::WHITE), None, Some(LedStyle::WHITE), None]
        );
    }

    #[test]
    fn plan_errors_name_the_field_and_the_value() {
        let t = five_fragments();
        let err = |plan: LedPlan| plan.resolve(&t).unwrap_err().to_string();
        let with = |o: FragmentStyle| LedPlan {
            fragments: vec![FragmentStyle { rgb: Some([1, 2, 3]), ..lit(0) }, o],
            ..Default::default()
        };
        let e = err(LedPlan::uniform(LedStyle { rgb: [0, 0, 0], brightness: 1.5 }));
        assert!(e.starts_with("default.brightness = 1.5") && e.contains("between 0 and 1"), "{e}");
        let e = err(with(FragmentStyle { brightness: Some(-0.1), ..lit(2) }));
        assert!(e.starts_with("fragments[1].brightness = -0.1"), "{e}");
        let e = err(with(FragmentStyle { brightness: Some(f32::NAN), ..lit(2) }));
        assert!(e.starts_with("fragments[1].brightness = NaN"), "{e}");
        let e = err(with(FragmentStyle { rgb: Some([0, 0, 9]), ..lit(3) }));
        assert!(e.starts_with("fragments[1].lit = 3") && e.contains("3 lit fragments (lit 0–2)"), "{e}");
        let e = err(with(FragmentStyle { rgb: Some([0, 0, 9]), ..fragment(2) }));
        assert!(
            e.starts_with("fragments[1].fragment = 2")
                && e.contains("DARK, not LIT")
                && e.contains("0, 1, 3"),
            "{e}"
        );
        let e = err(with(FragmentStyle { rgb: Some([0, 0, 9]), ..fragment(4) }));
        assert!(e.starts_with("fragments[1].fragment = 4") && e.contains("RETURN"), "{e}");
        let e = err(with(FragmentStyle { rgb: Some([0, 0, 9]), ..fragment(5) }));
        assert!(e.starts_with("fragments[1].fragment = 5") && e.contains("5 fragments (0–4)"), "{e}");
        // fragment 0 is lit 0: named twice.
        let e = err(with(FragmentStyle { rgb: Some([0, 0, 9]), ..fragment(0) }));
        assert!(e.starts_with("fragments[1]") && e.contains("already styled by fragments[0]"), "{e}");
        let e = err(with(FragmentStyle { rgb: Some([0, 0, 9]), ..Default::default() }));
        assert!(e.starts_with("fragments[1]") && e.contains("names no fragment"), "{e}");
        let e = err(with(FragmentStyle { rgb: Some([0, 0, 9]), fragment: Some(1), ..lit(1) }));
        assert!(e.contains("names its fragment twice"), "{e}");
        let e = err(with(lit(2)));
        assert!(e.starts_with("fragments[1]") && e.contains("changes nothing"), "{e}");
        // A trajectory without lit fragments.
        let mut dark = five_fragments();
        dark.fragments.iter_mut().for_each(|f| f.state = SegmentState::Dark);
        let e =
            with(FragmentStyle { rgb: Some([0, 0, 9]), ..lit(1) }).resolve(&dark).unwrap_err().to_string();
        assert!(e.starts_with("fragments[0].lit = 0"), "{e}");
        assert!(e.contains("no lit fragment"), "{e}");
    }

    #[test]
    fn plan_round_trips_through_serde() {
        let plan = LedPlan {
            default: LedStyle { rgb: [1, 2, 3], brightness: 0.5 },
            fragments: vec![FragmentStyle { rgb: Some([9, 8, 7]), ..lit(2) }],
        };
        let text = serde_json::to_string(&plan).unwrap();
        assert_eq!(
            text,
            r#"{"default":{"rgb":[1,2,3],"brightness":0.5},"fragments":[{"lit":2,"rgb":[9,8,7]}]}"#
        );
        assert_eq!(serde_json::from_str::<LedPlan>(&text).unwrap(), plan);
        assert!(serde_json::from_str::<LedPlan>(r#"{"fragments":[{"lit":0,"colour":[1,2,3]}]}"#).is_err());
    }

    #[test]
    fn ws2812_frames_of_per_fragment_styles_are_scaled_per_fragment() {
        // Red at 0.4 on lit 0, the default blue at full on lit 1, green at 0.5 on fragment 3.
        let t = five_fragments();
        let plan = LedPlan {
            default: LedStyle { rgb: [0, 0, 255], brightness: 1.0 },
            fragments: vec![
                FragmentStyle { rgb: Some([255, 0, 0]), brightness: Some(0.4), ..lit(0) },
                FragmentStyle { rgb: Some([0, 200, 0]), brightness: Some(0.5), ..fragment(3) },
            ],
        };
        let r = plan.resolve(&t).unwrap();
        let want: [[u8; 3]; 5] = [[102, 0, 0], [0, 0, 255], [0, 0, 0], [0, 100, 0], [0, 0, 0]];
        for (i, rgb) in want.iter().enumerate() {
            let cmd = r.command(i);
            assert_eq!(scaled_rgb(&cmd), *rgb, "fragment {i}");
            let f = encode_frame(&cmd, 1);
            // G, R, B on the wire.
            assert_eq!(&f[0..3], &encode_byte(rgb[1]), "fragment {i} green");
            assert_eq!(&f[3..6], &encode_byte(rgb[0]), "fragment {i} red");
            assert_eq!(&f[6..9], &encode_byte(rgb[2]), "fragment {i} blue");
        }
        // Brightness 0 keeps the LED "on" (a lit fragment) but sends black.
        let zero = LedStyle { rgb: [255, 255, 255], brightness: 0.0 }.command();
        assert!(zero.on);
        assert_eq!(scaled_rgb(&zero), [0, 0, 0]);
    }

    #[test]
    fn log_led_records() {
        let mut led = LogLed::default();
        led.set(LedCommand::WHITE).unwrap();
        led.set(LedCommand::OFF).unwrap();
        assert_eq!(led.commands, vec![LedCommand::WHITE, LedCommand::OFF]);
    }
}
