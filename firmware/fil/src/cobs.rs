//! Consistent Overhead Byte Stuffing: a frame's bytes without any 0x00, so that one 0x00
//! delimits frames and a corrupted byte costs at most the frame it is in.

/// The largest payload a frame may carry (bytes).
pub const MAX_PAYLOAD: usize = 96;
/// The largest COBS encoding of [`MAX_PAYLOAD`] bytes (one code byte per 254 and one more).
pub const MAX_ENCODED: usize = MAX_PAYLOAD + MAX_PAYLOAD / 254 + 1;

/// Encodes `src` into `dst` (no delimiter); the encoded length, or `None` if `dst` is too
/// short.
pub fn encode(src: &[u8], dst: &mut [u8]) -> Option<usize> {
    let mut code_at = 0usize;
    let mut out = 1usize;
    let mut code = 1u8;
    for &b in src {
        if b == 0 {
            *dst.get_mut(code_at)? = code;
            code_at = out;
            out += 1;
            code = 1;
        } else {
            *dst.get_mut(out)? = b;
            out += 1;
            code += 1;
            if code == 0xFF {
                *dst.get_mut(code_at)? = code;
                code_at = out;
                out += 1;
                code = 1;
            }
        }
    }
    *dst.get_mut(code_at)? = code;
    Some(out)
}

