//! CRC-32 (IEEE 802.3, the zlib/PNG one) for snapshots in storage: a state read back from
//! flash or a file with flipped bits is refused by its checksum, not run.

/// The byte-wise table of the reflected polynomial 0xEDB88320, built at compile time.
const TABLE: [u32; 256] = {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// [`Crc32::finish`] of any bytes followed by the little-endian bytes of their own
/// checksum: a frame `data | crc(data)` is checked in one pass over all its bytes.
pub const RESIDUE: u32 = 0x2144_DF1C;

/// A running CRC-32.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crc32(u32);

impl Default for Crc32 {
    fn default() -> Self {
        Self::new()
    }
}

impl Crc32 {
    /// An empty checksum.
    pub const fn new() -> Self {
        Self(0xFFFF_FFFF)
    }

    /// Adds `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.push(b);
        }
    }

    /// Adds one byte.
    #[inline(always)]
    pub fn push(&mut self, b: u8) {
        self.0 = TABLE[((self.0 ^ b as u32) & 0xFF) as usize] ^ (self.0 >> 8);
    }

    /// Adds the four little-endian bytes of `w` (the same as `update(&w.to_le_bytes())`,
    /// in one step).
    #[inline(always)]
    pub fn push_u32(&mut self, w: u32) {
        let mut c = self.0 ^ w;
        for _ in 0..4 {
            c = TABLE[(c & 0xFF) as usize] ^ (c >> 8);
        }
        self.0 = c;
    }

    /// The checksum of everything added.
    pub const fn finish(self) -> u32 {
        !self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_standard_check_value() {
        let mut c = Crc32::new();
        c.update(b"123456789");
        assert_eq!(c.finish(), 0xCBF4_3926);
    }

    #[test]
    fn words_and_bytes_agree_and_the_residue_holds() {
        let data = b"omrctl snapshot words, 32 bytes!";
        let (mut a, mut b) = (Crc32::new(), Crc32::new());
        a.update(data);
        for w in data.chunks(4) {
            b.push_u32(u32::from_le_bytes([w[0], w[1], w[2], w[3]]));
        }
        assert_eq!(a, b);
        for n in [0, 1, 7, 32] {
            let mut c = Crc32::new();
            c.update(&data[..n]);
            let sum = c.finish();
            c.update(&sum.to_le_bytes());
            assert_eq!(c.finish(), RESIDUE, "{n} bytes");
            // Ablation: a wrong checksum does not leave the residue.
            let mut d = Crc32::new();
            d.update(&data[..n]);
            d.update(&(sum ^ 1).to_le_bytes());
            assert_ne!(d.finish(), RESIDUE);
        }
    }
}
