//! The C interface called as C would call it (raw pointers), against the Rust controller.
#![allow(unsafe_code)] // calling the extern "C" functions

use super::*;
use core::ffi::CStr;
use core::ptr::{null, null_mut};

fn storage() -> Box<omrctl_controller> {
    Box::new(omrctl_controller {
        _opaque: [0; OMRCTL_CONTROLLER_WORDS],
    })
}

fn init(case: u32) -> Box<omrctl_controller> {
    let mut c = storage();
    // SAFETY: `c` is controller storage, used by nothing else.
    assert_eq!(unsafe { omrctl_init(&mut *c, case) }, OMRCTL_OK);
    c
}

fn step(c: &mut omrctl_controller, i: &omrctl_input) -> Result<omrctl_output, omrctl_status> {
    let mut o = omrctl_output::default();
    // SAFETY: valid pointers to distinct objects.
    match unsafe { omrctl_step(c, i, &mut o) } {
        OMRCTL_OK => Ok(o),
        e => Err(e),
    }
}

fn field(c: &omrctl_controller) -> String {
    // SAFETY: `c` is controller storage; the result is a NUL-terminated string in it.
    unsafe { CStr::from_ptr(omrctl_error_field(c)) }
        .to_str()
        .unwrap()
        .to_owned()
}

fn reason(c: &omrctl_controller) -> String {
    // SAFETY: as in `field`.
    unsafe { CStr::from_ptr(omrctl_error_reason(c)) }
        .to_str()
        .unwrap()
        .to_owned()
}

fn index(c: &omrctl_controller) -> i32 {
    // SAFETY: `c` is controller storage.
    unsafe { omrctl_error_index(c) }
}

/// Step `k` of the paper's circle, with the robot a little off it.
fn circle_input(k: usize) -> omrctl_input {
    let t = k as f32 * 0.005;
    let (s, c) = (0.4 * t).sin_cos();
    let off = 0.1 * (-t).exp();
    omrctl_input {
        t,
        xi: [0.5 * c + off, 0.5 * s + off, off],
        xi_dot: [-0.2 * s - off, 0.2 * c - off, -off],
        xi_d: [0.5 * c, 0.5 * s, 0.0],
        xi_d_dot: [-0.2 * s, 0.2 * c, 0.0],
        xi_d_ddot: [-0.08 * c, -0.08 * s, 0.0],
    }
}

fn floats(i: &omrctl_input) -> [f32; 16] {
    let mut f = [0.0; 16];
    f[0] = i.t;
    for (k, v) in [i.xi, i.xi_dot, i.xi_d, i.xi_d_dot, i.xi_d_ddot]
        .iter()
        .enumerate()
    {
        f[1 + 3 * k..4 + 3 * k].copy_from_slice(v);
    }
    f
}

fn from_floats(f: &[f32; 16]) -> omrctl_input {
    let v = |k: usize| [f[1 + 3 * k], f[2 + 3 * k], f[3 + 3 * k]];
    omrctl_input {
        t: f[0],
        xi: v(0),
        xi_dot: v(1),
        xi_d: v(2),
        xi_d_dot: v(3),
        xi_d_ddot: v(4),
    }
}

fn bits(o: &omrctl_output) -> Vec<u32> {
    let mut v: Vec<u32> = [
        o.u, o.u_a, o.u_s, o.s, o.eps, o.e, o.rho, o.s_hat, o.eta_hat,
    ]
    .iter()
    .flatten()
    .map(|x| x.to_bits())
    .collect();
    v.extend([o.switch_weight.to_bits(), o.det.to_bits(), o.dt.to_bits()]);
    v.extend([o.saturated as u32, o.funnel_violated as u32]);
    v
}

fn snap(c: &omrctl_controller) -> omrctl_state {
    let mut s = core::mem::MaybeUninit::<omrctl_state>::uninit();
    // SAFETY: valid pointers; on OK the snapshot is written.
    assert_eq!(unsafe { omrctl_snapshot(c, s.as_mut_ptr()) }, OMRCTL_OK);
    // SAFETY: written by omrctl_snapshot.
    unsafe { s.assume_init() }
}

