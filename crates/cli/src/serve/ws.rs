//! The WebSocket protocol (RFC 6455), server side, as little of it as the live page needs:
//! the opening handshake, text frames out, text/ping/close frames in (masked, as clients must
//! send them; unfragmented), and nothing else (no extensions, no binary messages).

use std::io::{self, Read, Write};

/// The GUID of RFC 6455 section 1.3, appended to the client's key.
const GUID: &str = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";

/// The largest message a client may send [bytes]: the page's are under 300.
pub const MAX_MESSAGE: u64 = 64 * 1024;

/// `Sec-WebSocket-Accept` for a client's `Sec-WebSocket-Key`.
pub fn accept_key(key: &str) -> String {
    let mut s = key.trim().as_bytes().to_vec();
    s.extend_from_slice(GUID.as_bytes());
    gid_viewer::base64(&sha1(&s))
}

/// The server's answer to an upgrade request carrying `key`.
pub fn handshake_response(key: &str) -> String {
    format!(
        "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Accept: {}\r\n\r\n",
        accept_key(key)
    )
}

/// Writes one unmasked text frame.
pub fn write_text(w: &mut impl Write, text: &str) -> io::Result<()> {
    write_frame(w, 0x1, text.as_bytes())
}

/// Writes a close frame (status 1001, going away).
pub fn write_close(w: &mut impl Write) -> io::Result<()> {
    write_frame(w, 0x8, &1001u16.to_be_bytes())
}

fn write_frame(w: &mut impl Write, opcode: u8, payload: &[u8]) -> io::Result<()> {
    let mut head = Vec::with_capacity(10);
    head.push(0x80 | opcode);
    let n = payload.len();
    if n < 126 {
        head.push(n as u8);
    } else if n <= 0xffff {
        head.push(126);
        head.extend_from_slice(&(n as u16).to_be_bytes());
    } else {
        head.push(127);
        head.extend_from_slice(&(n as u64).to_be_bytes());
    }
    w.write_all(&head)?;
    w.write_all(payload)?;
    w.flush()
}

/// What a client sent.
#[derive(Debug, PartialEq)]
pub enum Incoming {
    /// A text message.
    Text(String),
    /// A ping, with its payload (to be answered by a pong).
    Ping(Vec<u8>),
    /// The client closes the connection.
    Close,
}

/// Reads the next frame; a pong is skipped. Errors on what this server does not take (an
/// unmasked, fragmented, binary or oversized frame, text that is not UTF-8).
pub fn read_message(r: &mut impl Read) -> io::Result<Incoming> {
    let bad = |why: &str| io::Error::new(io::ErrorKind::InvalidData, why.to_string());
    loop {
        let mut h = [0u8; 2];
        r.read_exact(&mut h)?;
        let (fin, opcode, masked) = (h[0] & 0x80 != 0, h[0] & 0x0f, h[1] & 0x80 != 0);
        let mut len = u64::from(h[1] & 0x7f);
        if len == 126 {
            let mut b = [0u8; 2];
            r.read_exact(&mut b)?;
            len = u64::from(u16::from_be_bytes(b));
        } else if len == 127 {
            let mut b = [0u8; 8];
            r.read_exact(&mut b)?;
            len = u64::from_be_bytes(b);
        }
        if !masked {
            return Err(bad("a client frame must be masked (RFC 6455 section 5.1)"));
        }
        if !fin || opcode == 0x0 {
            return Err(bad("fragmented messages are not taken"));
        }
        if len > MAX_MESSAGE {
            return Err(bad("message too large"));
        }
        let mut mask = [0u8; 4];
        r.read_exact(&mut mask)?;
        let mut payload = vec![0u8; len as usize];
        r.read_exact(&mut payload)?;
        for (i, b) in payload.iter_mut().enumerate() {
            *b ^= mask[i % 4];
        }
        match opcode {
            0x1 => {
                return String::from_utf8(payload)
                    .map(Incoming::Text)
                    .map_err(|_| bad("a text frame that is not UTF-8"))
            }
            0x8 => return Ok(Incoming::Close),
            0x9 => return Ok(Incoming::Ping(payload)),
            0xA => continue,
            _ => return Err(bad("binary and reserved opcodes are not taken")),
        }
    }
}

/// Answers a ping.
pub fn write_pong(w: &mut impl Write, payload: &[u8]) -> io::Result<()> {
    write_frame(w, 0xA, payload)
}

