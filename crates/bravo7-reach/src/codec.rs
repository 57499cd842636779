//! The Reach serial protocol's packets (Reach System communication protocol v1.12.5, section 2):
//! `[data][packet id][device id][length][crc8]`, COBS-encoded and ended by a `0x00`. Floats in the
//! data are little-endian `f32`. No allocation: packets and frames live in fixed arrays.
//!
//! - `length` is the packet's length before COBS: `data.len() + 4`, at most [`MAX_LENGTH`] = 64
//!   ("packets cannot be larger than 64 bytes including the footer"), so data holds at most
//!   [`MAX_DATA`] = 60 bytes and a frame at most [`MAX_FRAME`] = 66 (one COBS overhead byte and the
//!   terminator).
//! - CRC-8 over everything before it: polynomial 0x4D (x⁸+x⁶+x³+x²+1), reflected input and output,
//!   register starting at 0x00, final XOR 0xFF. The document says "initial 0xFF" in section 2 and
//!   0x00 in section 3; 0x00 is what the arm computes (its own example frame checks only with it).
//! - COBS by the `corncobs` crate, CRC by the `crc` crate.

use crc::{Algorithm, Crc};

/// The largest `length` field: the packet before COBS, bytes.
pub const MAX_LENGTH: usize = 64;
/// The most data bytes a packet holds.
pub const MAX_DATA: usize = MAX_LENGTH - 4;
/// The longest frame on the wire: COBS adds one byte below 254, then the `0x00` terminator.
pub const MAX_FRAME: usize = MAX_LENGTH + 2;

/// The protocol's CRC-8 (see the module docs). `check` is its value for ASCII "123456789".
pub const CRC8_REACH: Algorithm<u8> =
    Algorithm { width: 8, poly: 0x4D, init: 0x00, refin: true, refout: true, xorout: 0xFF, check: 0x7B, residue: 0x00 };

const CRC: Crc<u8> = Crc::<u8>::new(&CRC8_REACH);

/// The CRC-8 of `bytes`.
pub fn crc8(bytes: &[u8]) -> u8 {
    CRC.checksum(bytes)
}

/// Why a frame was not a packet (each is counted by a receiver, never acted on).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// Longer than [`MAX_FRAME`] bytes, or shorter than the smallest packet.
    #[error("frame of {0} bytes: a packet frame has 6 to {MAX_FRAME} bytes")]
    Size(usize),
    /// The COBS encoding is broken (a zero inside, a run past the end).
    #[error("malformed COBS encoding")]
    Cobs,
    /// The decoded packet's `length` field does not match its size.
    #[error("length field {field} but the packet has {actual} bytes")]
    Length {
        /// The `length` byte.
        field: u8,
        /// Bytes decoded.
        actual: usize,
    },
    /// The CRC does not match.
    #[error("CRC {received:#04x}, expected {computed:#04x}")]
    Crc {
        /// The CRC byte received.
        received: u8,
        /// The CRC of the bytes before it.
        computed: u8,
    },
    /// More data than a packet may hold (on encoding).
    #[error("{0} data bytes: a packet holds at most {MAX_DATA}")]
    TooMuchData(usize),
}

/// One packet: device, packet id and up to [`MAX_DATA`] data bytes, stored inline.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Packet {
    /// The target (or source) device, e.g. 0x01 jaws … 0x07 base, 0xFF all.
    pub device_id: u8,
    /// What the data means, e.g. 0x03 POSITION, 0x60 REQUEST.
    pub packet_id: u8,
    len: u8,
    data: [u8; MAX_DATA],
}

impl std::fmt::Debug for Packet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Packet(device {:#04x}, packet {:#04x}, data {:02x?})", self.device_id, self.packet_id, self.data())
    }
}

impl Packet {
    /// A packet carrying `data` (at most [`MAX_DATA`] bytes).
    pub fn new(device_id: u8, packet_id: u8, data: &[u8]) -> Result<Self, FrameError> {
        if data.len() > MAX_DATA {
            return Err(FrameError::TooMuchData(data.len()));
        }
        let mut packet = Packet { device_id, packet_id, len: data.len() as u8, data: [0; MAX_DATA] };
        packet.data[..data.len()].copy_from_slice(data);
        Ok(packet)
    }

