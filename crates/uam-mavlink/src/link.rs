//! MAVLink 2 I/O: a byte-level decoder that drops and counts whatever is malformed (truncated, bad
//! CRC, garbage, unknown or unparseable messages, unsigned or wrongly signed frames when a key is
//! set), an encoder that signs, and a UDP/TCP link on top of them.
//!
//! The decoder works on byte slices, so it can be fuzzed without sockets (`tests/fuzz.rs`); the
//! framing, CRC, payload parsing and signatures are the `mavlink` crate's (0.21, common dialect).
//!
//! Addresses (as the `mavlink` crate and MAVSDK spell them):
//! - `udpin:HOST:PORT`: bind and listen; replies go to the first peer that sent a valid frame
//!   (as PX4's UDP link keeps its first remote); frames from other peers are still decoded, but
//!   never take the link: they are counted and named ([`Link::other_peers`]). On a shared network,
//!   use signing (`--signing-key`) so that no other peer's frame is accepted at all.
//! - `udpout:HOST:PORT`: send to HOST:PORT from an ephemeral port; replies come back to it (the
//!   target never changes).
//! - `tcpout:HOST:PORT`: connect as a client. `tcpin:HOST:PORT`: accept one client.
//!
//! Sending on TCP never stops mid-frame: what the socket does not take at once waits in a
//! bounded buffer (whole frames beyond it are dropped and counted in `send_failures`).

use mavlink::dialects::common::MavMessage;
use mavlink::{MAVLinkV2MessageRaw, MavHeader, Message, SigningConfig, SigningData};
use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs, UdpSocket};
use std::time::{Duration, Instant};

/// MAVLink 2 start-of-frame marker.
const STX_V2: u8 = 0xFD;
/// MAVLink 1 start-of-frame marker.
const STX_V1: u8 = 0xFE;

/// MAVLink's CRC-16/MCRF4XX (X.25) of `bytes` from `crc`.
fn crc_x25(mut crc: u16, bytes: &[u8]) -> u16 {
    for &b in bytes {
        let mut tmp = b ^ (crc & 0xff) as u8;
        tmp ^= tmp << 4;
        let t = u16::from(tmp);
        crc = (crc >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4);
    }
    crc
}

/// Whether a whole MAVLink 1 frame (STX, len, seq, sys, comp, msgid, payload, crc) has a valid CRC
/// for a message of the common dialect (CRC_EXTRA by id).
fn v1_crc_ok(frame: &[u8]) -> bool {
    let n = frame.len();
    if n < 8 {
        return false;
    }
    let id = u32::from(frame[5]);
    if MavMessage::default_message_from_id(id).is_none() {
        return false;
    }
    let extra = MavMessage::extra_crc(id);
    let crc = crc_x25(crc_x25(0xffff, &frame[1..n - 2]), &[extra]);
    crc == u16::from_le_bytes([frame[n - 2], frame[n - 1]])
}
const IFLAG_SIGNED: u8 = 0x01;
const IFLAG_SYSID32: u8 = 0x02;
const SIGNATURE_SIZE: usize = 13;

/// What the decoder saw, by kind; every dropped byte or frame is counted once.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RxStats {
    /// Frames decoded and handed on.
    pub accepted: u64,
    /// Bytes skipped while looking for a start of frame.
    pub garbage_bytes: u64,
    /// Frames cut short (a datagram, or a stream at its end, ended inside them).
    pub truncated: u64,
    /// Frames whose checksum did not match (or whose message id is unknown to the dialect).
    pub bad_crc: u64,
    /// Frames with incompatibility flags this decoder does not support.
    pub bad_flags: u64,
    /// MAVLink 1 frames (this link speaks MAVLink 2 only).
    pub mavlink1: u64,
    /// Frames whose payload did not parse (e.g. an enum value out of range).
    pub unparseable: u64,
    /// Unsigned frames refused because a key is set.
    pub unsigned: u64,
    /// Signed frames whose signature (or time stamp) did not verify.
    pub bad_signature: u64,
    /// COMMAND_LONG / COMMAND_INT frames whose command id is not in the common dialect: they do not
    /// parse into a message, but are handed on as [`UnknownCommand`]s (to be answered
    /// MAV_RESULT_UNSUPPORTED, as PX4 does), so they are not dropped.
    pub unknown_commands: u64,
}

impl RxStats {
    /// Frames dropped for any reason (garbage bytes not counted).
    pub fn dropped_frames(&self) -> u64 {
        self.truncated
            + self.bad_crc
            + self.bad_flags
            + self.mavlink1
            + self.unparseable
            + self.unsigned
            + self.bad_signature
    }
}

/// A COMMAND_LONG or COMMAND_INT whose command id the common dialect does not know (the `mavlink`
/// crate cannot parse it into a [`MavMessage`]); the receiver answers it with a COMMAND_ACK
/// ([`Encoder::encode_command_ack_raw`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownCommand {
    /// Sender.
    pub header: MavHeader,
    /// The command id.
    pub command: u16,
    /// Addressed system (0: broadcast).
    pub target_system: u8,
    /// Addressed component (0: broadcast).
    pub target_component: u8,
}

/// Message ids of COMMAND_INT and COMMAND_LONG.
const MSG_COMMAND_INT: u32 = 75;
const MSG_COMMAND_LONG: u32 = 76;
/// Message id of COMMAND_ACK and its CRC extra.
const MSG_COMMAND_ACK: u32 = 77;

