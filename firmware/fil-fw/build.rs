//! Link setup for cortex-m-rt, and the controller's parameters for both paper cases:
//! `omrctl_fil::params(case)` (the recommended preset of `omrctl_fil::robot()`, computed
//! in f64 and rounded to f32) as the trace format's parameter words, so that the firmware
//! decodes the very bits the host tools compute.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    fs::copy("memory.x", out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    // The session the measurement build replays (an empty one when none is given: the
    // other builds do not use it).
    println!("cargo:rerun-if-env-changed=OMRCTL_FIL_SESSION");
    match env::var_os("OMRCTL_FIL_SESSION") {
        Some(p) => {
            println!("cargo:rerun-if-changed={}", PathBuf::from(&p).display());
            fs::copy(&p, out.join("session.bin")).expect("OMRCTL_FIL_SESSION is readable");
        }
        None => fs::write(out.join("session.bin"), []).unwrap(),
    }
    for (n, case) in [
        (1, omrctl_fw_ctl::PaperCase::Case1),
        (2, omrctl_fw_ctl::PaperCase::Case2),
    ] {
        let p =
            omrctl_fil::params(case).expect("the FIL robot is served by the recommended preset");
        let bytes = omrctl_fw_ctl::params_bytes(&p);
        fs::write(out.join(format!("params{n}.bin")), bytes).unwrap();
    }
}