#[test]
fn header_is_up_to_date() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        // (cbindgen follows `mod ffi;` from lib.rs)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen")
        .write(&mut generated);
    let path = dir.join("../../include/omrctl.h");
    if std::env::var_os("OMRCTL_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
        return;
    }
    let current = std::fs::read(&path).unwrap_or_default();
    assert!(
        current == generated,
        "include/omrctl.h is out of date with firmware/capi/src: regenerate it with\n  \
         OMRCTL_BLESS=1 /usr/bin/cargo test -p omrctl-c   (in firmware/)\nand commit it"
    );
}

#[test]
fn steps_are_bit_identical_to_the_rust_controller() {
    for (case, pc) in [
        (OMRCTL_CASE_1, PaperCase::Case1),
        (OMRCTL_CASE_2, PaperCase::Case2),
    ] {
        let mut c = init(case);
        let mut rust = omrctl_fw_ctl::controller(pc).unwrap();
        for k in 0..400 {
            let i = circle_input(k);
            let got = step(&mut c, &i).unwrap();
            let want = from_output(&rust.step(&to_input(&i)).unwrap());
            assert_eq!(bits(&got), bits(&want), "case {case}, step {k}");
        }
        assert_eq!(snap(&c), from_state(rust.state()));
    }
}

#[test]
fn init_params_with_the_paper_values_is_init() {
    let mut p = core::mem::MaybeUninit::<omrctl_params>::uninit();
    // SAFETY: valid pointer, filled on OK.
    let st = unsafe { omrctl_params_paper(OMRCTL_CASE_2, p.as_mut_ptr()) };
    assert_eq!(st, OMRCTL_OK);
    // SAFETY: written above.
    let p = unsafe { p.assume_init() };
    assert_eq!((p.rho_inf, p.alpha_0, p.seed), ([0.02; 3], [1.0; 3], 2023));
    let mut a = storage();
    // SAFETY: valid pointers.
    assert_eq!(unsafe { omrctl_init_params(&mut *a, &p) }, OMRCTL_OK);
    let mut b = init(OMRCTL_CASE_2);
    assert_eq!(snap(&a), snap(&b));
    for k in 0..50 {
        let i = circle_input(k);
        assert_eq!(
            bits(&step(&mut a, &i).unwrap()),
            bits(&step(&mut b, &i).unwrap())
        );
    }
}

#[test]
fn invalid_params_name_the_field_and_leave_the_controller_uninitialised() {
    let mut p = params_paper(PaperCase::Case1);
    p.beta = 0.4;
    let mut c = init(OMRCTL_CASE_1);
    // SAFETY: valid pointers.
    assert_eq!(unsafe { omrctl_init_params(&mut *c, &p) }, OMRCTL_ERR_PARAM);
    assert_eq!(
        (field(&c).as_str(), reason(&c).as_str()),
        ("beta", "must be > 1/2 (Theorem 1)")
    );
    assert_eq!(
        step(&mut c, &circle_input(0)).err(),
        Some(OMRCTL_ERR_UNINITIALISED)
    );

    let mut p = params_paper(PaperCase::Case1);
    p.realisation = 7;
    // SAFETY: valid pointers.
    assert_eq!(unsafe { omrctl_init_params(&mut *c, &p) }, OMRCTL_ERR_PARAM);
    assert_eq!(field(&c), "realisation");

    let mut p = params_paper(PaperCase::Case1);
    p.rho_inf[1] = 0.6;
    // SAFETY: valid pointers.
    assert_eq!(unsafe { omrctl_init_params(&mut *c, &p) }, OMRCTL_ERR_PARAM);
    assert_eq!(field(&c), "rho_inf[1]");
    let p = params_paper(PaperCase::Case1);
    // SAFETY: valid pointers.
    assert_eq!(unsafe { omrctl_init_params(&mut *c, &p) }, OMRCTL_OK);
    assert_eq!(
        (field(&c).as_str(), reason(&c).as_str(), index(&c)),
        ("", "", -1)
    );
}