/// Whether `command` is a MAV_CMD of the common dialect (a COMMAND_LONG carrying it parses).
fn known_command(command: u16) -> bool {
    let mut payload = [0u8; 33];
    payload[28..30].copy_from_slice(&command.to_le_bytes());
    MavMessage::parse(mavlink::MavlinkVersion::V2, MSG_COMMAND_LONG, &payload).is_ok()
}

/// Signing set up from a 32-byte secret: sign everything sent, accept only frames signed with it.
fn signing_data(key: &[u8; 32]) -> SigningData {
    SigningData::from_config(SigningConfig::new(*key, 0, true, false))
}

/// Turns received bytes into messages, dropping and counting everything malformed.
pub struct Decoder {
    signing: Option<SigningData>,
    /// Bytes kept between calls in stream mode (a frame split across reads).
    pending: Vec<u8>,
    /// Counters.
    pub stats: RxStats,
    /// Commands with ids unknown to the dialect, received since the last
    /// [`Decoder::take_unknown_commands`].
    unknown: Vec<UnknownCommand>,
}

impl std::fmt::Debug for Decoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Decoder")
            .field("signed", &self.signing.is_some())
            .field("stats", &self.stats)
            .finish()
    }
}

impl Decoder {
    /// A decoder; with a key, only frames signed with it are accepted.
    pub fn new(key: Option<&[u8; 32]>) -> Self {
        Self {
            signing: key.map(signing_data),
            pending: Vec::new(),
            stats: RxStats::default(),
            unknown: Vec::new(),
        }
    }

    /// The commands with unknown ids received since the last call (at most 64 are kept between
    /// calls; a flood beyond that is counted as unparseable).
    pub fn take_unknown_commands(&mut self) -> Vec<UnknownCommand> {
        std::mem::take(&mut self.unknown)
    }

    /// Decodes one datagram (frames must be whole within it).
    pub fn decode_datagram(&mut self, bytes: &[u8], out: &mut Vec<(MavHeader, MavMessage)>) {
        let used = self.decode_slice(bytes, out, true);
        debug_assert_eq!(used, bytes.len());
    }

    /// Decodes stream bytes (TCP): a frame cut at the end is kept for the next call.
    pub fn decode_stream(&mut self, bytes: &[u8], out: &mut Vec<(MavHeader, MavMessage)>) {
        let mut buf = std::mem::take(&mut self.pending);
        buf.extend_from_slice(bytes);
        let used = self.decode_slice(&buf, out, false);
        self.pending = buf[used..].to_vec();
        // A peer sending only a never-ending frame header cannot grow this without bound.
        if self.pending.len() > 4 * mavlink::consts::MAX_FRAME_SIZE {
            self.stats.garbage_bytes += self.pending.len() as u64;
            self.pending.clear();
        }
    }

    /// Decodes `buf`; returns how many bytes were consumed (all of them in datagram mode).
    fn decode_slice(
        &mut self,
        buf: &[u8],
        out: &mut Vec<(MavHeader, MavMessage)>,
        datagram: bool,
    ) -> usize {
        let mut i = 0;
        while i < buf.len() {
            let b = buf[i];
            if b != STX_V2 && b != STX_V1 {
                self.stats.garbage_bytes += 1;
                i += 1;
                continue;
            }
            if b == STX_V1 {
                // MAVLink 1: STX, len, seq, sys, comp, msgid, payload, crc.
                if buf.len() - i < 2 {
                    return self.cut(buf, i, datagram);
                }
                let n = 8 + buf[i + 1] as usize;
                if buf.len() - i < n {
                    if datagram {
                        // A datagram holds whole frames: a marker whose frame would run past
                        // its end is a stray byte.
                        self.stats.garbage_bytes += 1;
                        i += 1;
                        continue;
                    }
                    return self.cut(buf, i, datagram);
                }
                // Only a frame whose CRC checks is skipped whole; a stray 0xFE is one garbage
                // byte (the frames after it are not lost).
                if v1_crc_ok(&buf[i..i + n]) {
                    self.stats.mavlink1 += 1;
                    i += n;
                } else {
                    self.stats.garbage_bytes += 1;
                    i += 1;
                }
                continue;
            }
            if buf.len() - i < 3 {
                return self.cut(buf, i, datagram);
            }
            let len = buf[i + 1] as usize;
            let iflags = buf[i + 2];
            if iflags & !(IFLAG_SIGNED | IFLAG_SYSID32) != 0 {
                // Not a frame we can size: skip the marker and resynchronize.
                self.stats.bad_flags += 1;
                i += 1;
                continue;
            }
            let header = if iflags & IFLAG_SYSID32 != 0 { 12 } else { 9 };
            let sig = if iflags & IFLAG_SIGNED != 0 { SIGNATURE_SIZE } else { 0 };
            let n = 1 + header + len + 2 + sig;
            if buf.len() - i < n {
                return self.cut(buf, i, datagram);
            }
            let mut raw = MAVLinkV2MessageRaw::new();
            raw.as_mut_slice()[..n].copy_from_slice(&buf[i..i + n]);
            if !raw.has_valid_crc::<MavMessage>() {
                // Could be a marker byte inside garbage: resynchronize one byte on.
                self.stats.bad_crc += 1;
                i += 1;
                continue;
            }
            i += n;
            if let Some(s) = &self.signing
                && !s.verify_signature(&raw)
            {
                if iflags & IFLAG_SIGNED == 0 {
                    self.stats.unsigned += 1;
                } else {
                    self.stats.bad_signature += 1;
                }
                continue;
            }
            let h = MavHeader {
                system_id: raw.system_id(),
                component_id: raw.component_id(),
                sequence: raw.sequence(),
            };
            match MavMessage::parse(mavlink::MavlinkVersion::V2, raw.message_id(), raw.payload()) {
                Ok(m) => {
                    self.stats.accepted += 1;
                    out.push((h, m));
                }
                Err(_) => match self.unknown_command(h, raw.message_id(), raw.payload()) {
                    Some(c) if self.unknown.len() < 64 => {
                        self.stats.unknown_commands += 1;
                        self.unknown.push(c);
                    }
                    _ => self.stats.unparseable += 1,
                },
            }
        }
        buf.len()
    }

