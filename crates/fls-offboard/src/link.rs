//! MAVLink transports behind one address grammar, and MAVLink 2 framing.
//!
//! Address grammar (the spellings of `fls fly --connect`, DESIGN §4):
//!
//! | address | meaning |
//! |---|---|
//! | `serial:/dev/ttyAMA0:921600` | a serial port at a baud rate (the FLS: Pi 5 UART to the H743, DESIGN §5) |
//! | `udpin:HOST:PORT` | listen for UDP datagrams on HOST:PORT; replies go to the last sender |
//! | `udpout:HOST:PORT` | send UDP datagrams to HOST:PORT (and read the replies) |
//! | `tcp:HOST:PORT` | connect to a TCP server (ArduPilot SITL listens on tcp 5760) |
//!
//! Framing is `mavlink-core`'s MAVLink 2 reader (re-exported by fls-mavlink): it looks for the v2
//! start byte 0xFD, checks the CRC with the message's CRC_EXTRA (known for every message of
//! ArduPilot's dialect, [`fls_mavlink::Ardupilot`]) and skips anything else, so garbage bytes and
//! frames of other dialects are dropped without losing the frames after them
//! (<https://mavlink.io/en/guide/serialization.html>); a good frame of a message fls does not decode
//! is skipped by [`FrameReader::next_frame`] but handed on by [`FrameReader::next_any`]. [`Tlog`]
//! records every frame in the `.tlog` layout MAVProxy and pymavlink read: an 8-byte big-endian Unix
//! time in µs before each frame.

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs, UdpSocket};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use fls_mavlink::ardupilot::MavMessage;
use fls_mavlink::error::MessageReadError;
use fls_mavlink::{MavHeader, MavlinkVersion, Message};

/// What can go wrong opening or using a link.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LinkError {
    /// The connection string does not follow the grammar.
    #[error("connection {address:?}: {problem} (expected serial:DEVICE:BAUD, udpin:HOST:PORT, udpout:HOST:PORT or tcp:HOST:PORT)")]
    BadAddress {
        /// The string given.
        address: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The transport could not be opened.
    #[error("opening {address}: {source}")]
    Open {
        /// The address.
        address: String,
        /// What the operating system said.
        source: io::Error,
    },
    /// The MAVLink log could not be written.
    #[error("MAVLink log {path}: {source}")]
    Log {
        /// The log file.
        path: PathBuf,
        /// What the operating system said.
        source: io::Error,
    },
}

/// A parsed connection string.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Address {
    /// `serial:DEVICE:BAUD`.
    Serial {
        /// The device, e.g. `/dev/ttyAMA0`.
        device: String,
        /// Baud rate, e.g. 921600.
        baud: u32,
    },
    /// `udpin:HOST:PORT`.
    UdpIn(SocketAddr),
    /// `udpout:HOST:PORT`.
    UdpOut(SocketAddr),
    /// `tcp:HOST:PORT`.
    Tcp(SocketAddr),
}

impl Address {
    /// Parses a connection string (see the module docs).
    ///
    /// # Errors
    /// [`LinkError::BadAddress`] naming the string and the problem.
    pub fn parse(text: &str) -> Result<Self, LinkError> {
        let bad =
            |problem: &str| LinkError::BadAddress { address: text.to_string(), problem: problem.to_string() };
        let (scheme, rest) = text.split_once(':').ok_or_else(|| bad("no scheme"))?;
        let socket = |rest: &str| -> Result<SocketAddr, LinkError> {
            let (host, port) = rest.rsplit_once(':').ok_or_else(|| bad("expected HOST:PORT"))?;
            if host.is_empty() {
                return Err(bad("empty host"));
            }
            let port: u16 =
                port.parse().map_err(|_| bad(&format!("port {port:?} is not a number 0–65535")))?;
            (host, port)
                .to_socket_addrs()
                .map_err(|e| bad(&format!("host {host:?}: {e}")))?
                .next()
                .ok_or_else(|| bad(&format!("host {host:?} has no address")))
        };
        match scheme {
            "serial" => {
                let (device, baud) =
                    rest.rsplit_once(':').ok_or_else(|| bad("expected serial:DEVICE:BAUD"))?;
                if device.is_empty() {
                    return Err(bad("empty device"));
                }
                let baud: u32 = baud.parse().map_err(|_| bad(&format!("baud {baud:?} is not a number")))?;
                if !(1200..=12_000_000).contains(&baud) {
                    return Err(bad(&format!("baud {baud} is outside 1200–12000000")));
                }
                Ok(Self::Serial { device: device.to_string(), baud })
            }
            "udpin" => Ok(Self::UdpIn(socket(rest)?)),
            "udpout" => Ok(Self::UdpOut(socket(rest)?)),
            "tcp" => Ok(Self::Tcp(socket(rest)?)),
            other => Err(bad(&format!("unknown scheme {other:?}"))),
        }
    }
}