#[test]
fn every_non_finite_input_is_reported_with_its_index_and_name() {
    let mut c = init(OMRCTL_CASE_1);
    step(&mut c, &circle_input(0)).unwrap();
    let before = snap(&c);
    let names = INPUT_NAMES;
    for (k, bad) in
        (0..16).flat_map(|k| [(k, f32::NAN), (k, f32::INFINITY), (k, f32::NEG_INFINITY)])
    {
        let mut f = floats(&circle_input(1));
        f[k] = bad;
        let mut o = omrctl_output {
            det: 42.0,
            ..Default::default()
        };
        // SAFETY: valid pointers.
        let st = unsafe { omrctl_step(&mut *c, &from_floats(&f), &mut o) };
        assert_eq!(st, OMRCTL_ERR_NON_FINITE);
        assert_eq!((index(&c), field(&c)), (k as i32, names[k].to_owned()));
        assert_eq!(o.det, 42.0, "output written on error");
        assert_eq!(snap(&c), before, "state changed on error");
    }
    step(&mut c, &circle_input(1)).unwrap();
    assert_eq!(index(&c), -1);
}

#[test]
fn time_must_increase() {
    let mut c = init(OMRCTL_CASE_1);
    step(&mut c, &circle_input(3)).unwrap();
    assert_eq!(
        step(&mut c, &circle_input(3)).err(),
        Some(OMRCTL_ERR_TIME_NOT_INCREASING)
    );
    assert_eq!(
        step(&mut c, &circle_input(2)).err(),
        Some(OMRCTL_ERR_TIME_NOT_INCREASING)
    );
    assert_eq!((field(&c).as_str(), index(&c)), ("t", -1));
    step(&mut c, &circle_input(4)).unwrap();
}

#[test]
fn huge_finite_inputs_overflow_without_changing_the_state() {
    let mut c = init(OMRCTL_CASE_1);
    step(&mut c, &circle_input(0)).unwrap();
    let before = snap(&c);
    let mut i = circle_input(1);
    // ẋ = ė/ρ overflows f32 (a huge ξ̈_d alone no longer does: the recovery guard's
    // sliding-mode term stays finite with it).
    i.xi_dot = [3e38, -3e38, 3e38];
    assert_eq!(step(&mut c, &i).err(), Some(OMRCTL_ERR_OVERFLOW));
    assert!(!field(&c).is_empty());
    assert_eq!(index(&c), -1);
    assert_eq!(snap(&c), before);
}

#[test]
fn snapshot_restore_continues_bit_for_bit_and_reset_starts_over() {
    let mut a = init(OMRCTL_CASE_1);
    for k in 0..100 {
        step(&mut a, &circle_input(k)).unwrap();
    }
    let s = snap(&a);
    assert_eq!(s.steps, 100);
    let mut b = init(OMRCTL_CASE_1);
    // SAFETY: valid pointers.
    assert_eq!(unsafe { omrctl_restore(&mut *b, &s) }, OMRCTL_OK);
    for k in 100..200 {
        let i = circle_input(k);
        assert_eq!(
            bits(&step(&mut a, &i).unwrap()),
            bits(&step(&mut b, &i).unwrap())
        );
    }
    let mut bad = s;
    bad.theta_b_hat[44] = f32::NAN;
    let before = snap(&b);
    // SAFETY: valid pointers.
    assert_eq!(unsafe { omrctl_restore(&mut *b, &bad) }, OMRCTL_ERR_STATE);
    assert_eq!(snap(&b), before);
    assert_eq!(field(&b), "state");

    // SAFETY: valid pointer.
    assert_eq!(unsafe { omrctl_reset(&mut *b) }, OMRCTL_OK);
    let fresh = init(OMRCTL_CASE_1);
    assert_eq!(snap(&b), snap(&fresh));
    // Column-major, as the header says: ϑ̂_a(1, 0) is the second element.
    let ctrl = omrctl_fw_ctl::controller(PaperCase::Case1).unwrap();
    assert_eq!(
        snap(&fresh).theta_a_hat[1],
        ctrl.state().est.theta_a_hat[(1, 0)]
    );
    assert_eq!(
        snap(&fresh).theta_b_hat[45],
        ctrl.state().est.theta_b_hat[(0, 1)]
    );
}