    /// A COMMAND_LONG / COMMAND_INT payload that failed to parse because its command id is not in
    /// the dialect (any other failure, e.g. a bad MAV_FRAME in a COMMAND_INT, is `None`).
    fn unknown_command(
        &self,
        header: MavHeader,
        id: u32,
        payload: &[u8],
    ) -> Option<UnknownCommand> {
        if id != MSG_COMMAND_LONG && id != MSG_COMMAND_INT {
            return None;
        }
        // MAVLink 2 drops trailing zero bytes of a payload: zero-extend it. Both messages hold
        // the command id at bytes 28-29 and the target system and component at 30 and 31.
        let mut p = [0u8; 35];
        let n = payload.len().min(p.len());
        p[..n].copy_from_slice(&payload[..n]);
        let command = u16::from_le_bytes([p[28], p[29]]);
        (!known_command(command)).then_some(UnknownCommand {
            header,
            command,
            target_system: p[30],
            target_component: p[31],
        })
    }

    /// A frame cut at `i`: in a datagram it is dropped; in a stream it waits for more bytes.
    fn cut(&mut self, buf: &[u8], i: usize, datagram: bool) -> usize {
        if datagram {
            self.stats.truncated += 1;
            buf.len()
        } else {
            i
        }
    }

    /// In stream mode: the stream ended; whatever is pending is a truncated frame.
    pub fn finish_stream(&mut self) {
        if !self.pending.is_empty() {
            self.stats.truncated += 1;
            self.pending.clear();
        }
    }
}

/// Serializes messages as MAVLink 2 frames from one system, signing them with a key if set.
pub struct Encoder {
    signing: Option<SigningData>,
    /// Sender system id.
    pub system_id: u8,
    /// Default sender component id.
    pub component_id: u8,
    sequence: u8,
}

impl std::fmt::Debug for Encoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Encoder")
            .field("signed", &self.signing.is_some())
            .field("system_id", &self.system_id)
            .field("component_id", &self.component_id)
            .finish()
    }
}

impl Encoder {
    /// An encoder for `system_id`/`component_id`; with a key, every frame is signed.
    pub fn new(system_id: u8, component_id: u8, key: Option<&[u8; 32]>) -> Self {
        Self { signing: key.map(signing_data), system_id, component_id, sequence: 0 }
    }

    /// One frame from the default component.
    pub fn encode(&mut self, msg: &MavMessage) -> MAVLinkV2MessageRaw {
        self.encode_from(self.component_id, msg)
    }

    /// One frame from component `component_id` of this system.
    pub fn encode_from(&mut self, component_id: u8, msg: &MavMessage) -> MAVLinkV2MessageRaw {
        let h = MavHeader {
            system_id: u32::from(self.system_id),
            component_id,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        let mut raw = MAVLinkV2MessageRaw::new();
        match &self.signing {
            Some(s) => {
                raw.serialize_message_for_signing(h, msg);
                s.sign_message(&mut raw);
            }
            None => raw.serialize_message(h, msg),
        }
        raw
    }
}

impl Encoder {
    /// A COMMAND_ACK for a command id the dialect does not know (so [`MavMessage::COMMAND_ACK`]
    /// cannot hold it), from component `component_id`, signed with the key if one is set.
    pub fn encode_command_ack_raw(
        &mut self,
        component_id: u8,
        command: u16,
        result: mavlink::dialects::common::MavResult,
        to: (u8, u8),
    ) -> MAVLinkV2MessageRaw {
        use mavlink::dialects::common::{COMMAND_ACK_DATA, MavCmd};
        // A known command as a placeholder (non-zero, so the payload keeps its first two bytes),
        // then the real id written over it and the checksum computed again before signing.
        let ack = MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            result,
            progress: 0,
            result_param2: 0,
            target_system: to.0,
            target_component: to.1,
        });
        let h = MavHeader {
            system_id: u32::from(self.system_id),
            component_id,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        let mut raw = MAVLinkV2MessageRaw::new();
        if self.signing.is_some() {
            raw.serialize_message_for_signing(h, &ack);
        } else {
            raw.serialize_message(h, &ack);
        }
        let len = usize::from(raw.payload_length());
        let bytes = raw.as_mut_slice();
        // STX (1) + header (9) + payload.
        bytes[10..12].copy_from_slice(&command.to_le_bytes());
        let extra = MavMessage::extra_crc(MSG_COMMAND_ACK);
        let crc = mavlink::calculate_crc(&bytes[1..10 + len], extra);
        bytes[10 + len..12 + len].copy_from_slice(&crc.to_le_bytes());
        if let Some(s) = &self.signing {
            s.sign_message(&mut raw);
        }
        raw
    }
}