impl std::fmt::Display for Address {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Serial { device, baud } => write!(f, "serial:{device}:{baud}"),
            Self::UdpIn(a) => write!(f, "udpin:{a}"),
            Self::UdpOut(a) => write!(f, "udpout:{a}"),
            Self::Tcp(a) => write!(f, "tcp:{a}"),
        }
    }
}

/// The two halves of an open transport, each owned by one thread.
pub struct Transport {
    /// Bytes from the peer (blocking; see [`StopFlag`] for how a reader thread ends).
    pub reader: Box<dyn Read + Send>,
    /// Bytes to the peer; one `write_all` per frame.
    pub writer: Box<dyn Write + Send>,
}

impl std::fmt::Debug for Transport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Transport")
    }
}

/// Set to end a reader thread: readers poll it between read timeouts.
pub type StopFlag = Arc<AtomicBool>;

/// A reader that retries timeouts until the stop flag is set, so the framing parser never sees a
/// timeout in the middle of a frame (which would lose the bytes read so far).
struct Patient<R> {
    inner: R,
    stop: StopFlag,
}

impl<R: Read> Read for Patient<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        loop {
            match self.inner.read(buf) {
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                    ) =>
                {
                    if self.stop.load(Ordering::SeqCst) {
                        return Err(io::Error::new(io::ErrorKind::ConnectionAborted, "link closed"));
                    }
                }
                other => return other,
            }
        }
    }
}

/// UDP datagrams as a byte stream; remembers the last sender for `udpin` replies.
struct UdpRead {
    socket: UdpSocket,
    buf: Vec<u8>,
    at: usize,
    peer: Arc<Mutex<Option<SocketAddr>>>,
    fixed_peer: bool,
}

