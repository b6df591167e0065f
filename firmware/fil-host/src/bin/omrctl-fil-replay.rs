//! `omrctl-fil-replay wire.bin [--no-watchdog]`: feeds a wire log's host → firmware bytes
//! and resets into the firmware's loop (this crate, built for the host), regenerates the
//! firmware → host bytes and compares them frame by frame with the log's. The snapshot is
//! kept in memory across resets as the firmware keeps it in RAM. The case and the
//! implementation code come from the log's first HELLO. Prints one line; exits 0 only if
//! every frame is identical.
use omrctl_fil::snap::Retained;
use omrctl_fil::{boot_device, Config, Tx};
use omrctl_fil_host::{case_of, frames, parse_log, Record};
use std::process::ExitCode;

fn hex(f: &[u8]) -> String {
    f.iter().map(|b| format!("{b:02x}")).collect()
}

fn run() -> Result<String, String> {
    let mut path = None;
    let mut watchdog = true;
    for a in std::env::args().skip(1) {
        match a.as_str() {
            "--no-watchdog" => watchdog = false,
            _ if path.is_none() => path = Some(a),
            _ => return Err(format!("unknown argument {a:?}")),
        }
    }
    let path = path.ok_or("usage: omrctl-fil-replay wire.bin [--no-watchdog]")?;
    let bytes = std::fs::read(&path).map_err(|e| format!("{path}: {e}"))?;
    let log = parse_log(&bytes).map_err(|e| format!("{path}: {e}"))?;
    let recorded: Vec<u8> = log
        .iter()
        .filter_map(|r| match r {
            Record::FromFw(b) => Some(b.as_slice()),
            _ => None,
        })
        .flatten()
        .copied()
        .collect();
    let want = frames(&recorded);
    // The HELLO (kind 0x82 after COBS's first code byte) says case and implementation.
    let (imp, case) = want
        .first()
        .and_then(|f| {
            let mut p = [0u8; 96];
            let n = omrctl_fil::cobs::decode(f, &mut p)?;
            (n == 11 && p[0] == omrctl_fil::wire::HELLO).then_some((p[5], p[6]))
        })
        .ok_or("the log's first firmware frame is no HELLO")?;
    let pc = case_of(case).ok_or(format!("HELLO reports case {case}"))?;
    let cfg = Config {
        watchdog,
        imp,
        case,
    };
    let mut kept = Retained::EMPTY;
    let mut tx = Tx::new();
    let boot =
        |kept: &Retained, tx: &mut Tx| boot_device(pc, cfg, kept, tx).map_err(|e| e.to_string());
    let mut d = boot(&kept, &mut tx)?;
    let mut got: Vec<u8> = tx.bytes().to_vec();
    let mut resets = 0;
    for r in &log {
        match r {
            Record::ToFw(b) => {
                for &x in b {
                    if d.push(x, &mut kept, &mut tx) {
                        got.extend_from_slice(tx.bytes());
                    }
                }
            }
            Record::Reset(_) => {
                resets += 1;
                d = boot(&kept, &mut tx)?;
                got.extend_from_slice(tx.bytes());
            }
            Record::FromFw(_) => {}
        }
    }
    let have = frames(&got);
    for (i, (a, b)) in want.iter().zip(&have).enumerate() {
        if a != b {
            return Err(format!(
                "MISMATCH at frame {i} of {}: recorded {} replayed {}",
                want.len(),
                hex(a),
                hex(b)
            ));
        }
    }
    if want.len() != have.len() {
        return Err(format!(
            "MISMATCH: {} frames recorded, {} replayed (the first {} identical)",
            want.len(),
            have.len(),
            want.len().min(have.len())
        ));
    }
    Ok(format!(
        "identical frames={} resets={resets} case={case} impl={imp}",
        want.len()
    ))
}

fn main() -> ExitCode {
    match run() {
        Ok(s) => {
            println!("omrctl-fil-replay: {s}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            println!("omrctl-fil-replay: {e}");
            ExitCode::FAILURE
        }
    }
}