/// Reads a signing key: a file holding 64 hexadecimal characters (the 32-byte secret), surrounding
/// white space allowed. The error names the file and what is wrong.
pub fn read_key_file(path: &std::path::Path) -> Result<[u8; 32], String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read the signing key: {e}", path.display()))?;
    parse_key_hex(text.trim()).map_err(|e| format!("{}: signing key: {e}", path.display()))
}

/// Parses 64 hexadecimal characters into a 32-byte key.
pub fn parse_key_hex(s: &str) -> Result<[u8; 32], String> {
    if s.len() != 64 || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(format!(
            "got {} characters{}; allowed: exactly 64 hexadecimal characters (a 32-byte secret)",
            s.chars().count(),
            if s.bytes().all(|b| b.is_ascii_hexdigit()) { "" } else { " (not all hexadecimal)" }
        ));
    }
    let mut key = [0u8; 32];
    for (k, chunk) in key.iter_mut().zip(s.as_bytes().chunks(2)) {
        let hex = std::str::from_utf8(chunk).map_err(|e| e.to_string())?;
        *k = u8::from_str_radix(hex, 16).map_err(|e| e.to_string())?;
    }
    Ok(key)
}

/// A parsed link address.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Address {
    /// Listen on UDP; reply to the last sender.
    UdpIn(SocketAddr),
    /// Send to a UDP address.
    UdpOut(SocketAddr),
    /// Listen on TCP for one client.
    TcpIn(SocketAddr),
    /// Connect to a TCP server.
    TcpOut(SocketAddr),
}

impl Address {
    /// Parses `udpin:HOST:PORT`, `udpout:HOST:PORT`, `tcpin:HOST:PORT`, `tcpout:HOST:PORT` (also
    /// with `://`, as MAVSDK writes them).
    pub fn parse(s: &str) -> Result<Self, String> {
        let allowed = "udpin:HOST:PORT, udpout:HOST:PORT, tcpin:HOST:PORT or tcpout:HOST:PORT";
        let (scheme, rest) =
            s.split_once(':').ok_or_else(|| format!("`{s}`: no scheme; allowed: {allowed}"))?;
        let rest = rest.trim_start_matches("//");
        let addr = rest
            .to_socket_addrs()
            .ok()
            .and_then(|mut a| a.next())
            .ok_or_else(|| format!("`{s}`: `{rest}` is not HOST:PORT; allowed: {allowed}"))?;
        match scheme {
            "udpin" => Ok(Self::UdpIn(addr)),
            "udpout" | "udp" => Ok(Self::UdpOut(addr)),
            "tcpin" => Ok(Self::TcpIn(addr)),
            "tcpout" | "tcp" => Ok(Self::TcpOut(addr)),
            _ => Err(format!("`{s}`: unknown scheme `{scheme}`; allowed: {allowed}")),
        }
    }
}

enum Transport {
    /// `fixed`: udpout's target (never replaced); otherwise the first valid sender.
    Udp {
        sock: UdpSocket,
        peer: Option<SocketAddr>,
        fixed: bool,
    },
    Tcp {
        listener: Option<TcpListener>,
        stream: Option<TcpStream>,
    },
}

/// Largest number of other peers named in [`Link::other_peers`] (more are counted in the last
/// slot's total only).
pub const MAX_OTHER_PEERS: usize = 16;
/// Largest backlog of bytes waiting for a TCP socket \[B\].
pub const MAX_TX_BACKLOG: usize = 256 * 1024;

/// A MAVLink 2 link: a transport, a decoder and an encoder.
pub struct Link {
    transport: Transport,
    /// The decoder (its `stats` count what was dropped).
    pub decoder: Decoder,
    /// The encoder.
    pub encoder: Encoder,
    /// Frames that could not be sent (no peer yet, a send error, or the TCP backlog full).
    pub send_failures: u64,
    /// Peers other than the link's (udpin: after the first; udpout: other than the target) that
    /// sent datagrams, with how many (the first [`MAX_OTHER_PEERS`] named).
    pub other_peers: Vec<(SocketAddr, u64)>,
    /// Datagrams from other peers.
    pub other_peer_datagrams: u64,
    buf: Vec<u8>,
    /// Bytes the TCP socket has not taken yet (always whole frames once flushed).
    tx: Vec<u8>,
}

impl std::fmt::Debug for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Link").field("decoder", &self.decoder).finish()
    }
}

