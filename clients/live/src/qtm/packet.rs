//! Packet framing of the QTM RT protocol: every packet is a 4-byte size (header included) and
//! a 4-byte type, then the payload; little endian (the protocol's port 22223; the legacy
//! big-endian port 22222 is not spoken). Command, XML and error payloads are NUL-terminated
//! text.

use std::io::{self, Read, Write};

/// Bytes of the header: size and type.
pub const HEADER_LEN: usize = 8;

/// The largest packet accepted (a 3D frame of 1000 markers is 12 kB; parameters some 100 kB).
pub const MAX_PACKET_LEN: usize = 16 << 20;

/// The packet types of the protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PacketType {
    /// An error message (text).
    Error = 0,
    /// A command, or the answer to one (text).
    Command = 1,
    /// Parameters (XML text).
    Xml = 2,
    /// A frame of data.
    Data = 3,
    /// No data: no measurement is running.
    NoMoreData = 4,
    /// A C3D file.
    C3dFile = 5,
    /// An event (one byte).
    Event = 6,
    /// Discovery (UDP).
    Discover = 7,
    /// A QTM file.
    QtmFile = 8,
}

impl PacketType {
    /// The type of a header's type field, `None` for a value the protocol does not define.
    pub fn from_u32(v: u32) -> Option<PacketType> {
        use PacketType::*;
        [
            Error, Command, Xml, Data, NoMoreData, C3dFile, Event, Discover, QtmFile,
        ]
        .get(v as usize)
        .copied()
    }
}

/// Events of QTM (the payload byte of an event packet) that a client acts on.
pub mod event {
    /// A capture started.
    pub const CAPTURE_STARTED: u8 = 3;
    /// A capture stopped.
    pub const CAPTURE_STOPPED: u8 = 4;
    /// Real time from a file started.
    pub const RT_FROM_FILE_STARTED: u8 = 8;
    /// Real time from a file stopped.
    pub const RT_FROM_FILE_STOPPED: u8 = 9;
    /// QTM is shutting down.
    pub const QTM_SHUTTING_DOWN: u8 = 12;
}

/// One packet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packet {
    /// Its type.
    pub kind: PacketType,
    /// The bytes after the header.
    pub payload: Vec<u8>,
}

/// Why a byte stream is not a sequence of packets. After any of these the stream's framing
/// is lost: the connection has to be closed.
#[derive(Debug, thiserror::Error)]
pub enum FramingError {
    /// The stream ended (cleanly between packets, or inside one).
    #[error("the connection closed{}", if *.inside { " inside a packet" } else { "" })]
    Closed {
        /// Inside a packet (truncated) rather than between two.
        inside: bool,
    },
    /// A size field smaller than the header or larger than [`MAX_PACKET_LEN`].
    #[error("packet size {0} is not within 8..={MAX_PACKET_LEN} bytes")]
    Size(u32),
    /// A type field the protocol does not define.
    #[error("packet type {0} is not one of the protocol's (0..=8)")]
    Type(u32),
    /// Reading failed.
    #[error("reading the connection: {0}")]
    Io(#[from] io::Error),
}

impl Packet {
    /// A text packet (command, XML, error): the text and a terminating NUL.
    pub fn text(kind: PacketType, text: &str) -> Packet {
        let mut payload = text.as_bytes().to_vec();
        payload.push(0);
        Packet { kind, payload }
    }

    /// The payload as text, without the terminating NUL (lossy for invalid UTF-8).
    pub fn as_text(&self) -> String {
        let p = self.payload.strip_suffix(&[0]).unwrap_or(&self.payload);
        String::from_utf8_lossy(p).into_owned()
    }

    /// The header and payload as sent.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(HEADER_LEN + self.payload.len());
        out.extend_from_slice(&((HEADER_LEN + self.payload.len()) as u32).to_le_bytes());
        out.extend_from_slice(&(self.kind as u32).to_le_bytes());
        out.extend_from_slice(&self.payload);
        out
    }

    /// Writes the packet.
    pub fn write_to(&self, w: &mut impl Write) -> io::Result<()> {
        w.write_all(&self.to_bytes())
    }

    /// Reads one packet.
    pub fn read_from(r: &mut impl Read) -> Result<Packet, FramingError> {
        let mut header = [0u8; HEADER_LEN];
        read_full(r, &mut header, false)?;
        let size = u32::from_le_bytes(header[0..4].try_into().expect("4 bytes"));
        let kind = u32::from_le_bytes(header[4..8].try_into().expect("4 bytes"));
        if (size as usize) < HEADER_LEN || size as usize > MAX_PACKET_LEN {
            return Err(FramingError::Size(size));
        }
        let kind = PacketType::from_u32(kind).ok_or(FramingError::Type(kind))?;
        let mut payload = vec![0u8; size as usize - HEADER_LEN];
        read_full(r, &mut payload, true)?;
        Ok(Packet { kind, payload })
    }
}

/// Fills `buf`; a stream that ends first is [`FramingError::Closed`] (`inside` when some
/// bytes of the packet had arrived, or `started`).
fn read_full(r: &mut impl Read, buf: &mut [u8], started: bool) -> Result<(), FramingError> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) => {
                return Err(FramingError::Closed {
                    inside: started || got > 0,
                });
            }
            Ok(n) => got += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(FramingError::Io(e)),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_bad_headers() {
        let p = Packet::text(PacketType::Command, "Version 1.24");
        let bytes = p.to_bytes();
        assert_eq!(&bytes[0..4], &(8u32 + 13).to_le_bytes());
        assert_eq!(&bytes[4..8], &1u32.to_le_bytes());
        let back = Packet::read_from(&mut &bytes[..]).unwrap();
        assert_eq!(back, p);
        assert_eq!(back.as_text(), "Version 1.24");
        let mut bad = bytes.clone();
        bad[4] = 42;
        assert!(matches!(
            Packet::read_from(&mut &bad[..]),
            Err(FramingError::Type(42))
        ));
        bad = bytes.clone();
        bad[0..4].copy_from_slice(&3u32.to_le_bytes());
        assert!(matches!(
            Packet::read_from(&mut &bad[..]),
            Err(FramingError::Size(3))
        ));
        assert!(matches!(
            Packet::read_from(&mut &bytes[..10]),
            Err(FramingError::Closed { inside: true })
        ));
        assert!(matches!(
            Packet::read_from(&mut &bytes[..0]),
            Err(FramingError::Closed { inside: false })
        ));
    }
}
