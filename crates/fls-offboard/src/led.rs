//! The light: a trait with backends. [`LogLed`] records what it was told (the simulator and tests);
//! [`ws2812`] encodes colours for a WS2812 ("NeoPixel") strip driven over Linux SPI, like the
//! reference's NeoPixel strip; the SPI device itself is behind the `spidev` cargo feature.

use fls_core::vehicle::LedCommand;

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

    #[test]
    fn log_led_records() {
        let mut led = LogLed::default();
        led.set(LedCommand::WHITE).unwrap();
        led.set(LedCommand::OFF).unwrap();
        assert_eq!(led.commands, vec![LedCommand::WHITE, LedCommand::OFF]);
    }
}