impl Link {
    /// Opens a link; with a key, everything sent is signed and only frames signed with it are
    /// accepted.
    pub fn open(
        address: &str,
        system_id: u8,
        component_id: u8,
        key: Option<&[u8; 32]>,
    ) -> Result<Self, String> {
        let a = Address::parse(address)?;
        let io = |e: io::Error| format!("`{address}`: {e}");
        let transport = match a {
            Address::UdpIn(addr) => {
                let sock = UdpSocket::bind(addr).map_err(io)?;
                sock.set_nonblocking(true).map_err(io)?;
                Transport::Udp { sock, peer: None, fixed: false }
            }
            Address::UdpOut(addr) => {
                let local: SocketAddr = if addr.is_ipv4() {
                    "0.0.0.0:0".parse().expect("literal")
                } else {
                    "[::]:0".parse().expect("literal")
                };
                let sock = UdpSocket::bind(local).map_err(io)?;
                sock.set_nonblocking(true).map_err(io)?;
                Transport::Udp { sock, peer: Some(addr), fixed: true }
            }
            Address::TcpIn(addr) => {
                let l = TcpListener::bind(addr).map_err(io)?;
                l.set_nonblocking(true).map_err(io)?;
                Transport::Tcp { listener: Some(l), stream: None }
            }
            Address::TcpOut(addr) => {
                let s = TcpStream::connect_timeout(&addr, Duration::from_secs(5)).map_err(io)?;
                s.set_nonblocking(true).map_err(io)?;
                s.set_nodelay(true).map_err(io)?;
                Transport::Tcp { listener: None, stream: Some(s) }
            }
        };
        Ok(Self {
            transport,
            decoder: Decoder::new(key),
            encoder: Encoder::new(system_id, component_id, key),
            send_failures: 0,
            other_peers: Vec::new(),
            other_peer_datagrams: 0,
            buf: vec![0u8; 65536],
            tx: Vec::new(),
        })
    }

    /// Whether a peer is known (something to send to).
    pub fn has_peer(&self) -> bool {
        match &self.transport {
            Transport::Udp { peer, .. } => peer.is_some(),
            Transport::Tcp { stream, .. } => stream.is_some(),
        }
    }

    /// Reads everything waiting (without blocking) into `out`.
    pub fn poll(&mut self, out: &mut Vec<(MavHeader, MavMessage)>) {
        match &mut self.transport {
            Transport::Udp { sock, peer, fixed } => {
                while let Ok((n, from)) = sock.recv_from(&mut self.buf) {
                    let before = self.decoder.stats.accepted;
                    self.decoder.decode_datagram(&self.buf[..n], out);
                    let valid = self.decoder.stats.accepted > before;
                    match *peer {
                        // udpin: the first peer with a valid frame becomes the link's.
                        None if valid && !*fixed => *peer = Some(from),
                        Some(p) if p == from => {}
                        None => {}
                        Some(_) => {
                            self.other_peer_datagrams += 1;
                            note_peer(&mut self.other_peers, from);
                        }
                    }
                }
            }
            Transport::Tcp { listener, stream } => {
                if stream.is_none()
                    && let Some(l) = listener
                    && let Ok((s, _)) = l.accept()
                {
                    let _ = s.set_nonblocking(true);
                    let _ = s.set_nodelay(true);
                    *stream = Some(s);
                }
                let mut closed = false;
                if let Some(s) = stream {
                    loop {
                        match s.read(&mut self.buf) {
                            Ok(0) => {
                                closed = true;
                                break;
                            }
                            Ok(n) => self.decoder.decode_stream(&self.buf[..n], out),
                            Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                            Err(_) => {
                                closed = true;
                                break;
                            }
                        }
                    }
                }
                if closed {
                    self.decoder.finish_stream();
                    *stream = None;
                    self.tx.clear();
                }
            }
        }
        self.flush();
    }

    /// Writes what the TCP socket will take of the backlog (never blocks).
    fn flush(&mut self) {
        if let Transport::Tcp { stream: Some(s), .. } = &mut self.transport {
            let n = write_some(s, &self.tx);
            self.tx.drain(..n);
        }
    }

    /// Waits up to `timeout` for at least one message (polling every millisecond).
    pub fn recv_timeout(&mut self, timeout: Duration, out: &mut Vec<(MavHeader, MavMessage)>) {
        let end = Instant::now() + timeout;
        loop {
            let n = out.len();
            self.poll(out);
            if out.len() > n || Instant::now() >= end {
                return;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Sends a message from the default component.
    pub fn send(&mut self, msg: &MavMessage) {
        let c = self.encoder.component_id;
        self.send_from(c, msg);
    }

    /// Sends a message from component `component_id`.
    pub fn send_from(&mut self, component_id: u8, msg: &MavMessage) {
        let raw = self.encoder.encode_from(component_id, msg);
        self.send_raw(&raw);
    }

    /// Answers a command the dialect does not know (see [`UnknownCommand`]) with a COMMAND_ACK
    /// from `component_id`.
    pub fn send_command_ack_raw(
        &mut self,
        component_id: u8,
        c: &UnknownCommand,
        result: mavlink::dialects::common::MavResult,
    ) {
        let to = (c.header.system_id.min(255) as u8, c.header.component_id);
        let raw = self.encoder.encode_command_ack_raw(component_id, c.command, result, to);
        self.send_raw(&raw);
    }

    fn send_raw(&mut self, raw: &MAVLinkV2MessageRaw) {
        let bytes = raw.raw_bytes();
        let ok = match &mut self.transport {
            Transport::Udp { sock, peer: Some(p), .. } => sock.send_to(bytes, *p).is_ok(),
            Transport::Udp { peer: None, .. } => false,
            Transport::Tcp { stream: Some(s), .. } => {
                // Whole frames only: a frame the backlog cannot hold is dropped, not cut.
                if self.tx.len() + bytes.len() > MAX_TX_BACKLOG {
                    false
                } else {
                    self.tx.extend_from_slice(bytes);
                    let n = write_some(s, &self.tx);
                    self.tx.drain(..n);
                    true
                }
            }
            Transport::Tcp { stream: None, .. } => false,
        };
        if !ok {
            self.send_failures += 1;
        }
    }
}

/// Writes as much of `bytes` as `w` takes without blocking; returns how many. A write error other
/// than `WouldBlock`/`Interrupted` counts as everything written (the connection is lost; the
/// next read notices).
fn write_some(w: &mut impl Write, bytes: &[u8]) -> usize {
    let mut done = 0;
    while done < bytes.len() {
        match w.write(&bytes[done..]) {
            Ok(0) => return bytes.len(),
            Ok(n) => done += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
            Err(_) => return bytes.len(),
        }
    }
    done
}

/// Counts a datagram from `from` among the other peers.
fn note_peer(peers: &mut Vec<(SocketAddr, u64)>, from: SocketAddr) {
    if let Some(e) = peers.iter_mut().find(|e| e.0 == from) {
        e.1 += 1;
    } else if peers.len() < MAX_OTHER_PEERS {
        peers.push((from, 1));
    } else if let Some(last) = peers.last_mut() {
        last.1 += 1;
    }
}

/// The id of a message (for counters and logs).
pub fn message_id(m: &MavMessage) -> u32 {
    m.message_id()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{HEARTBEAT_DATA, MavAutopilot, MavModeFlag, MavState, MavType};

    fn heartbeat() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 6 << 16,
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            system_status: MavState::MAV_STATE_STANDBY,
            mavlink_version: 3,
        })
    }