    /// A packet carrying `values` as little-endian `f32`s (at most 15).
    pub fn from_floats(device_id: u8, packet_id: u8, values: &[f32]) -> Result<Self, FrameError> {
        if values.len() * 4 > MAX_DATA {
            return Err(FrameError::TooMuchData(values.len() * 4));
        }
        let mut bytes = [0u8; MAX_DATA];
        for (chunk, v) in bytes.chunks_exact_mut(4).zip(values) {
            chunk.copy_from_slice(&v.to_le_bytes());
        }
        Packet::new(device_id, packet_id, &bytes[..values.len() * 4])
    }

    /// The data bytes.
    pub fn data(&self) -> &[u8] {
        &self.data[..self.len as usize]
    }

    /// The data read as little-endian `f32`s (a trailing partial value is ignored); `out` receives at
    /// most its length, and the count written is returned.
    pub fn floats(&self, out: &mut [f32]) -> usize {
        let mut n = 0;
        for (chunk, o) in self.data().chunks_exact(4).zip(out.iter_mut()) {
            *o = f32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]);
            n += 1;
        }
        n
    }

    /// Writes the packet's frame (COBS, then `0x00`) into `out` (at least [`MAX_FRAME`] bytes) and
    /// returns its length.
    pub fn encode(&self, out: &mut [u8; MAX_FRAME]) -> usize {
        let n = self.len as usize;
        let mut raw = [0u8; MAX_LENGTH];
        raw[..n].copy_from_slice(self.data());
        raw[n] = self.packet_id;
        raw[n + 1] = self.device_id;
        raw[n + 2] = (n + 4) as u8;
        raw[n + 3] = crc8(&raw[..n + 3]);
        corncobs::encode_buf(&raw[..n + 4], &mut out[..])
    }

    /// The packet of one frame: its COBS bytes, with or without the trailing `0x00`.
    pub fn decode(frame: &[u8]) -> Result<Self, FrameError> {
        let body = frame.strip_suffix(&[0]).unwrap_or(frame);
        // The smallest packet (no data) is 4 bytes, 5 with its COBS overhead byte.
        if body.len() < 5 || body.len() > MAX_FRAME - 1 {
            return Err(FrameError::Size(frame.len()));
        }
        // A zero inside is not one frame (a stream splits at zeros: see FrameReader).
        if body.contains(&0) {
            return Err(FrameError::Cobs);
        }
        // corncobs decodes a frame with its terminator, into room for the worst case of its length.
        let mut framed = [0u8; MAX_FRAME];
        framed[..body.len()].copy_from_slice(body);
        let mut raw = [0u8; corncobs::max_encoded_len(MAX_FRAME)];
        let n = corncobs::decode_buf(&framed[..body.len() + 1], &mut raw).map_err(|_| FrameError::Cobs)?;
        if !(4..=MAX_LENGTH).contains(&n) {
            return Err(FrameError::Size(frame.len()));
        }
        let (received, computed) = (raw[n - 1], crc8(&raw[..n - 1]));
        if received != computed {
            return Err(FrameError::Crc { received, computed });
        }
        if raw[n - 2] as usize != n {
            return Err(FrameError::Length { field: raw[n - 2], actual: n });
        }
        Packet::new(raw[n - 3], raw[n - 4], &raw[..n - 4])
    }
}

/// Splits a byte stream (serial, or one datagram holding several packets) into frames at each
/// `0x00`, keeping a partial frame for the next bytes. Frames longer than [`MAX_FRAME`] are
/// dropped up to their terminator and counted. No allocation.
#[derive(Debug, Clone)]
pub struct FrameReader {
    buffer: [u8; MAX_FRAME],
    len: usize,
    overflowed: bool,
    /// Frames dropped because they were too long.
    pub oversized: usize,
}

impl Default for FrameReader {
    fn default() -> Self {
        FrameReader { buffer: [0; MAX_FRAME], len: 0, overflowed: false, oversized: 0 }
    }
}

impl FrameReader {
    /// Feeds `bytes`; `on_frame` receives each complete frame (without its terminator).
    pub fn feed(&mut self, bytes: &[u8], mut on_frame: impl FnMut(&[u8])) {
        for &b in bytes {
            if b == 0 {
                if self.overflowed {
                    self.oversized += 1;
                } else if self.len > 0 {
                    on_frame(&self.buffer[..self.len]);
                }
                self.len = 0;
                self.overflowed = false;
            } else if self.len < MAX_FRAME {
                self.buffer[self.len] = b;
                self.len += 1;
            } else {
                self.overflowed = true;
            }
        }
    }
}