/// Decodes `src` (one frame without its delimiter) into `dst`; the decoded length, or
/// `None` if `src` is no valid encoding (a zero byte, a code running past the end) or
/// `dst` is too short.
pub fn decode(src: &[u8], dst: &mut [u8]) -> Option<usize> {
    let mut out = 0usize;
    let mut it = src.iter();
    while let Some(&code) = it.next() {
        if code == 0 {
            return None;
        }
        for _ in 1..code {
            let b = *it.next()?;
            if b == 0 {
                return None;
            }
            *dst.get_mut(out)? = b;
            out += 1;
        }
        if code != 0xFF && !it.as_slice().is_empty() {
            *dst.get_mut(out)? = 0;
            out += 1;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn enc(src: &[u8]) -> ([u8; 400], usize) {
        let mut d = [0u8; 400];
        let n = encode(src, &mut d).unwrap();
        (d, n)
    }

    #[test]
    fn published_vectors() {
        // The examples of Cheshire and Baker's paper / the Wikipedia table.
        let cases: [(&[u8], &[u8]); 6] = [
            (&[0x00], &[0x01, 0x01]),
            (&[0x00, 0x00], &[0x01, 0x01, 0x01]),
            (&[0x00, 0x11, 0x00], &[0x01, 0x02, 0x11, 0x01]),
            (&[0x11, 0x22, 0x00, 0x33], &[0x03, 0x11, 0x22, 0x02, 0x33]),
            (&[0x11, 0x22, 0x33, 0x44], &[0x05, 0x11, 0x22, 0x33, 0x44]),
            (&[0x11, 0x00, 0x00, 0x00], &[0x02, 0x11, 0x01, 0x01, 0x01]),
        ];
        for (raw, coded) in cases {
            let (d, n) = enc(raw);
            assert_eq!(&d[..n], coded, "encode {raw:02x?}");
            let mut back = [0u8; 400];
            let m = decode(coded, &mut back).unwrap();
            assert_eq!(&back[..m], raw, "decode {coded:02x?}");
        }
    }

    #[test]
    fn runs_of_254_and_more_round_trip() {
        let mut raw = [0u8; 400];
        for (i, b) in raw.iter_mut().enumerate() {
            *b = (i % 255 + 1) as u8;
        }
        for len in [0, 1, 253, 254, 255, 256, 299] {
            let (d, n) = enc(&raw[..len]);
            assert!(d[..n].iter().all(|&b| b != 0));
            let mut back = [0u8; 400];
            let m = decode(&d[..n], &mut back).unwrap();
            assert_eq!(&back[..m], &raw[..len]);
        }
        // 254 non-zero bytes: one full block, 0xFF code.
        let (d, n) = enc(&raw[..254]);
        assert_eq!(d[0], 0xFF);
        assert_eq!(n, 256);
    }

    #[test]
    fn bad_encodings_are_refused() {
        let mut out = [0u8; 8];
        assert_eq!(decode(&[0x03, 0x11], &mut out), None, "code past the end");
        assert_eq!(decode(&[0x02, 0x00], &mut out), None, "a zero inside");
        assert_eq!(decode(&[0x00], &mut out), None, "a zero code");
        assert_eq!(
            decode(&[0x0A, 1, 2, 3, 4, 5, 6, 7, 8, 9], &mut out),
            None,
            "too long"
        );
        assert_eq!(encode(&[1, 2, 3], &mut out[..3]), None, "dst too short");
    }

    /// The receiver's decode as the bytes arrive ([`crate::Rx`]) refuses exactly what the
    /// receiver of a whole frame did (a frame longer than [`MAX_ENCODED`], or one that
    /// `decode` refuses into [`MAX_PAYLOAD`] bytes) and otherwise gives `decode`'s bytes
    /// and their CRC: on valid frames, frames with a corrupted byte, random bytes and
    /// frames too long.
    #[test]
    fn the_receivers_decode_is_decode() {
        use omrctl_core::crc::Crc32;
        let mut seed = 0x1234_5678u32;
        let mut next = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 24) as u8
        };
        let (mut valid, mut refused, mut long) = (0, 0, 0);
        let mut rx = crate::Rx::new();
        for round in 0..20_000 {
            let len = usize::from(next()) % (MAX_ENCODED + 40);
            let mut src = [0u8; 400];
            let mut src_len = len;
            if round % 2 == 0 {
                // A valid encoding of a payload with some zeros, then maybe one byte hit.
                let mut raw = [0u8; MAX_PAYLOAD + 40];
                let m = len.min(raw.len());
                for b in raw.iter_mut().take(m) {
                    *b = if next() < 40 { 0 } else { next() };
                }
                let n = encode(&raw[..m], &mut src).unwrap();
                src_len = n;
                if round % 4 == 0 && n > 0 {
                    let at = usize::from(next()) % n;
                    src[at] = next();
                }
            } else {
                for b in src.iter_mut().take(len) {
                    *b = next();
                }
            }
            // A zero on the wire is a delimiter: a frame's bytes are the others.
            for b in src.iter_mut().take(src_len) {
                if *b == 0 {
                    *b = 1 + next() % 255;
                }
            }
            let frame = &src[..src_len];
            let mut want = [0u8; MAX_PAYLOAD];
            let r = if frame.len() > MAX_ENCODED {
                long += 1;
                None
            } else {
                decode(frame, &mut want)
            };
            for &b in frame {
                assert!(!rx.push(b));
            }
            assert_eq!(
                rx.push(0),
                !frame.is_empty(),
                "a delimiter ends a non-empty frame"
            );
            let got = rx.take();
            match r {
                Some(m) => {
                    let (bytes, sum) = got.expect("refused a frame decode accepts");
                    assert_eq!(bytes, &want[..m]);
                    let mut c = Crc32::new();
                    c.update(&want[..m]);
                    assert_eq!(sum, c);
                    valid += 1;
                }
                None => {
                    assert!(got.is_err(), "accepted {frame:02x?}");
                    refused += 1;
                }
            }
        }
        assert!(
            valid > 4000 && refused > 4000 && long > 1000,
            "{valid} {refused} {long}"
        );
        assert!(!rx.push(0), "an empty frame is no frame");
    }

    #[test]
    fn max_encoded_bounds_every_payload() {
        let raw = [0x55u8; MAX_PAYLOAD];
        let (_, n) = enc(&raw);
        assert!(n <= MAX_ENCODED);
    }
}