    #[test]
    fn encode_decode_round_trip_plain_and_signed() {
        let key = [7u8; 32];
        for k in [None, Some(&key)] {
            let mut e = Encoder::new(1, 1, k);
            let mut d = Decoder::new(k);
            let mut out = Vec::new();
            for _ in 0..3 {
                let raw = e.encode(&heartbeat());
                d.decode_datagram(raw.raw_bytes(), &mut out);
            }
            assert_eq!(out.len(), 3, "{:?}", d.stats);
            assert_eq!(out[2].0.sequence, 2);
            assert_eq!(out[0].1, heartbeat());
        }
    }

    #[test]
    fn a_key_refuses_unsigned_and_wrongly_signed_frames() {
        let key = [7u8; 32];
        let mut d = Decoder::new(Some(&key));
        let mut out = Vec::new();
        let unsigned = Encoder::new(1, 1, None).encode(&heartbeat());
        d.decode_datagram(unsigned.raw_bytes(), &mut out);
        let wrong = Encoder::new(1, 1, Some(&[8u8; 32])).encode(&heartbeat());
        d.decode_datagram(wrong.raw_bytes(), &mut out);
        assert!(out.is_empty());
        assert_eq!(d.stats.unsigned, 1);
        assert_eq!(d.stats.bad_signature, 1);
        // Without a key, signed frames are accepted (their signature unchecked).
        let mut d = Decoder::new(None);
        d.decode_datagram(wrong.raw_bytes(), &mut out);
        assert_eq!(out.len(), 1);
    }

    #[test]
    fn a_replayed_signed_frame_is_refused() {
        let key = [3u8; 32];
        let raw = Encoder::new(1, 1, Some(&key)).encode(&heartbeat());
        let mut d = Decoder::new(Some(&key));
        let mut out = Vec::new();
        d.decode_datagram(raw.raw_bytes(), &mut out);
        d.decode_datagram(raw.raw_bytes(), &mut out);
        assert_eq!(out.len(), 1);
        assert_eq!(d.stats.bad_signature, 1);
    }

    #[test]
    fn stream_frames_split_anywhere_decode_once() {
        let mut e = Encoder::new(1, 1, None);
        let mut bytes = Vec::new();
        for _ in 0..5 {
            bytes.extend_from_slice(e.encode(&heartbeat()).raw_bytes());
        }
        for cut in 1..bytes.len() {
            let mut d = Decoder::new(None);
            let mut out = Vec::new();
            d.decode_stream(&bytes[..cut], &mut out);
            d.decode_stream(&bytes[cut..], &mut out);
            assert_eq!(out.len(), 5, "cut at {cut}: {:?}", d.stats);
        }
    }