impl Read for UdpRead {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        if self.at >= self.buf.len() {
            let mut datagram = [0u8; 2048];
            let (n, from) = self.socket.recv_from(&mut datagram)?;
            if !self.fixed_peer {
                if let Ok(mut p) = self.peer.lock() {
                    *p = Some(from);
                }
            }
            self.buf.clear();
            self.buf.extend_from_slice(&datagram[..n]);
            self.at = 0;
        }
        let n = out.len().min(self.buf.len() - self.at);
        out[..n].copy_from_slice(&self.buf[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

struct UdpWrite {
    socket: UdpSocket,
    peer: Arc<Mutex<Option<SocketAddr>>>,
}

impl Write for UdpWrite {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let peer = self.peer.lock().map(|p| *p).unwrap_or(None);
        match peer {
            Some(addr) => self.socket.send_to(buf, addr),
            // `udpin` before anyone spoke: nobody to send to; drop the frame as a radio would.
            None => Ok(buf.len()),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Opens the transport of `address`. `stop` ends its reader (within the read timeout, 200 ms).
///
/// # Errors
/// [`LinkError::Open`] with the operating system's message.
pub fn open(address: &Address, stop: StopFlag) -> Result<Transport, LinkError> {
    let err = |source| LinkError::Open { address: address.to_string(), source };
    let timeout = Some(Duration::from_millis(200));
    match address {
        Address::Tcp(addr) => {
            let s = TcpStream::connect_timeout(addr, Duration::from_secs(5)).map_err(err)?;
            // Setpoints and odometry are small frames that must leave now (Nagle would batch them).
            s.set_nodelay(true).map_err(err)?;
            s.set_read_timeout(timeout).map_err(err)?;
            let w = s.try_clone().map_err(err)?;
            Ok(Transport { reader: Box::new(Patient { inner: s, stop }), writer: Box::new(w) })
        }
        Address::UdpIn(addr) | Address::UdpOut(addr) => {
            let udpin = matches!(address, Address::UdpIn(_));
            let socket = if udpin {
                UdpSocket::bind(addr)
            } else {
                let local: SocketAddr = if addr.ip().is_loopback() {
                    SocketAddr::from(([127, 0, 0, 1], 0))
                } else {
                    SocketAddr::from(([0, 0, 0, 0], 0))
                };
                UdpSocket::bind(local)
            }
            .map_err(err)?;
            socket.set_read_timeout(timeout).map_err(err)?;
            let peer = Arc::new(Mutex::new((!udpin).then_some(*addr)));
            let w = UdpWrite { socket: socket.try_clone().map_err(err)?, peer: peer.clone() };
            let r = UdpRead { socket, buf: Vec::new(), at: 0, peer, fixed_peer: !udpin };
            Ok(Transport { reader: Box::new(Patient { inner: r, stop }), writer: Box::new(w) })
        }
        Address::Serial { device, baud } => open_serial(device, *baud, stop).map_err(err),
    }
}

fn open_serial(device: &str, baud: u32, stop: StopFlag) -> io::Result<Transport> {
    // One open of the device, shared by the reader and the writer (fls_mavlink::serial says why).
    let (reader, writer) =
        fls_mavlink::serial::open(device, baud, Duration::from_millis(200), Duration::from_millis(200))?;
    Ok(Transport { reader: Box::new(Patient { inner: reader, stop }), writer: Box::new(writer) })
}

/// MAVLink 2 frames from a byte stream.
pub struct FrameReader<R: Read> {
    reader: fls_mavlink::MavlinkReader<R>,
}

impl<R: Read> std::fmt::Debug for FrameReader<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("FrameReader")
    }
}

impl<R: Read> FrameReader<R> {
    /// A reader over `reader`.
    pub fn new(reader: R) -> Self {
        Self { reader: fls_mavlink::MavlinkReader::new(reader) }
    }

    /// The next valid frame that decodes. Bytes that are not a frame with a valid CRC are
    /// skipped, and so are frames with a good CRC whose payload does not decode (a message
    /// outside fls-mavlink's subset, or a value outside its enum).
    ///
    /// # Errors
    /// The transport's error (end of stream, closed link).
    pub fn next_frame(&mut self) -> io::Result<(MavHeader, MavMessage)> {
        loop {
            if let Some(frame) = self.next_any(|_| {})? {
                return Ok(frame);
            }
        }
    }

    /// The next frame of any message of ArduPilot's dialect whose CRC is valid, handed to `raw`
    /// as it came off the link (for a `.tlog`, which keeps every frame), and decoded when it is
    /// one of fls-mavlink's messages.
    ///
    /// # Errors
    /// The transport's error (end of stream, closed link).
    pub fn next_any(&mut self, raw: impl FnOnce(&[u8])) -> io::Result<Option<(MavHeader, MavMessage)>> {
        loop {
            let frame = match self
                .reader
                .read_raw_message_with_dialect(&fls_mavlink::Ardupilot, MavlinkVersion::V2)
            {
                Ok(frame) => frame,
                Err(MessageReadError::Io(e)) => return Err(e),
                Err(MessageReadError::Parse(_)) => continue,
            };
            raw(fls_mavlink::raw_bytes(&frame));
            let header = MavHeader {
                system_id: frame.system_id(),
                component_id: frame.component_id(),
                sequence: frame.sequence(),
            };
            let message = MavMessage::parse(frame.version(), frame.message_id(), frame.payload()).ok();
            return Ok(message.map(|m| (header, m)));
        }
    }
}

/// The MAVLink 2 bytes of one message.
pub fn encode(header: MavHeader, message: &MavMessage) -> Vec<u8> {
    let mut buf = Vec::with_capacity(64);
    // Writing into a Vec cannot fail.
    let _ = fls_mavlink::write_v2_msg(&mut buf, header, message);
    buf
}

/// A `.tlog` file of every frame sent and received (received: every frame of ArduPilot's dialect
/// with a valid CRC, as it came, also those fls does not decode).
#[derive(Debug)]
pub struct Tlog {
    path: PathBuf,
    file: Mutex<io::BufWriter<std::fs::File>>,
}

impl Tlog {
    /// Creates (truncates) the log at `path`.
    ///
    /// # Errors
    /// [`LinkError::Log`].
    pub fn create(path: &Path) -> Result<Self, LinkError> {
        let file =
            std::fs::File::create(path).map_err(|source| LinkError::Log { path: path.into(), source })?;
        Ok(Self { path: path.into(), file: Mutex::new(io::BufWriter::new(file)) })
    }

    /// Appends one frame with the current Unix time.
    pub fn record(&self, frame: &[u8]) {
        let us = fls_core::clock::unix_us();
        if let Ok(mut f) = self.file.lock() {
            // A full disk must not stop a flight: the log is best effort, flushed at the end.
            let _ = f.write_all(&us.to_be_bytes()).and_then(|()| f.write_all(frame));
        }
    }

    /// Flushes the log.
    ///
    /// # Errors
    /// [`LinkError::Log`].
    pub fn flush(&self) -> Result<(), LinkError> {
        let mut f = self.file.lock().map_err(|_| LinkError::Log {
            path: self.path.clone(),
            source: io::Error::other("log lock poisoned"),
        })?;
        f.flush().map_err(|source| LinkError::Log { path: self.path.clone(), source })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fls_mavlink::ardupilot::{MavAutopilot, MavModeFlag, MavState, MavType, HEARTBEAT_DATA};

    #[test]
    fn addresses_parse_and_bad_ones_are_named() {
        assert_eq!(
            Address::parse("serial:/dev/ttyAMA0:921600").unwrap(),
            Address::Serial { device: "/dev/ttyAMA0".into(), baud: 921_600 }
        );
        assert_eq!(
            Address::parse("tcp:127.0.0.1:5760").unwrap(),
            Address::Tcp("127.0.0.1:5760".parse().unwrap())
        );
        assert!(matches!(Address::parse("udpin:127.0.0.1:14550").unwrap(), Address::UdpIn(_)));
        assert!(matches!(Address::parse("udpout:127.0.0.1:14550").unwrap(), Address::UdpOut(_)));
        for bad in [
            "",
            "tcp",
            "tcp:127.0.0.1",
            "tcp:127.0.0.1:port",
            "tcp::5760",
            "ftp:x:1",
            "serial:/dev/x:fast",
            "serial:/dev/x:12",
            "tcp:127.0.0.1:70000",
        ] {
            let e = Address::parse(bad).unwrap_err().to_string();
            assert!(e.contains(&format!("{bad:?}")), "{e}");
        }
    }

    fn heartbeat() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 4,
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            system_status: MavState::MAV_STATE_STANDBY,
            mavlink_version: 3,
        })
    }

    #[test]
    fn garbage_between_frames_is_skipped() {
        let h = MavHeader { system_id: 1, component_id: 1, sequence: 7 };
        let frame = encode(h, &heartbeat());
        let mut bytes = vec![0xFD, 0x09, 0x00, 0xFE, 0x55, 0x13, 0x00, 0xFD];
        bytes.extend(&frame);
        bytes.extend([0xFD; 40]);
        // A frame with a broken CRC, then a good one.
        let mut broken = frame.clone();
        let last = broken.len() - 1;
        broken[last] ^= 0xFF;
        bytes.extend(&broken);
        bytes.extend(&frame);
        // More traffic after it, as on a live link (a false start byte waits for its length's worth).
        for _ in 0..20 {
            bytes.extend(&frame);
        }
        let mut r = FrameReader::new(io::Cursor::new(bytes));
        assert_eq!(r.next_frame().unwrap().1, heartbeat());
        let (hh, m) = r.next_frame().unwrap();
        assert_eq!((hh.sequence, m), (7, heartbeat()));
        let mut n = 2;
        while r.next_frame().is_ok() {
            n += 1;
        }
        assert_eq!(n, 22, "every good frame, and only those");
    }

    /// A MAVLink 2 frame of RAW_IMU (id 27, CRC_EXTRA 144), a message ArduPilot streams that
    /// fls-mavlink does not decode, built by hand.
    fn raw_imu_frame(sequence: u8) -> Vec<u8> {
        let payload = [1u8, 2, 3];
        let mut frame = vec![0xFD, payload.len() as u8, 0, 0, sequence, 1, 1, 27, 0, 0];
        frame.extend(payload);
        let crc = fls_mavlink::calculate_crc(&frame[1..], 144);
        frame.extend(crc.to_le_bytes());
        frame
    }

    #[test]
    fn a_frame_of_a_message_outside_the_subset_is_kept_whole_and_not_decoded() {
        let h = MavHeader { system_id: 1, component_id: 1, sequence: 8 };
        let heartbeat_frame = encode(h, &heartbeat());
        let imu = raw_imu_frame(9);
        let mut bad_imu = imu.clone();
        bad_imu[10] ^= 0x40; // a payload byte: the CRC no longer holds
        let mut bytes = raw_imu_frame(7);
        bytes.extend(&bad_imu);
        bytes.extend(&heartbeat_frame);
        bytes.extend(&imu);

        let mut r = FrameReader::new(io::Cursor::new(bytes));
        let mut raw = Vec::new();
        let mut decoded = Vec::new();
        while let Ok(frame) = r.next_any(|b| raw.push(b.to_vec())) {
            decoded.push(frame.map(|(h, m)| (h.sequence, m)));
        }
        assert_eq!(
            raw,
            vec![raw_imu_frame(7), heartbeat_frame, imu],
            "each good frame as it came, the bad one skipped"
        );
        assert_eq!(decoded, vec![None, Some((8, heartbeat())), None]);

        // next_frame gives only what decodes.
        let mut bytes = raw_imu_frame(1);
        bytes.extend(encode(h, &heartbeat()));
        let mut r = FrameReader::new(io::Cursor::new(bytes));
        assert_eq!(r.next_frame().unwrap(), (h, heartbeat()));
        assert!(r.next_frame().is_err());
    }
}