#[test]
fn null_misaligned_and_uninitialised_pointers_are_errors() {
    let mut c = init(OMRCTL_CASE_1);
    let i = circle_input(0);
    let mut o = omrctl_output::default();
    let mut s = snap(&c);
    let p = params_paper(PaperCase::Case1);
    // SAFETY: every call passes NULL (checked) or valid pointers.
    unsafe {
        assert_eq!(omrctl_init(null_mut(), 1), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_init_params(null_mut(), &p), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_init_params(&mut *c, null()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_params_paper(1, null_mut()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_step(null_mut(), &i, &mut o), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_step(&mut *c, null(), &mut o), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_step(&mut *c, &i, null_mut()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_reset(null_mut()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_snapshot(null(), &mut s), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_snapshot(&*c, null_mut()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_restore(null_mut(), &s), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_restore(&mut *c, null()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_error_index(null()), -1);
        assert_eq!(CStr::from_ptr(omrctl_error_field(null())), c"");
        // Misaligned controller storage.
        let raw = (&mut *c as *mut omrctl_controller)
            .cast::<u8>()
            .add(4)
            .cast::<omrctl_controller>();
        assert_eq!(omrctl_reset(raw), OMRCTL_ERR_NULL);
    }
    // Zeroed storage (as C's static storage is) was never initialised.
    let mut z = storage();
    assert_eq!(step(&mut z, &i).err(), Some(OMRCTL_ERR_UNINITIALISED));
    // SAFETY: valid pointers.
    unsafe {
        assert_eq!(omrctl_reset(&mut *z), OMRCTL_ERR_UNINITIALISED);
        assert_eq!(omrctl_snapshot(&*z, &mut s), OMRCTL_ERR_UNINITIALISED);
        assert_eq!(omrctl_restore(&mut *z, &s), OMRCTL_ERR_UNINITIALISED);
        assert_eq!(omrctl_init(&mut *z, 3), OMRCTL_ERR_CASE);
        assert_eq!(omrctl_params_paper(0, &mut *Box::new(p)), OMRCTL_ERR_CASE);
    }
    assert_eq!(step(&mut z, &i).err(), Some(OMRCTL_ERR_UNINITIALISED));
    assert_eq!(field(&z), "paper_case");
    step(&mut c, &i).unwrap();
}

#[test]
fn abi_check_and_status_names() {
    let sizes = [
        size_of::<omrctl_controller>(),
        size_of::<omrctl_input>(),
        size_of::<omrctl_output>(),
        size_of::<omrctl_state>(),
        size_of::<omrctl_params>(),
    ];
    let [c, i, o, s, p] = sizes;
    assert_eq!(
        omrctl_abi_check(OMRCTL_ABI_VERSION, c, i, o, s, p),
        OMRCTL_OK
    );
    assert_eq!(
        omrctl_abi_check(OMRCTL_ABI_VERSION + 1, c, i, o, s, p),
        OMRCTL_ERR_ABI
    );
    assert_eq!(
        omrctl_abi_check(OMRCTL_ABI_VERSION, c - 8, i, o, s, p),
        OMRCTL_ERR_ABI
    );
    assert_eq!(sizes, [1600, 64, 124, 664, 120]);
    for st in 0..=9 {
        // SAFETY: a static NUL-terminated string.
        let name = unsafe { CStr::from_ptr(omrctl_status_name(st)) }
            .to_str()
            .unwrap();
        assert!(name.starts_with("OMRCTL_"), "{st}: {name}");
    }
    // Rust and C agree on the slot's room to spare.
    assert!(size_of::<Slot>() <= size_of::<omrctl_controller>());
    eprintln!(
        "omrctl-c: slot {} of {} bytes",
        size_of::<Slot>(),
        size_of::<omrctl_controller>()
    );
}
