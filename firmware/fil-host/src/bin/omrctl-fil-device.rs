//! `omrctl-fil-device --listen 127.0.0.1:PORT [--monitor 127.0.0.1:PORT2] [--case 1|2]
//! [--no-watchdog]`: the firmware's loop on the host, speaking the link's bytes over TCP
//! as the firmware does over its UART (same crate, same bits).
//!
//! Each connection to `--listen` boots the device (warm if a snapshot is kept, as the
//! firmware keeps it in RAM across a reset) and it writes its HELLO first. `--monitor`
//! takes QEMU monitor commands, one a line: `system_reset` reboots the device (HELLO again
//! on the open connection), `quit` ends the process; it answers with QEMU's prompt
//! `(qemu) `, so the host drives the stand-in and QEMU the same way.
use omrctl_fil::snap::Retained;
use omrctl_fil::{boot_device, Config, Device, Tx};
use omrctl_fil_host::case_of;
use std::io::{BufRead, BufReader, ErrorKind, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

struct Args {
    listen: String,
    monitor: Option<String>,
    cfg: Config,
}

fn parse() -> Result<Args, String> {
    let mut a = std::env::args().skip(1);
    let mut listen = None;
    let mut monitor = None;
    let mut cfg = Config {
        watchdog: true,
        imp: 0,
        case: 1,
    };
    while let Some(k) = a.next() {
        match k.as_str() {
            "--listen" => listen = a.next(),
            "--monitor" => monitor = a.next(),
            "--case" => {
                let v = a.next().unwrap_or_default();
                cfg.case = match v.as_str() {
                    "1" => 1,
                    "2" => 2,
                    _ => return Err(format!("--case must be 1 or 2, got {v:?}")),
                }
            }
            "--no-watchdog" => cfg.watchdog = false,
            _ => return Err(format!("unknown argument {k:?}")),
        }
    }
    Ok(Args {
        listen: listen.ok_or("--listen ADDR:PORT is required")?,
        monitor,
        cfg,
    })
}

fn boot(cfg: Config, kept: &Retained, s: &mut TcpStream) -> std::io::Result<Device> {
    let mut tx = Tx::new();
    let case = case_of(cfg.case).unwrap_or(omrctl_fw_ctl::PaperCase::Case1);
    let d = boot_device(case, cfg, kept, &mut tx)
        .map_err(|e| std::io::Error::other(format!("the preset does not build: {e}")))?;
    s.write_all(tx.bytes())?;
    Ok(d)
}

fn serve(
    cfg: Config,
    kept: &mut Retained,
    mut s: TcpStream,
    reset: &AtomicBool,
) -> std::io::Result<()> {
    s.set_nodelay(true)?;
    s.set_read_timeout(Some(Duration::from_millis(20)))?;
    reset.store(false, Ordering::SeqCst);
    let mut d = boot(cfg, kept, &mut s)?;
    let mut buf = [0u8; 4096];
    let mut out = Vec::with_capacity(4096);
    let mut tx = Tx::new();
    loop {
        if reset.swap(false, Ordering::SeqCst) {
            d = boot(cfg, kept, &mut s)?;
        }
        let n = match s.read(&mut buf) {
            Ok(0) => return Ok(()),
            Ok(n) => n,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => continue,
            Err(e) => return Err(e),
        };
        out.clear();
        for &b in &buf[..n] {
            if d.push(b, kept, &mut tx) {
                out.extend_from_slice(tx.bytes());
            }
        }
        if !out.is_empty() {
            s.write_all(&out)?;
        }
    }
}

fn monitor(addr: String, reset: Arc<AtomicBool>) -> std::io::Result<()> {
    let l = TcpListener::bind(&addr)?;
    for c in l.incoming() {
        let mut c = c?;
        c.write_all(b"QEMU stand-in monitor (omrctl-fil-device)\r\n(qemu) ")?;
        let r = BufReader::new(c.try_clone()?);
        for line in r.lines() {
            // A monitor client that goes away ends its session, not the device.
            let Ok(line) = line else { break };
            match line.trim() {
                "system_reset" => reset.store(true, Ordering::SeqCst),
                "quit" | "q" => std::process::exit(0),
                "" => {}
                other => c.write_all(format!("unknown command: '{other}'\r\n").as_bytes())?,
            }
            c.write_all(b"(qemu) ")?;
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("omrctl-fil-device: {e}");
            return ExitCode::from(2);
        }
    };
    let reset = Arc::new(AtomicBool::new(false));
    if let Some(m) = args.monitor.clone() {
        let r = reset.clone();
        std::thread::spawn(move || {
            if let Err(e) = monitor(m, r) {
                eprintln!("omrctl-fil-device: monitor: {e}");
            }
        });
    }
    let l = match TcpListener::bind(&args.listen) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("omrctl-fil-device: --listen {}: {e}", args.listen);
            return ExitCode::FAILURE;
        }
    };
    eprintln!(
        "omrctl-fil-device: listening on {} (case {})",
        args.listen, args.cfg.case
    );
    let mut kept = Retained::EMPTY;
    for c in l.incoming() {
        match c.and_then(|s| serve(args.cfg, &mut kept, s, &reset)) {
            Ok(()) => {}
            Err(e) => eprintln!("omrctl-fil-device: connection: {e}"),
        }
    }
    ExitCode::SUCCESS
}
