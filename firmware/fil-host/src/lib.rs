//! What the two host tools share: argument parsing and the wire log.
use omrctl_fw_ctl::PaperCase;

/// The paper case of `n` (1 or 2).
pub fn case_of(n: u8) -> Option<PaperCase> {
    match n {
        1 => Some(PaperCase::Case1),
        2 => Some(PaperCase::Case2),
        _ => None,
    }
}

/// One record of a wire log: `[type u8][len u32 LE][bytes]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Record {
    /// Type 0: bytes host → firmware as written.
    ToFw(Vec<u8>),
    /// Type 1: bytes firmware → host as read.
    FromFw(Vec<u8>),
    /// Type 2: a reset (body byte 0 = the firmware was reset).
    Reset(u8),
}

/// Parses a wire log; the error names the record and what is wrong.
pub fn parse_log(b: &[u8]) -> Result<Vec<Record>, String> {
    let mut out = Vec::new();
    let mut i = 0usize;
    while i < b.len() {
        let hdr = b
            .get(i..i + 5)
            .ok_or_else(|| format!("record {} at byte {i}: truncated header", out.len()))?;
        let len = u32::from_le_bytes([hdr[1], hdr[2], hdr[3], hdr[4]]) as usize;
        let body = b
            .get(i + 5..i + 5 + len)
            .ok_or_else(|| {
                format!(
                    "record {} at byte {i}: body of {len} bytes truncated",
                    out.len()
                )
            })?
            .to_vec();
        out.push(match hdr[0] {
            0 => Record::ToFw(body),
            1 => Record::FromFw(body),
            2 => Record::Reset(body.first().copied().unwrap_or(0)),
            t => {
                return Err(format!(
                    "record {} at byte {i}: unknown type {t}",
                    out.len()
                ))
            }
        });
        i += 5 + len;
    }
    Ok(out)
}

/// Splits a byte stream into its frames (each without its 0x00); a trailing partial
/// frame is returned too. Empty frames are skipped.
pub fn frames(stream: &[u8]) -> Vec<&[u8]> {
    stream
        .split(|&b| b == 0)
        .filter(|f| !f.is_empty())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logs_parse_and_bad_ones_name_the_record() {
        let log = [0, 2, 0, 0, 0, 7, 8, 2, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0];
        assert_eq!(
            parse_log(&log).unwrap(),
            vec![
                Record::ToFw(vec![7, 8]),
                Record::Reset(0),
                Record::FromFw(vec![])
            ]
        );
        assert!(parse_log(&log[..4]).unwrap_err().contains("record 0"));
        assert!(parse_log(&[9, 0, 0, 0, 0])
            .unwrap_err()
            .contains("unknown type 9"));
    }
}
