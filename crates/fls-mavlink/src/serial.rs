//! A serial port as the MAVLink wire: the drone's UART to its flight controller (`fls fly --connect
//! serial:DEVICE:BAUD`) and the stand-in's end of it (`fls sim serve --listen serial:DEVICE:BAUD`).
//!
//! The device is opened **once**, 8N1 without flow control, and its one descriptor is shared by the
//! reader and the writer (`dup`, [`serialport::TTYPort::try_clone_native`]). Opening the device a
//! second time for writing is what failed for an ordinary user in the `dialout` group: the first
//! open takes the port exclusively (TIOCEXCL), and only root may open an exclusive tty again
//! ("Device or resource busy", os error 16). The exclusive hold stays: a second program on the same
//! UART would interleave its bytes with ours.

use std::io;
use std::time::Duration;

/// The two ends of an open serial port: (reader, writer).
pub type SerialEnds = (serialport::TTYPort, serialport::TTYPort);

/// Opens `device` at `baud`, 8N1, no flow control, exclusively, and returns a reader and a writer
/// over the one open descriptor. A read that waits longer than `read_timeout` fails with
/// [`io::ErrorKind::TimedOut`]; a write waits up to `write_timeout` for room.
///
/// # Errors
/// What the operating system said (missing device, no permission, not a tty, a baud the device
/// refuses).
pub fn open(
    device: &str,
    baud: u32,
    read_timeout: Duration,
    write_timeout: Duration,
) -> io::Result<SerialEnds> {
    use serialport::SerialPort as _;
    let port = serialport::new(device, baud)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(read_timeout)
        .open_native()
        .map_err(io::Error::from)?;
    // The clone shares the descriptor; the timeout is each end's own.
    let mut writer = port.try_clone_native().map_err(io::Error::from)?;
    writer.set_timeout(write_timeout).map_err(io::Error::from)?;
    Ok((port, writer))
}

/// Bytes per second a UART carries at `baud` with 8N1 framing: ten bit times a byte (start, eight
/// data bits, stop).
pub fn bytes_per_second(baud: u32) -> f64 {
    f64::from(baud) / 10.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_device_is_an_error_naming_the_os_reason() {
        let e = open("/dev/fls-no-such-tty", 115_200, Duration::from_millis(10), Duration::from_millis(10))
            .unwrap_err();
        assert!(!e.to_string().is_empty());
    }

    #[test]
    fn the_drone_link_carries_11520_bytes_a_second() {
        assert_eq!(bytes_per_second(115_200), 11_520.0);
        assert_eq!(bytes_per_second(921_600), 92_160.0);
    }
}