/// SHA-1 (FIPS 180-4), for the handshake only (not for security).
fn sha1(data: &[u8]) -> [u8; 20] {
    let mut h: [u32; 5] = [0x67452301, 0xEFCDAB89, 0x98BADCFE, 0x10325476, 0xC3D2E1F0];
    let mut msg = data.to_vec();
    let bits = (data.len() as u64).wrapping_mul(8);
    msg.push(0x80);
    while msg.len() % 64 != 56 {
        msg.push(0);
    }
    msg.extend_from_slice(&bits.to_be_bytes());
    for block in msg.chunks_exact(64) {
        let mut w = [0u32; 80];
        for (i, c) in block.chunks_exact(4).enumerate() {
            w[i] = u32::from_be_bytes([c[0], c[1], c[2], c[3]]);
        }
        for i in 16..80 {
            w[i] = (w[i - 3] ^ w[i - 8] ^ w[i - 14] ^ w[i - 16]).rotate_left(1);
        }
        let [mut a, mut b, mut c, mut d, mut e] = h;
        for (i, wi) in w.iter().enumerate() {
            let (f, k) = match i {
                0..=19 => ((b & c) | (!b & d), 0x5A827999),
                20..=39 => (b ^ c ^ d, 0x6ED9EBA1),
                40..=59 => ((b & c) | (b & d) | (c & d), 0x8F1BBCDC),
                _ => (b ^ c ^ d, 0xCA62C1D6),
            };
            let t = a
                .rotate_left(5)
                .wrapping_add(f)
                .wrapping_add(e)
                .wrapping_add(k)
                .wrapping_add(*wi);
            e = d;
            d = c;
            c = b.rotate_left(30);
            b = a;
            a = t;
        }
        for (x, y) in h.iter_mut().zip([a, b, c, d, e]) {
            *x = x.wrapping_add(y);
        }
    }
    let mut out = [0u8; 20];
    for (i, x) in h.iter().enumerate() {
        out[4 * i..4 * i + 4].copy_from_slice(&x.to_be_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(b: &[u8]) -> String {
        b.iter().map(|x| format!("{x:02x}")).collect()
    }

    #[test]
    fn sha1_matches_fips_180_vectors() {
        assert_eq!(
            hex(&sha1(b"abc")),
            "a9993e364706816aba3e25717850c26c9cd0d89d"
        );
        assert_eq!(hex(&sha1(b"")), "da39a3ee5e6b4b0d3255bfef95601890afd80709");
        assert_eq!(
            hex(&sha1(
                b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"
            )),
            "84983e441c3bd26ebaae4aa1f95129e5e54670f1"
        );
        let million = vec![b'a'; 1_000_000];
        assert_eq!(
            hex(&sha1(&million)),
            "34aa973cd4c4daa4f61eeb2bdbad27316534016f"
        );
    }

    #[test]
    fn handshake_matches_rfc6455_example() {
        // RFC 6455 section 1.3.
        assert_eq!(
            accept_key("dGhlIHNhbXBsZSBub25jZQ=="),
            "s3pPLMBiTxaQ9kYGzzhZRbK+xOo="
        );
    }

    /// A client's frame: masked, as RFC 6455 section 5.3 has it.
    fn client_frame(opcode: u8, payload: &[u8]) -> Vec<u8> {
        let mask = [0x37, 0xfa, 0x21, 0x3d];
        let mut f = vec![0x80 | opcode];
        match payload.len() {
            n if n < 126 => f.push(0x80 | n as u8),
            n => {
                f.push(0x80 | 126);
                f.extend_from_slice(&(n as u16).to_be_bytes());
            }
        }
        f.extend_from_slice(&mask);
        f.extend(payload.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
        f
    }

    #[test]
    fn reads_masked_frames_of_every_length_form() {
        // RFC 6455 section 5.7's masked "Hello".
        let hello = [
            0x81, 0x85, 0x37, 0xfa, 0x21, 0x3d, 0x7f, 0x9f, 0x4d, 0x51, 0x58,
        ];
        assert_eq!(
            read_message(&mut &hello[..]).unwrap(),
            Incoming::Text("Hello".into())
        );
        let long = "x".repeat(300);
        let mut bytes = client_frame(0xA, b"pong skipped");
        bytes.extend(client_frame(0x1, long.as_bytes()));
        bytes.extend(client_frame(0x9, b"hi"));
        bytes.extend(client_frame(0x8, &[]));
        let mut r = &bytes[..];
        assert_eq!(read_message(&mut r).unwrap(), Incoming::Text(long));
        assert_eq!(
            read_message(&mut r).unwrap(),
            Incoming::Ping(b"hi".to_vec())
        );
        assert_eq!(read_message(&mut r).unwrap(), Incoming::Close);
    }

    #[test]
    fn refuses_unmasked_binary_and_fragmented_frames() {
        assert!(read_message(&mut &[0x81u8, 0x01, b'a'][..]).is_err());
        assert!(read_message(&mut &client_frame(0x2, b"ab")[..]).is_err());
        let mut frag = client_frame(0x1, b"ab");
        frag[0] &= 0x7f;
        assert!(read_message(&mut &frag[..]).is_err());
    }

    #[test]
    fn writes_the_three_length_forms() {
        for (n, head) in [(5usize, 2usize), (300, 4), (70_000, 10)] {
            let mut out = Vec::new();
            write_text(&mut out, &"y".repeat(n)).unwrap();
            assert_eq!(out.len(), head + n, "payload {n}");
            assert_eq!(out[0], 0x81);
            assert_eq!(out[1] & 0x80, 0, "server frames are not masked");
        }
    }
}