    /// A COMMAND_LONG carrying command id `id` (the dialect need not know it), unsigned.
    fn command_long_raw(id: u16) -> MAVLinkV2MessageRaw {
        use mavlink::dialects::common::{COMMAND_LONG_DATA, MavCmd};
        let m = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: 1.0,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        });
        let mut raw = Encoder::new(255, 190, None).encode(&m);
        let len = usize::from(raw.payload_length());
        assert_eq!(len, 32, "payload up to the target component");
        let b = raw.as_mut_slice();
        b[10 + 28..10 + 30].copy_from_slice(&id.to_le_bytes());
        let crc = mavlink::calculate_crc(&b[1..10 + len], MavMessage::extra_crc(MSG_COMMAND_LONG));
        b[10 + len..12 + len].copy_from_slice(&crc.to_le_bytes());
        raw
    }

    /// A command id outside the dialect is handed on (to be answered UNSUPPORTED), not dropped;
    /// a known one parses as usual.
    #[test]
    fn unknown_command_ids_are_handed_on() {
        assert!(known_command(400));
        assert!(!known_command(31999));
        let mut d = Decoder::new(None);
        let mut out = Vec::new();
        d.decode_datagram(command_long_raw(31999).raw_bytes(), &mut out);
        assert!(out.is_empty());
        let u = d.take_unknown_commands();
        assert_eq!(u.len(), 1, "{:?}", d.stats);
        assert_eq!((u[0].command, u[0].target_system, u[0].target_component), (31999, 1, 1));
        assert_eq!((u[0].header.system_id, u[0].header.component_id), (255, 190));
        assert_eq!(d.stats.unknown_commands, 1);
        assert_eq!(d.stats.unparseable, 0);
        assert!(d.take_unknown_commands().is_empty());
        d.decode_datagram(command_long_raw(400).raw_bytes(), &mut out);
        assert_eq!(out.len(), 1);
        // A flood is bounded: beyond 64 waiting, the rest is counted as unparseable.
        for _ in 0..100 {
            d.decode_datagram(command_long_raw(31999).raw_bytes(), &mut out);
        }
        assert_eq!(d.take_unknown_commands().len(), 64);
        assert_eq!(d.stats.unparseable, 36);
    }

    /// The raw COMMAND_ACK for an unknown id has a valid checksum, the id and result in its
    /// payload, and (with a key) a signature the peer accepts.
    #[test]
    fn command_ack_for_unknown_ids() {
        use mavlink::dialects::common::MavResult;
        let key = [5u8; 32];
        for k in [None, Some(&key)] {
            let mut e = Encoder::new(1, 1, k);
            let raw =
                e.encode_command_ack_raw(1, 31999, MavResult::MAV_RESULT_UNSUPPORTED, (255, 190));
            assert!(raw.has_valid_crc::<MavMessage>());
            assert_eq!(raw.message_id(), MSG_COMMAND_ACK);
            let p = raw.payload();
            assert_eq!(u16::from_le_bytes([p[0], p[1]]), 31999);
            assert_eq!(p[2], MavResult::MAV_RESULT_UNSUPPORTED as u8);
            if let Some(k) = k {
                assert!(signing_data(k).verify_signature(&raw));
            }
        }
    }

    #[test]
    fn key_files() {
        let hex = "00112233445566778899aabbccddeeff00112233445566778899AABBCCDDEEFF";
        let k = parse_key_hex(hex).unwrap();
        assert_eq!(k[1], 0x11);
        assert_eq!(k[31], 0xff);
        assert!(parse_key_hex(&hex[..63]).unwrap_err().contains("64 hexadecimal"));
        assert!(parse_key_hex(&hex.replace('0', "g")).is_err());
    }

    #[test]
    fn addresses() {
        assert_eq!(
            Address::parse("udpin:127.0.0.1:14540").unwrap(),
            Address::UdpIn("127.0.0.1:14540".parse().unwrap())
        );
        assert!(matches!(Address::parse("udpout://127.0.0.1:1").unwrap(), Address::UdpOut(_)));
        assert!(Address::parse("serial:/dev/x:57600").is_err());
        assert!(Address::parse("udpin:nohost").is_err());
    }

    /// A stray 0xFE (MAVLink 1 marker) before a frame costs one garbage byte, not the frames
    /// within the 263 bytes after it.
    #[test]
    fn stray_v1_marker_does_not_swallow_frames() {
        let mut e = Encoder::new(1, 1, None);
        let mut d = Decoder::new(None);
        let mut bytes = vec![0xFE, 200];
        for _ in 0..3 {
            bytes.extend_from_slice(e.encode(&heartbeat()).raw_bytes());
        }
        let mut out = Vec::new();
        d.decode_datagram(&bytes, &mut out);
        assert_eq!(out.len(), 3, "{:?}", d.stats);
        assert_eq!(d.stats.mavlink1, 0);
    }

    /// A valid MAVLink 1 frame (CRC checked) is still skipped whole and counted.
    #[test]
    fn valid_v1_frame_is_skipped_whole() {
        // HEARTBEAT v1: len 9, seq 0, sys 1, comp 1, id 0, payload, CRC with CRC_EXTRA 50.
        let mut f = vec![0xFE, 9, 0, 1, 1, 0, 0, 0, 0, 0, 2, 12, 0, 3, 3];
        let crc = crc_x25(crc_x25(0xffff, &f[1..]), &[MavMessage::extra_crc(0)]);
        f.extend_from_slice(&crc.to_le_bytes());
        let mut e = Encoder::new(1, 1, None);
        f.extend_from_slice(e.encode(&heartbeat()).raw_bytes());
        let mut d = Decoder::new(None);
        let mut out = Vec::new();
        d.decode_datagram(&f, &mut out);
        assert_eq!(
            (out.len(), d.stats.mavlink1, d.stats.garbage_bytes),
            (1, 1, 0),
            "{:?}",
            d.stats
        );
    }

    fn udp(addr: &str) -> UdpSocket {
        let s = UdpSocket::bind(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_millis(200))).unwrap();
        s
    }

    /// udpin keeps its first peer: a third socket's heartbeats do not take the link; they are
    /// counted and named.
    #[test]
    fn udpin_keeps_its_first_peer() {
        let probe = udp("127.0.0.1:0");
        let port = probe.local_addr().unwrap().port();
        drop(probe);
        let mut link = Link::open(&format!("udpin:127.0.0.1:{port}"), 1, 1, None).unwrap();
        let first = udp("127.0.0.1:0");
        let third = udp("127.0.0.1:0");
        let mut e = Encoder::new(255, 190, None);
        let to = format!("127.0.0.1:{port}");
        first.send_to(e.encode(&heartbeat()).raw_bytes(), &to).unwrap();
        let mut out = Vec::new();
        link.recv_timeout(Duration::from_secs(1), &mut out);
        for _ in 0..5 {
            third.send_to(e.encode(&heartbeat()).raw_bytes(), &to).unwrap();
        }
        std::thread::sleep(Duration::from_millis(50));
        link.poll(&mut out);
        link.send(&heartbeat());
        let mut buf = [0u8; 300];
        assert!(first.recv_from(&mut buf).is_ok(), "the first peer still gets the frames");
        assert!(third.recv_from(&mut buf).is_err(), "the third peer gets nothing");
        assert_eq!(link.other_peer_datagrams, 5);
        assert_eq!(link.other_peers, vec![(third.local_addr().unwrap(), 5)]);
    }

    /// udpout keeps its target whoever else sends to its port.
    #[test]
    fn udpout_keeps_its_target() {
        let target = udp("127.0.0.1:0");
        let ta = target.local_addr().unwrap();
        let mut link = Link::open(&format!("udpout:{ta}"), 1, 1, None).unwrap();
        link.send(&heartbeat());
        let mut buf = [0u8; 300];
        let (_, link_addr) = target.recv_from(&mut buf).unwrap();
        let third = udp("127.0.0.1:0");
        let mut e = Encoder::new(9, 1, None);
        third.send_to(e.encode(&heartbeat()).raw_bytes(), link_addr).unwrap();
        std::thread::sleep(Duration::from_millis(50));
        let mut out = Vec::new();
        link.poll(&mut out);
        link.send(&heartbeat());
        assert!(target.recv_from(&mut buf).is_ok());
        assert!(third.recv_from(&mut buf).is_err());
        assert_eq!(link.other_peer_datagrams, 1);
    }

    /// A writer that takes at most `chunk` bytes per call and then refuses (`WouldBlock`) once
    /// `capacity` bytes are taken: a non-blocking socket whose peer does not read.
    struct Choked {
        taken: Vec<u8>,
        chunk: usize,
        capacity: usize,
    }

    impl Write for Choked {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            let room = self.capacity - self.taken.len();
            if room == 0 {
                return Err(io::ErrorKind::WouldBlock.into());
            }
            let n = b.len().min(self.chunk).min(room);
            self.taken.extend_from_slice(&b[..n]);
            Ok(n)
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    /// `write_some` reports how much a choked writer took (partial writes summed, `WouldBlock`
    /// stops it), so the rest of the frame stays in the backlog: `write_all` would return the
    /// error with part of the frame written and the rest lost.
    #[test]
    fn write_some_stops_at_would_block_and_says_how_much() {
        let frame = Encoder::new(1, 1, None).encode(&heartbeat());
        let bytes = frame.raw_bytes();
        let mut w = Choked { taken: Vec::new(), chunk: 5, capacity: 12 };
        assert_eq!(write_some(&mut w, bytes), 12);
        assert_eq!(w.taken, bytes[..12]);
        w.capacity = 100;
        assert_eq!(write_some(&mut w, &bytes[12..]), bytes.len() - 12);
        assert_eq!(w.taken, bytes);
    }

    /// A non-blocking TCP link whose peer stops reading: sends beyond what the kernel buffers
    /// never leave a frame cut in the stream. What the socket does not take waits in the backlog,
    /// whole frames beyond it are dropped and counted; once the peer reads again, every frame it
    /// gets decodes (no truncated, bad-CRC or garbage bytes), and received + dropped = sent.
    #[test]
    fn tcp_sends_never_stop_mid_frame_on_would_block() {
        let probe = TcpListener::bind("127.0.0.1:0").unwrap();
        let port = probe.local_addr().unwrap().port();
        drop(probe);
        let mut link = Link::open(&format!("tcpin:127.0.0.1:{port}"), 1, 1, None).unwrap();
        let mut peer = TcpStream::connect(("127.0.0.1", port)).unwrap();
        let mut out = Vec::new();
        let t0 = Instant::now();
        while !link.has_peer() && t0.elapsed() < Duration::from_secs(5) {
            link.poll(&mut out);
            std::thread::sleep(Duration::from_millis(1));
        }
        assert!(link.has_peer());
        // Until the kernel's buffers and the backlog are full and whole frames are dropped.
        let mut n: u64 = 0;
        while link.send_failures < 100 && n < 10_000_000 {
            link.send(&heartbeat());
            n += 1;
        }
        let backlog = link.tx.len();
        peer.set_read_timeout(Some(Duration::from_millis(200))).unwrap();
        let mut d = Decoder::new(None);
        let mut buf = vec![0u8; 1 << 16];
        let mut got = Vec::new();
        let t0 = Instant::now();
        while d.stats.accepted + link.send_failures < n && t0.elapsed() < Duration::from_secs(30) {
            link.poll(&mut out); // flushes the backlog as the peer drains the socket
            match peer.read(&mut buf) {
                Ok(0) => break,
                Ok(k) => d.decode_stream(&buf[..k], &mut got),
                // Nothing more in the socket and nothing waiting: all that was sent is read.
                Err(_) if link.tx.is_empty() => break,
                Err(_) => {}
            }
            got.clear();
        }
        assert_eq!(d.stats.garbage_bytes + d.stats.dropped_frames(), 0, "{:?}", d.stats);
        assert_eq!(d.stats.accepted + link.send_failures, n, "{:?}", d.stats);
        assert!(backlog > 0, "the socket refused some bytes (WouldBlock)");
        assert!(link.tx.is_empty());
    }
}
