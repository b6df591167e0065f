//! The C interface called as C would call it (raw pointers), against the Rust controller.
#![allow(unsafe_code)] // calling the extern "C" functions

use super::*;
use core::ffi::CStr;
use core::ptr::{null, null_mut};
use omrctl_fw_ctl::Preset;

/// Seconds per tick in these tests: a counter at 4× the 200 Hz sampling rate.
const PERIOD: f32 = 0.005 / 4.0;
/// Ticks per sample.
const TPS: u32 = 4;

fn storage() -> Box<omrctl_controller> {
    Box::new(omrctl_controller {
        _opaque: [0; OMRCTL_CONTROLLER_WORDS],
    })
}

fn init(case: u32) -> Box<omrctl_controller> {
    let mut c = storage();
    // SAFETY: `c` is controller storage, used by nothing else.
    assert_eq!(unsafe { omrctl_init(&mut *c, case, PERIOD) }, OMRCTL_OK);
    c
}

fn init_with(p: &omrctl_params) -> Result<Box<omrctl_controller>, (omrctl_status, String, String)> {
    let mut c = storage();
    // SAFETY: valid pointers.
    match unsafe { omrctl_init_params(&mut *c, p) } {
        OMRCTL_OK => Ok(c),
        e => Err((e, field(&c), reason(&c))),
    }
}

fn preset(preset: Preset, case: PaperCase) -> omrctl_params {
    params_to_c(&omrctl_fw_ctl::params(preset, case), PERIOD)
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

fn last_u(c: &omrctl_controller) -> [f32; 3] {
    let mut u = [f32::NAN; 3];
    // SAFETY: valid pointers; three floats.
    assert_eq!(unsafe { omrctl_last_u(c, u.as_mut_ptr()) }, OMRCTL_OK);
    u
}

/// Sample `k` of the paper's circle with the robot a little off it, read at counter
/// value `tick0 + 4k` (wrapping).
fn circle_input(tick0: u32, k: usize) -> omrctl_input {
    let t = k as f32 * 0.005;
    let (s, c) = (0.4 * t).sin_cos();
    let off = 0.1 * (-t).exp();
    omrctl_input {
        ticks: tick0.wrapping_add(TPS.wrapping_mul(k as u32)),
        xi: [0.5 * c + off, 0.5 * s + off, off],
        xi_dot: [-0.2 * s - off, 0.2 * c - off, -off],
        xi_d: [0.5 * c, 0.5 * s, 0.0],
        xi_d_dot: [-0.2 * s, 0.2 * c, 0.0],
        xi_d_ddot: [-0.08 * c, -0.08 * s, 0.0],
    }
}

/// The counter a few samples before it wraps: sample 3 → 4 crosses 2^32.
const NEAR_WRAP: u32 = u32::MAX - 3 * TPS - 1;

fn words(i: &omrctl_input) -> [u32; 16] {
    let mut f = [0; 16];
    f[0] = i.ticks;
    for (k, v) in [i.xi, i.xi_dot, i.xi_d, i.xi_d_dot, i.xi_d_ddot]
        .iter()
        .enumerate()
    {
        for j in 0..3 {
            f[1 + 3 * k + j] = v[j].to_bits();
        }
    }
    f
}

fn from_words(f: &[u32; 16]) -> omrctl_input {
    let v = |k: usize| [1, 2, 3].map(|j| f32::from_bits(f[3 * k + j]));
    omrctl_input {
        ticks: f[0],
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
    v.extend([o.switch_.to_bits(), o.det.to_bits(), o.dt.to_bits()]);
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

// ---------------------------------------------------------------------------------------
// Generated sources: params.rs from the table, include/omrctl.h from the sources.

fn header() -> Vec<u8> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        // (cbindgen follows `mod ffi;` and `mod params;` from lib.rs)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen")
        .write(&mut generated);
    generated
}

#[test]
fn generated_sources_are_up_to_date() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let header_path = dir.join("../../include/omrctl.h");
    let bless = std::env::var_os("OMRCTL_BLESS").is_some();
    // The sources first (scripts/codegen writes them from the main workspace, before
    // this crate is compiled against them), then the header cbindgen reads from them.
    if let Err(stale) = crate::sources::write_or_check(dir, bless) {
        panic!("{stale}");
    }
    let generated = header();
    if bless {
        std::fs::write(&header_path, &generated).unwrap();
        return;
    }
    assert!(
        std::fs::read(&header_path).unwrap_or_default() == generated,
        "include/omrctl.h is out of date with firmware/capi/src: regenerate it with \
         scripts/codegen and commit it"
    );
}

/// The field names of `typedef struct { ... } NAME;` in a C header, in order.
fn c_struct_fields(header: &str, name: &str) -> Vec<String> {
    let end = header
        .find(&format!("}} {name};"))
        .unwrap_or_else(|| panic!("no struct {name} in the header"));
    let start = header[..end]
        .rfind("typedef struct {")
        .expect("typedef struct {");
    let mut body = header[start + "typedef struct {".len()..end].to_string();
    // Drop the comments: what is left are the declarations `TYPE NAME[DIM];`.
    while let Some(a) = body.find("/*") {
        let b = body[a..].find("*/").expect("closed comment") + a + 2;
        body.replace_range(a..b, "");
    }
    body.split(';')
        .map(str::trim)
        .filter(|d| !d.is_empty())
        .map(|d| {
            let decl = d.split('[').next().unwrap().trim();
            decl.rsplit(|c: char| c.is_whitespace() || c == '*')
                .next()
                .unwrap()
                .to_string()
        })
        .collect()
}

#[test]
fn the_header_lists_every_parameter_field() {
    // The table's fields and the C-only ones, in order, and nothing else: a field missing
    // from include/omrctl.h (or one it has that the table lacks) fails here; the same
    // mistake in the Rust struct fails to compile (params_from_c destructures it).
    let header = String::from_utf8(
        std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../include/omrctl.h"
        ))
        .unwrap(),
    )
    .unwrap();
    let got = c_struct_fields(&header, "omrctl_params");
    let want: Vec<String> = TABLE
        .iter()
        .map(|(n, _, _)| n.to_string())
        .chain(
            crate::sources::C_ONLY_PARAMS
                .iter()
                .map(|(n, _, _)| n.to_string()),
        )
        .collect();
    assert_eq!(got, want);
    assert_eq!(
        TABLE.len(),
        37,
        "the table's size changed: check the kinds above"
    );
    // The parser reads what cbindgen writes (and the switch's C name).
    assert_eq!(c_struct_fields(&header, "omrctl_output")[3], "switch_");
    assert_eq!(c_struct_fields(&header, "omrctl_input")[0], "ticks");
}

#[test]
fn the_header_lists_every_output_field() {
    // The core's output table, in C spelling and order, and nothing else.
    let header = String::from_utf8(
        std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../include/omrctl.h"
        ))
        .unwrap(),
    )
    .unwrap();
    assert_eq!(
        c_struct_fields(&header, "omrctl_output"),
        crate::OUTPUT_NAMES
    );
}

#[test]
fn a_state_checksum_catches_a_flipped_bit() {
    let mut c = std::boxed::Box::new(omrctl_controller {
        _opaque: [0; OMRCTL_CONTROLLER_WORDS],
    });
    let mut p = std::mem::MaybeUninit::<omrctl_params>::uninit();
    assert_eq!(
        unsafe { omrctl_params_paper(OMRCTL_CASE_1, p.as_mut_ptr()) },
        OMRCTL_OK
    );
    let mut p = unsafe { p.assume_init() };
    p.tick_period_s = 1e-3;
    assert_eq!(unsafe { omrctl_init_params(&mut *c, &p) }, OMRCTL_OK);
    let mut s = std::mem::MaybeUninit::<omrctl_state>::uninit();
    assert_eq!(unsafe { omrctl_snapshot(&*c, s.as_mut_ptr()) }, OMRCTL_OK);
    let s = unsafe { s.assume_init() };
    let sum = unsafe { omrctl_state_checksum(&s) };
    let mut bad = s;
    bad.theta_b_hat[17] = f32::from_bits(bad.theta_b_hat[17].to_bits() ^ 1);
    assert!(bad.theta_b_hat[17].is_finite());
    assert_ne!(unsafe { omrctl_state_checksum(&bad) }, sum);
    assert_eq!(unsafe { omrctl_state_checksum(&s) }, sum);
    // The same checksum as the core's (and Python's) for the same state.
    assert_eq!(sum, to_state(&s).checksum());
}

// ---------------------------------------------------------------------------------------
// Parameters

#[test]
fn parameters_round_trip_through_c_bit_for_bit() {
    for preset in [Preset::Paper, Preset::Recommended] {
        for case in [PaperCase::Case1, PaperCase::Case2] {
            let p = omrctl_fw_ctl::params(preset, case);
            let (q, period) = params_from_c(&params_to_c(&p, PERIOD)).unwrap();
            assert_eq!(period.to_bits(), PERIOD.to_bits());
            let w = omrctl_fw_ctl::codec::params_to_words;
            assert_eq!(w(&q), w(&p), "{preset:?} {case:?}");
        }
    }
}

#[test]
fn every_c_field_reaches_the_core() {
    // Each float of omrctl_params changed alone changes the core's parameters: no field is
    // dropped or read twice (the struct's floats are the codec's words, in order).
    let c = preset(Preset::Recommended, PaperCase::Case1);
    let w0 = omrctl_fw_ctl::codec::params_to_words(&params_from_c(&c).unwrap().0);
    for k in 0..omrctl_fw_ctl::codec::PARAM_WORDS {
        let mut w = w0;
        w[k] ^= 1;
        let p = omrctl_fw_ctl::codec::params_from_words(&w).unwrap();
        let (q, _) = params_from_c(&params_to_c(&p, PERIOD)).unwrap();
        assert_eq!(omrctl_fw_ctl::codec::params_to_words(&q), w, "word {k}");
    }
}

#[test]
fn paper_and_recommended_presets_are_the_cores() {
    for (case, pc) in [
        (OMRCTL_CASE_1, PaperCase::Case1),
        (OMRCTL_CASE_2, PaperCase::Case2),
    ] {
        let mut p = core::mem::MaybeUninit::<omrctl_params>::uninit();
        // SAFETY: valid pointer, filled on OK.
        assert_eq!(
            unsafe { omrctl_params_paper(case, p.as_mut_ptr()) },
            OMRCTL_OK
        );
        // SAFETY: written above.
        let p = unsafe { p.assume_init() };
        assert_eq!(
            p,
            params_to_c(&PaperParams::<f64>::paper(pc).cast::<f32>(), 0.0)
        );
        assert_eq!(p.tick_period_s, 0.0);
        let mut m = core::mem::MaybeUninit::<omrctl_model>::uninit();
        // SAFETY: valid pointer, filled on OK.
        assert_eq!(unsafe { omrctl_model_paper(m.as_mut_ptr()) }, OMRCTL_OK);
        // SAFETY: written above.
        let m = unsafe { m.assume_init() };
        assert_eq!(model_from_c(&m), RobotModel::paper());
        let mut r = p;
        // SAFETY: valid pointers.
        assert_eq!(
            unsafe { omrctl_params_recommended(case, &m, &mut r) },
            OMRCTL_OK
        );
        assert_eq!(
            r,
            params_to_c(
                &PaperParams::<f64>::recommended(pc, &RobotModel::paper())
                    .unwrap()
                    .cast::<f32>(),
                0.0
            )
        );
        assert_eq!(
            (r.leak, p.leak, r.realisation),
            (
                OMRCTL_LEAK_PRIOR,
                OMRCTL_LEAK_ZERO,
                OMRCTL_REALISATION_IMPLICIT
            )
        );
    }
}

#[test]
fn an_invalid_model_constant_is_named_by_its_index() {
    let mut m = model_to_c(&RobotModel::paper());
    // SAFETY: valid pointer.
    assert_eq!(unsafe { omrctl_model_error_index(&m) }, -1);
    for k in 0..10 {
        for bad in [f64::NAN, -1.0, 2e6] {
            let mut w = m;
            let slot = match k {
                0 => &mut w.m,
                1 => &mut w.j,
                2 => &mut w.r,
                3 => &mut w.l,
                4..=6 => &mut w.a[k - 4],
                _ => &mut w.b[k - 7],
            };
            *slot = bad;
            // SAFETY: valid pointer.
            assert_eq!(
                unsafe { omrctl_model_error_index(&w) },
                k as i32,
                "constant {k} = {bad}"
            );
            let mut p = preset(Preset::Paper, PaperCase::Case1);
            let before = p;
            // SAFETY: valid pointers.
            assert_eq!(
                unsafe { omrctl_params_recommended(OMRCTL_CASE_1, &w, &mut p) },
                OMRCTL_ERR_MODEL
            );
            assert_eq!(p, before, "params written on error");
        }
    }
    // b may be 0 (a motor without damping), the others may not.
    m.b = [0.0; 3];
    // SAFETY: valid pointer.
    assert_eq!(unsafe { omrctl_model_error_index(&m) }, -1);
}

#[test]
fn random_estimates_redraw_only_the_estimates() {
    let rec = preset(Preset::Recommended, PaperCase::Case1);
    let mut p = rec;
    // SAFETY: valid pointer.
    assert_eq!(
        unsafe { omrctl_params_random_estimates(&mut p, omrctl_core::PAPER_SEED, 0.0, 0.2) },
        OMRCTL_OK
    );
    let paper = preset(Preset::Paper, PaperCase::Case1);
    assert_eq!(
        (p.theta_a_hat_0, p.theta_b_hat_0),
        (paper.theta_a_hat_0, paper.theta_b_hat_0)
    );
    assert_eq!(
        omrctl_params {
            theta_a_hat_0: rec.theta_a_hat_0,
            theta_b_hat_0: rec.theta_b_hat_0,
            ..p
        },
        rec
    );
    // Another seed, another draw; a bad range changes nothing.
    let mut q = p;
    // SAFETY: valid pointers.
    unsafe {
        assert_eq!(
            omrctl_params_random_estimates(&mut q, 7, -1.0, 1.0),
            OMRCTL_OK
        );
        assert_ne!(q.theta_b_hat_0, p.theta_b_hat_0);
        assert!(q.theta_b_hat_0.iter().all(|x| (-1.0..1.0).contains(x)));
        let before = q;
        assert_eq!(
            omrctl_params_random_estimates(&mut q, 7, 1.0, -1.0),
            OMRCTL_ERR_PARAM
        );
        assert_eq!(
            omrctl_params_random_estimates(&mut q, 7, f64::NAN, 1.0),
            OMRCTL_ERR_PARAM
        );
        assert_eq!(q, before);
        assert_eq!(
            omrctl_params_random_estimates(null_mut(), 7, 0.0, 1.0),
            OMRCTL_ERR_NULL
        );
    }
}

#[test]
fn init_params_with_the_paper_values_is_init() {
    let mut p = core::mem::MaybeUninit::<omrctl_params>::uninit();
    // SAFETY: valid pointer, filled on OK.
    let st = unsafe { omrctl_params_paper(OMRCTL_CASE_2, p.as_mut_ptr()) };
    assert_eq!(st, OMRCTL_OK);
    // SAFETY: written above.
    let mut p = unsafe { p.assume_init() };
    assert_eq!((p.rho_inf, p.alpha_0), ([0.02; 3], [1.0; 3]));
    p.tick_period_s = PERIOD;
    let mut a = init_with(&p).unwrap();
    let mut b = init(OMRCTL_CASE_2);
    assert_eq!(snap(&a), snap(&b));
    for k in 0..50 {
        let i = circle_input(0, k);
        assert_eq!(
            bits(&step(&mut a, &i).unwrap()),
            bits(&step(&mut b, &i).unwrap())
        );
    }
}

#[test]
fn invalid_params_name_the_field_and_leave_the_controller_uninitialised() {
    let mut c = init(OMRCTL_CASE_1);
    let base = preset(Preset::Paper, PaperCase::Case1);
    type Case = (fn(&mut omrctl_params), &'static str, &'static str);
    let cases: [Case; 9] = [
        (|p| p.beta = 0.4, "beta", "must be > 1/2 (Theorem 1)"),
        (
            |p| p.realisation = 7,
            "realisation",
            "must be OMRCTL_REALISATION_IMPLICIT (0) or OMRCTL_REALISATION_FORWARD_EULER (1)",
        ),
        (
            |p| p.leak = 2,
            "leak",
            "must be OMRCTL_LEAK_ZERO (0) or OMRCTL_LEAK_PRIOR (1)",
        ),
        (
            |p| p.rho_inf[1] = 0.6,
            "rho_inf[1]",
            "must be < rho_0 (eq 15)",
        ),
        (
            |p| p.tick_period_s = 0.0,
            "tick_period_s",
            "must be > 0 and finite (seconds per tick of omrctl_input.ticks)",
        ),
        (
            |p| p.tick_period_s = 2.0,
            "tick_period_s",
            "must be <= dt_max (one tick would be a rejected interval)",
        ),
        (|p| p.dt_max = -1.0, "dt_max", "must be > 0"),
        (
            |p| (p.theta_a_min[3], p.theta_a_max[3]) = (5.0, 4.0),
            "theta_a_max",
            "must be >= theta_a_min",
        ),
        (
            |p| p.theta_a_hat_0[0] = f32::NAN,
            "theta_a_hat_0",
            "must be finite",
        ),
    ];
    for (edit, f, r) in cases {
        let mut p = base;
        edit(&mut p);
        // SAFETY: valid pointers.
        assert_eq!(
            unsafe { omrctl_init_params(&mut *c, &p) },
            OMRCTL_ERR_PARAM,
            "{f}"
        );
        assert_eq!((field(&c).as_str(), reason(&c).as_str()), (f, r));
        assert_eq!(
            step(&mut c, &circle_input(0, 0)).err(),
            Some(OMRCTL_ERR_UNINITIALISED)
        );
    }
    // An initial estimate outside the recommended preset's projection box.
    let mut p = preset(Preset::Recommended, PaperCase::Case1);
    p.theta_a_hat_0[0] = 100.0;
    assert_eq!(init_with(&p).err().unwrap().1, "theta_a_hat_0");
    // SAFETY: valid pointers.
    assert_eq!(unsafe { omrctl_init_params(&mut *c, &base) }, OMRCTL_OK);
    assert_eq!(
        (field(&c).as_str(), reason(&c).as_str(), index(&c)),
        ("", "", -1)
    );
}

#[test]
fn the_magnitude_limit_in_error_texts_is_the_cores() {
    // The C interface repeats no limit of its own: the texts come from the core, whose
    // number is PARAM_LIMIT, which OMRCTL_PARAM_LIMIT equals.
    let mut p = preset(Preset::Paper, PaperCase::Case1);
    p.k_s = (OMRCTL_PARAM_LIMIT * 2.0) as f32;
    let (st, f, r) = init_with(&p).err().unwrap();
    assert_eq!((st, f.as_str()), (OMRCTL_ERR_PARAM, "k_s"));
    let limit = format!("{:e}", omrctl_core::PARAM_LIMIT);
    assert!(r.contains(&limit), "{r:?} does not say {limit}");
}

// ---------------------------------------------------------------------------------------
// Steps

#[test]
fn steps_are_bit_identical_to_the_rust_controller_across_the_wrap() {
    for preset_ in [Preset::Paper, Preset::Recommended] {
        for (case, pc) in [
            (OMRCTL_CASE_1, PaperCase::Case1),
            (OMRCTL_CASE_2, PaperCase::Case2),
        ] {
            let mut c = init_with(&preset(preset_, pc)).unwrap();
            let mut rust = omrctl_fw_ctl::controller(preset_, pc).unwrap();
            let mut clock = TickClock::new(PERIOD);
            for k in 0..400 {
                let i = circle_input(NEAR_WRAP, k);
                let got = step(&mut c, &i).unwrap();
                let dt = clock.interval(i.ticks).unwrap();
                let want = from_output(&rust.step(&to_input(&i, dt)).unwrap());
                assert_eq!(bits(&got), bits(&want), "{preset_:?} case {case}, step {k}");
                if k > 0 {
                    assert_eq!(got.dt.to_bits(), 0.005f32.to_bits(), "step {k}: dt");
                }
            }
            assert_eq!(snap(&c), from_state(rust.state()));
        }
    }
}

#[test]
fn the_counter_may_wrap_anywhere() {
    // The same samples read from a counter started at 0 and one started just before 2^32
    // give the same bits: only differences of ticks count.
    let mut a = init(OMRCTL_CASE_1);
    let mut b = init(OMRCTL_CASE_1);
    for k in 0..50 {
        let (ia, ib) = (circle_input(0, k), circle_input(NEAR_WRAP, k));
        if k == 4 {
            assert!(
                ib.ticks < circle_input(NEAR_WRAP, 3).ticks,
                "the counter wraps at sample 4"
            );
        }
        assert_eq!(
            bits(&step(&mut a, &ia).unwrap()),
            bits(&step(&mut b, &ib).unwrap()),
            "sample {k}"
        );
    }
}

#[test]
fn every_non_finite_input_is_reported_with_its_index_and_name() {
    let mut c = init(OMRCTL_CASE_1);
    let u0 = step(&mut c, &circle_input(NEAR_WRAP, 0)).unwrap().u;
    let before = snap(&c);
    for (k, bad) in
        (1..16).flat_map(|k| [(k, f32::NAN), (k, f32::INFINITY), (k, f32::NEG_INFINITY)])
    {
        let mut f = words(&circle_input(NEAR_WRAP, 1));
        f[k] = bad.to_bits();
        let mut o = omrctl_output {
            det: 42.0,
            ..Default::default()
        };
        // SAFETY: valid pointers.
        let st = unsafe { omrctl_step(&mut *c, &from_words(&f), &mut o) };
        assert_eq!(st, OMRCTL_ERR_NON_FINITE);
        assert_eq!(
            (index(&c), field(&c)),
            (k as i32, INPUT_NAMES[k].to_owned())
        );
        assert_eq!(o.det, 42.0, "output written on error");
        assert_eq!(snap(&c), before, "state changed on error");
        assert_eq!(last_u(&c), u0, "the voltage to hold");
    }
    // A sample rejected for its data does not move the clock: the next one is measured
    // from the last accepted sample (two sampling periods here).
    let o = step(&mut c, &circle_input(NEAR_WRAP, 2)).unwrap();
    assert_eq!(o.dt.to_bits(), 0.01f32.to_bits());
    assert_eq!(index(&c), -1);
}

#[test]
fn a_counter_that_does_not_advance_is_rejected_and_becomes_the_reference() {
    let mut c = init(OMRCTL_CASE_1);
    step(&mut c, &circle_input(NEAR_WRAP, 3)).unwrap();
    let u = step(&mut c, &circle_input(NEAR_WRAP, 4)).unwrap().u;
    let before = snap(&c);
    for back in [4, 3, 0] {
        assert_eq!(
            step(&mut c, &circle_input(NEAR_WRAP, back)).err(),
            Some(OMRCTL_ERR_TIME_NOT_INCREASING)
        );
        assert_eq!((field(&c).as_str(), index(&c)), ("ticks", -1));
        assert_eq!(reason(&c), "did not advance since the previous sample");
        assert_eq!(snap(&c), before);
        assert_eq!(last_u(&c), u);
    }
    // The counter went back to sample 0's value (a restart): the next sample is measured
    // from there, so it is accepted at once.
    let o = step(&mut c, &circle_input(NEAR_WRAP, 1)).unwrap();
    assert_eq!(o.dt.to_bits(), 0.005f32.to_bits());
}

#[test]
fn a_stall_longer_than_dt_max_is_rejected_once() {
    let mut c = init(OMRCTL_CASE_1);
    let mut u = [0.0; 3];
    for k in 0..10 {
        u = step(&mut c, &circle_input(NEAR_WRAP, k)).unwrap().u;
    }
    let before = snap(&c);
    // dt_max = 1 s: 1 s + one sample later is too long.
    let mut i = circle_input(NEAR_WRAP, 9);
    i.ticks = i.ticks.wrapping_add((1.0 / PERIOD) as u32 + TPS);
    assert_eq!(step(&mut c, &i).err(), Some(OMRCTL_ERR_INTERVAL));
    assert_eq!(
        (field(&c).as_str(), reason(&c).as_str()),
        (
            "ticks",
            "the interval since the previous sample exceeds dt_max"
        )
    );
    assert_eq!(snap(&c), before);
    assert_eq!(last_u(&c), u, "hold the last voltage");
    // The rejected sample is the new reference: one sample later is accepted.
    i.ticks = i.ticks.wrapping_add(TPS);
    assert_eq!(step(&mut c, &i).unwrap().dt.to_bits(), 0.005f32.to_bits());
    // A long gap within dt_max is accepted.
    i.ticks = i.ticks.wrapping_add((0.5 / PERIOD) as u32);
    assert_eq!(step(&mut c, &i).unwrap().dt, 0.5);
}

#[test]
fn huge_finite_inputs_overflow_without_changing_the_state() {
    let mut c = init(OMRCTL_CASE_1);
    step(&mut c, &circle_input(0, 0)).unwrap();
    let before = snap(&c);
    let mut i = circle_input(0, 1);
    // ẋ = ė/ρ overflows f32 (a huge ξ̈_d alone does not: the recovery guard's
    // sliding-mode term stays finite with it).
    i.xi_dot = [3e38, -3e38, 3e38];
    assert_eq!(step(&mut c, &i).err(), Some(OMRCTL_ERR_OVERFLOW));
    assert!(!field(&c).is_empty());
    assert_eq!(index(&c), -1);
    assert_eq!(snap(&c), before);
    // Rejected for its data: the clock stays at sample 0.
    assert_eq!(
        step(&mut c, &circle_input(0, 1)).unwrap().dt.to_bits(),
        0.005f32.to_bits()
    );
}

#[test]
fn restore_after_a_reboot_continues_bit_for_bit() {
    let mut a = init_with(&preset(Preset::Recommended, PaperCase::Case1)).unwrap();
    for k in 0..100 {
        step(&mut a, &circle_input(NEAR_WRAP, k)).unwrap();
    }
    let s = snap(&a);
    assert_eq!(s.steps, 100);
    // The reboot: new storage, a counter that restarted at 7.
    let now = 7u32;
    let mut b = init_with(&preset(Preset::Recommended, PaperCase::Case1)).unwrap();
    // SAFETY: valid pointers.
    assert_eq!(unsafe { omrctl_restore(&mut *b, &s, now) }, OMRCTL_OK);
    assert_eq!(snap(&b), s);
    for k in 100..200 {
        let ia = circle_input(NEAR_WRAP, k);
        let ib = omrctl_input {
            ticks: now.wrapping_add(TPS * (k as u32 - 99)),
            ..ia
        };
        assert_eq!(
            bits(&step(&mut a, &ia).unwrap()),
            bits(&step(&mut b, &ib).unwrap()),
            "sample {k}"
        );
    }
    // `now_ticks` really is the reference: the counter at it again is "not advancing".
    // SAFETY: valid pointers.
    assert_eq!(unsafe { omrctl_restore(&mut *b, &s, now) }, OMRCTL_OK);
    assert_eq!(
        step(
            &mut b,
            &omrctl_input {
                ticks: now,
                ..circle_input(0, 100)
            }
        )
        .err(),
        Some(OMRCTL_ERR_TIME_NOT_INCREASING)
    );

    // A bad snapshot changes neither the state nor the clock.
    let before = snap(&b);
    for (edit, f) in [
        (
            (|s: &mut omrctl_state| s.theta_b_hat[44] = f32::NAN) as fn(&mut omrctl_state),
            "state",
        ),
        (|s| s.elapsed = -1.0, "state.elapsed"),
    ] {
        let mut bad = s;
        edit(&mut bad);
        // SAFETY: valid pointers.
        assert_eq!(
            unsafe { omrctl_restore(&mut *b, &bad, 1000) },
            OMRCTL_ERR_STATE
        );
        assert_eq!(snap(&b), before);
        assert_eq!(field(&b), f);
    }
    let o = step(
        &mut b,
        &omrctl_input {
            ticks: now + TPS,
            ..circle_input(0, 100)
        },
    )
    .unwrap();
    assert_eq!(
        o.dt.to_bits(),
        0.005f32.to_bits(),
        "the clock kept the reference `now`"
    );
}

#[test]
fn reset_starts_over_and_the_layout_is_column_major() {
    let mut b = init(OMRCTL_CASE_1);
    for k in 0..20 {
        step(&mut b, &circle_input(NEAR_WRAP, k)).unwrap();
    }
    // SAFETY: valid pointer.
    assert_eq!(unsafe { omrctl_reset(&mut *b) }, OMRCTL_OK);
    let fresh = init(OMRCTL_CASE_1);
    assert_eq!(snap(&b), snap(&fresh));
    assert_eq!(last_u(&b), [0.0; 3]);
    // The clock was reset too: the counter at its last value starts a new run.
    assert!(step(&mut b, &circle_input(NEAR_WRAP, 19)).is_ok());
    // Column-major, as the header says: ϑ̂_a(1, 0) is the second element.
    let ctrl = omrctl_fw_ctl::controller(Preset::Paper, PaperCase::Case1).unwrap();
    assert_eq!(
        snap(&fresh).theta_a_hat[1],
        ctrl.state().est.theta_a_hat[(1, 0)]
    );
    assert_eq!(
        snap(&fresh).theta_b_hat[45],
        ctrl.state().est.theta_b_hat[(0, 1)]
    );
    let p = preset(Preset::Paper, PaperCase::Case1);
    assert_eq!(p.theta_a_hat_0[1], ctrl.params().init.theta_a_hat_0[(1, 0)]);
    assert_eq!(
        p.theta_b_hat_0[45],
        ctrl.params().init.theta_b_hat_0[(0, 1)]
    );
}

#[test]
fn null_misaligned_and_uninitialised_pointers_are_errors() {
    let mut c = init(OMRCTL_CASE_1);
    let i = circle_input(0, 0);
    let mut o = omrctl_output::default();
    let mut s = snap(&c);
    let mut p = preset(Preset::Paper, PaperCase::Case1);
    let m = model_to_c(&RobotModel::paper());
    let mut u = [0f32; 4];
    // SAFETY: every call passes NULL (checked) or valid pointers.
    unsafe {
        assert_eq!(omrctl_init(null_mut(), 1, PERIOD), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_init_params(null_mut(), &p), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_init_params(&mut *c, null()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_params_paper(1, null_mut()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_model_paper(null_mut()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_model_error_index(null()), -1);
        assert_eq!(
            omrctl_params_recommended(1, null(), &mut p),
            OMRCTL_ERR_NULL
        );
        assert_eq!(
            omrctl_params_recommended(1, &m, null_mut()),
            OMRCTL_ERR_NULL
        );
        assert_eq!(omrctl_params_recommended(3, &m, &mut p), OMRCTL_ERR_CASE);
        assert_eq!(omrctl_step(null_mut(), &i, &mut o), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_step(&mut *c, null(), &mut o), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_step(&mut *c, &i, null_mut()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_last_u(null(), u.as_mut_ptr()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_last_u(&*c, null_mut()), OMRCTL_ERR_NULL);
        assert_eq!(
            omrctl_last_u(&*c, u.as_mut_ptr().cast::<u8>().add(1).cast()),
            OMRCTL_ERR_NULL
        );
        assert_eq!(omrctl_reset(null_mut()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_snapshot(null(), &mut s), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_snapshot(&*c, null_mut()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_restore(null_mut(), &s, 0), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_restore(&mut *c, null(), 0), OMRCTL_ERR_NULL);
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
        assert_eq!(omrctl_restore(&mut *z, &s, 0), OMRCTL_ERR_UNINITIALISED);
        assert_eq!(omrctl_last_u(&*z, u.as_mut_ptr()), OMRCTL_ERR_UNINITIALISED);
        assert_eq!(omrctl_init(&mut *z, 3, PERIOD), OMRCTL_ERR_CASE);
        assert_eq!(omrctl_params_paper(0, &mut p), OMRCTL_ERR_CASE);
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
        size_of::<omrctl_model>(),
    ];
    let [c, i, o, s, p, m] = sizes;
    assert_eq!(
        omrctl_abi_check(OMRCTL_ABI_VERSION, c, i, o, s, p, m),
        OMRCTL_OK
    );
    assert_eq!(
        omrctl_abi_check(OMRCTL_ABI_VERSION + 1, c, i, o, s, p, m),
        OMRCTL_ERR_ABI
    );
    assert_eq!(
        omrctl_abi_check(OMRCTL_ABI_VERSION, c - 8, i, o, s, p, m),
        OMRCTL_ERR_ABI
    );
    assert_eq!(
        omrctl_abi_check(OMRCTL_ABI_VERSION, c, i, o, s, p, m + 8),
        OMRCTL_ERR_ABI
    );
    eprintln!("omrctl-c: sizes {sizes:?}");
    assert_eq!(sizes, [2304, 64, 128, 664, 1064, 112]);
    let mut names = Vec::new();
    for st in 0..=11 {
        // SAFETY: a static NUL-terminated string.
        let name = unsafe { CStr::from_ptr(omrctl_status_name(st)) }
            .to_str()
            .unwrap();
        assert!(name.starts_with("OMRCTL_"), "{st}: {name}");
        names.push(name);
    }
    names.sort();
    names.dedup();
    assert_eq!(names.len(), 12, "two statuses share a name");
    // Rust and C agree on the slot's room to spare.
    assert!(size_of::<Slot>() <= size_of::<omrctl_controller>());
    eprintln!(
        "omrctl-c: slot {} of {} bytes",
        size_of::<Slot>(),
        size_of::<omrctl_controller>()
    );
}

#[test]
fn the_c_estimator_is_the_core_estimator() {
    use omrctl_core::{DefaultEstimator, EstimatorInput, EstimatorParams, PoseFix, RobotModel};
    let mut p = omrctl_estimator_params_default_value();
    p.pose_0 = [0.1, 0.0, 0.0];
    let mut m = model_paper_value();
    let mut storage = Box::new(omrctl_estimator::zeroed());
    let est: *mut omrctl_estimator = &mut *storage;
    // SAFETY: valid pointers to live objects.
    unsafe {
        assert_eq!(omrctl_estimator_init(est, &p, &m, 1e-3), OMRCTL_OK);
    }
    let core_p = EstimatorParams::<f32> {
        pose_0: nalgebra::Vector3::new(0.1, 0.0, 0.0),
        ..Default::default()
    };
    let mut core = DefaultEstimator::<f32>::new(core_p, RobotModel::<f64>::paper().cast()).unwrap();
    let mut out = omrctl_estimator_output_zero();
    for k in 0..400u32 {
        let input = omrctl_estimator_input {
            ticks: (u32::MAX - 100).wrapping_add(k),
            counts: [k * 2, 0u32.wrapping_sub(k), k / 3],
            gyro_z: 0.01,
            u: [1.0, -0.5, 0.25],
            fix: [0.1, 0.0, 0.0],
            fix_age: 0.02,
            has_u: true,
            has_fix: k % 20 == 0,
        };
        // SAFETY: valid pointers.
        assert_eq!(
            unsafe { omrctl_estimator_update(est, &input, &mut out) },
            OMRCTL_OK
        );
        let o = core
            .update_at_ticks(
                input.ticks,
                1e-3,
                &EstimatorInput {
                    dt: 0.0,
                    counts: input.counts,
                    gyro_z: 0.01,
                    u: Some(nalgebra::Vector3::new(1.0, -0.5, 0.25)),
                    pose_fix: input.has_fix.then_some(PoseFix {
                        xi: nalgebra::Vector3::new(0.1, 0.0, 0.0),
                        age: 0.02,
                    }),
                },
            )
            .unwrap();
        assert_eq!(out.xi, [o.xi[0], o.xi[1], o.xi[2]]);
        assert_eq!(out.xi_dot, [o.xi_dot[0], o.xi_dot[1], o.xi_dot[2]]);
        assert_eq!(out.slipping, o.slipping);
        assert_eq!(out.fix_accepted, o.fix_accepted);
    }
    // Errors leave the output unwritten and name the class of fault.
    let bad = omrctl_estimator_input {
        ticks: (u32::MAX - 100).wrapping_add(400),
        gyro_z: f32::NAN,
        ..Default::default()
    };
    let before = out;
    // SAFETY: valid pointers, and NULLs.
    unsafe {
        assert_eq!(
            omrctl_estimator_update(est, &bad, &mut out),
            OMRCTL_ERR_NON_FINITE
        );
        assert_eq!(out, before);
        assert_eq!(
            omrctl_estimator_update(core::ptr::null_mut(), &bad, &mut out),
            OMRCTL_ERR_NULL
        );
        assert_eq!(omrctl_estimator_reset(est), OMRCTL_OK);
        p.gyro_noise = -1.0;
        assert_eq!(omrctl_estimator_init(est, &p, &m, 1e-3), OMRCTL_ERR_PARAM);
        assert_eq!(
            omrctl_estimator_update(est, &bad, &mut out),
            OMRCTL_ERR_UNINITIALISED
        );
        m.m = -1.0;
        assert_eq!(omrctl_estimator_init(est, &p, &m, 1e-3), OMRCTL_ERR_PARAM);
    }
}

fn omrctl_estimator_params_default_value() -> omrctl_estimator_params {
    let mut p = core::mem::MaybeUninit::<omrctl_estimator_params>::uninit();
    // SAFETY: a valid pointer; the function writes the whole struct on OMRCTL_OK.
    unsafe {
        assert_eq!(omrctl_estimator_params_default(p.as_mut_ptr()), OMRCTL_OK);
        p.assume_init()
    }
}

fn model_paper_value() -> omrctl_model {
    let mut m = core::mem::MaybeUninit::<omrctl_model>::uninit();
    // SAFETY: as above.
    unsafe {
        assert_eq!(omrctl_model_paper(m.as_mut_ptr()), OMRCTL_OK);
        m.assume_init()
    }
}

fn omrctl_estimator_output_zero() -> omrctl_estimator_output {
    omrctl_estimator_output {
        xi: [0.0; 3],
        xi_dot: [0.0; 3],
        nu: [0.0; 3],
        wheel_speeds: [0.0; 3],
        slip: [0.0; 3],
        slipping: [false; 3],
        gyro_bias: 0.0,
        xi_sigma: [0.0; 3],
        fix_accepted: false,
        fix_rejected: false,
        fix_reset: false,
        fix_distance: 0.0,
        dt: 0.0,
    }
}

/// One input of the snapshot tests: sample `k` (a fix every 20th, aged 0).
fn est_input(k: u32) -> omrctl_estimator_input {
    omrctl_estimator_input {
        ticks: 1000 + k,
        counts: [k * 2, 0u32.wrapping_sub(k), k / 3],
        gyro_z: 0.01,
        u: [1.0, -0.5, 0.25],
        fix: [0.1, 0.0, 0.0],
        fix_age: 0.0,
        has_u: true,
        has_fix: k % 20 == 0,
    }
}

fn core_input(i: &omrctl_estimator_input) -> omrctl_core::EstimatorInput<f32> {
    omrctl_core::EstimatorInput {
        dt: 0.0,
        counts: i.counts,
        gyro_z: i.gyro_z,
        u: i.has_u.then(|| nalgebra::Vector3::from(i.u)),
        pose_fix: i.has_fix.then(|| omrctl_core::PoseFix {
            xi: nalgebra::Vector3::from(i.fix),
            age: i.fix_age,
        }),
    }
}

/// The 8-sample estimator is the core's `Estimator<f32, 8>`; its snapshot, restore (with
/// an empty history) and re-anchor are the core's state copies; errors leave the state.
#[test]
fn the_8_sample_estimator_snapshots_restores_and_reanchors_as_the_core() {
    use omrctl_core::{Estimator, EstimatorParams, RobotModel};
    let p = omrctl_estimator_params_default_value();
    let m = model_paper_value();
    let mut storage = Box::new(omrctl_estimator8::zeroed());
    let est: *mut omrctl_estimator8 = &mut *storage;
    let mut core = Estimator::<f32, 8>::new(
        EstimatorParams::default(),
        RobotModel::<f64>::paper().cast(),
    )
    .unwrap();
    let mut out = omrctl_estimator_output_zero();
    let mut snap = omrctl_estimator_state::default();
    // SAFETY: valid pointers to live objects (and NULLs, refused).
    unsafe {
        assert_eq!(
            omrctl_estimator8_update(est, &est_input(0), &mut out),
            OMRCTL_ERR_UNINITIALISED
        );
        assert_eq!(
            omrctl_estimator8_snapshot(est, &mut snap),
            OMRCTL_ERR_UNINITIALISED
        );
        assert_eq!(omrctl_estimator8_init(est, &p, &m, 1e-3), OMRCTL_OK);
        let step = |k: u32, core: &mut Estimator<f32, 8>, out: &mut omrctl_estimator_output| {
            let i = est_input(k);
            assert_eq!(omrctl_estimator8_update(est, &i, out), OMRCTL_OK);
            let o = core
                .update_at_ticks(i.ticks, 1e-3, &core_input(&i))
                .unwrap();
            assert_eq!(out.xi, [o.xi[0], o.xi[1], o.xi[2]], "sample {k}");
            assert_eq!(
                out.xi_dot,
                [o.xi_dot[0], o.xi_dot[1], o.xi_dot[2]],
                "sample {k}"
            );
            assert_eq!(out.fix_accepted, o.fix_accepted, "sample {k}");
        };
        for k in 0..150 {
            step(k, &mut core, &mut out);
        }
        assert_eq!(omrctl_estimator8_snapshot(est, &mut snap), OMRCTL_OK);
        let s = core.state();
        assert_eq!(snap.x, s.x);
        assert_eq!(snap.p[4..8], s.p[1], "row-major");
        assert_eq!(snap.p_pose[..], *s.p_pose.as_slice());
        assert_eq!(
            (snap.steps, snap.counts_prev, snap.ticks_prev),
            (150, s.counts_prev, 1149)
        );
        // Run on, then restore the snapshot: both continue as the core does from the
        // same state with an empty history.
        let mut kept = *s;
        for k in 150..170 {
            step(k, &mut core, &mut out);
        }
        assert_eq!(omrctl_estimator8_restore(est, &snap), OMRCTL_OK);
        for h in &mut kept.history {
            *h = [0.0; 10];
        }
        kept.head = 0;
        kept.len = 0;
        core.restore(kept).unwrap();
        for k in 150..200 {
            step(k, &mut core, &mut out);
        }
        // A snapshot with a NaN or a negative variance is refused, the state kept.
        let mut bad = snap;
        bad.pose[1] = f32::NAN;
        assert_eq!(omrctl_estimator8_restore(est, &bad), OMRCTL_ERR_STATE);
        bad = snap;
        bad.p[0] = -1.0;
        assert_eq!(omrctl_estimator8_restore(est, &bad), OMRCTL_ERR_STATE);
        step(200, &mut core, &mut out);
        // Re-anchor after a stall: the encoders and the clock restart from this sample,
        // so a jump that would be refused (a wheel above omega_max) is not one.
        let mut far = est_input(201);
        far.counts = [900_000, 3, 4];
        assert_eq!(
            omrctl_estimator8_update(est, &far, &mut out),
            OMRCTL_ERR_PARAM
        );
        assert_eq!(omrctl_estimator8_reanchor(est, &far), OMRCTL_OK);
        let mut cs = *core.state();
        cs.counts_prev = far.counts;
        cs.ticks_prev = far.ticks;
        core.restore(cs).unwrap();
        assert_eq!(omrctl_estimator8_snapshot(est, &mut snap), OMRCTL_OK);
        assert_eq!((snap.counts_prev, snap.ticks_prev), (far.counts, far.ticks));
        let mut next = far;
        next.ticks += 1;
        assert_eq!(omrctl_estimator8_update(est, &next, &mut out), OMRCTL_OK);
        let o = core
            .update_at_ticks(next.ticks, 1e-3, &core_input(&next))
            .unwrap();
        assert_eq!(out.xi, [o.xi[0], o.xi[1], o.xi[2]]);
        // NULLs.
        assert_eq!(omrctl_estimator8_reanchor(est, null()), OMRCTL_ERR_NULL);
        assert_eq!(
            omrctl_estimator8_restore(null_mut(), &snap),
            OMRCTL_ERR_NULL
        );
        assert_eq!(omrctl_estimator8_snapshot(est, null_mut()), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_estimator8_reset(null_mut()), OMRCTL_ERR_NULL);
        // Reset: the next update is a first one again.
        assert_eq!(omrctl_estimator8_reset(est), OMRCTL_OK);
        assert_eq!(omrctl_estimator8_snapshot(est, &mut snap), OMRCTL_OK);
        assert_eq!(snap.steps, 0);
    }
}

/// The 64-sample estimator has the same snapshot, restore and re-anchor.
#[test]
fn the_64_sample_estimator_snapshots_restores_and_reanchors() {
    let p = omrctl_estimator_params_default_value();
    let m = model_paper_value();
    let mut a = Box::new(omrctl_estimator::zeroed());
    let mut b = Box::new(omrctl_estimator::zeroed());
    let (ea, eb): (*mut omrctl_estimator, *mut omrctl_estimator) = (&mut *a, &mut *b);
    let (mut oa, mut ob) = (
        omrctl_estimator_output_zero(),
        omrctl_estimator_output_zero(),
    );
    let mut snap = omrctl_estimator_state::default();
    // SAFETY: valid pointers to live objects.
    unsafe {
        assert_eq!(omrctl_estimator_init(ea, &p, &m, 1e-3), OMRCTL_OK);
        assert_eq!(omrctl_estimator_init(eb, &p, &m, 1e-3), OMRCTL_OK);
        for k in 0..120 {
            assert_eq!(
                omrctl_estimator_update(ea, &est_input(k), &mut oa),
                OMRCTL_OK
            );
        }
        assert_eq!(omrctl_estimator_snapshot(ea, &mut snap), OMRCTL_OK);
        assert_eq!(omrctl_estimator_restore(eb, &snap), OMRCTL_OK);
        // Fixes of age 0 need no history: the two continue bit for bit.
        for k in 120..200 {
            assert_eq!(
                omrctl_estimator_update(ea, &est_input(k), &mut oa),
                OMRCTL_OK
            );
            assert_eq!(
                omrctl_estimator_update(eb, &est_input(k), &mut ob),
                OMRCTL_OK
            );
            assert_eq!(oa, ob, "sample {k}");
        }
        let mut far = est_input(9000);
        far.counts = [7, 900_000, 9];
        assert_eq!(omrctl_estimator_reanchor(ea, &far), OMRCTL_OK);
        assert_eq!(omrctl_estimator_snapshot(ea, &mut snap), OMRCTL_OK);
        assert_eq!((snap.counts_prev, snap.ticks_prev), (far.counts, far.ticks));
        assert_eq!(omrctl_estimator_reanchor(null_mut(), &far), OMRCTL_ERR_NULL);
        snap.score[2] = f32::INFINITY;
        assert_eq!(omrctl_estimator_restore(eb, &snap), OMRCTL_ERR_STATE);
    }
}

/// The trace words of a parameter set give its C struct, every bit; wrong lengths and
/// words that are no value of their field are refused.
#[test]
fn parameters_from_trace_words_are_the_parameters() {
    for case in [PaperCase::Case1, PaperCase::Case2] {
        let p = omrctl_fw_ctl::params(Preset::Recommended, case);
        let words = omrctl_fw_ctl::codec::params_to_words(&p);
        let mut c = core::mem::MaybeUninit::<omrctl_params>::uninit();
        // SAFETY: valid pointers; `words` holds OMRCTL_PARAM_WORDS words.
        let c = unsafe {
            assert_eq!(
                omrctl_params_from_words(words.as_ptr(), words.len(), 1e-3, c.as_mut_ptr()),
                OMRCTL_OK
            );
            c.assume_init()
        };
        assert_eq!(c, params_to_c(&p, 1e-3));
        let mut out = c;
        // SAFETY: as above (a shorter length is refused before any read).
        unsafe {
            assert_eq!(
                omrctl_params_from_words(words.as_ptr(), words.len() - 1, 1e-3, &mut out),
                OMRCTL_ERR_PARAM
            );
            assert_eq!(
                omrctl_params_from_words(null(), words.len(), 1e-3, &mut out),
                OMRCTL_ERR_NULL
            );
            assert_eq!(
                omrctl_params_from_words(words.as_ptr(), words.len(), 1e-3, null_mut()),
                OMRCTL_ERR_NULL
            );
        }
        // A flag word that is neither 0 nor 1: find one by flipping each word to 2.
        let mut scratch = c;
        let refused: Vec<usize> = (0..words.len())
            .filter(|&i| {
                let mut w = words;
                w[i] = 2;
                // SAFETY: valid pointers.
                unsafe {
                    omrctl_params_from_words(w.as_ptr(), w.len(), 1e-3, &mut scratch)
                        == OMRCTL_ERR_PARAM
                }
            })
            .collect();
        assert!(!refused.is_empty(), "some word is a flag or a code");
        let mut w = words;
        w[refused[0]] = 2;
        // SAFETY: valid pointers.
        unsafe { omrctl_params_from_words(w.as_ptr(), w.len(), 1e-3, &mut out) };
        assert_eq!(out, c, "a refused set leaves the struct");
    }
}

/// `omrctl_sin_cos_f32` is the core's, bit for bit, over the on-board circle's range.
#[test]
fn sin_cos_is_the_cores() {
    let (mut s, mut c) = (0.0f32, 0.0f32);
    for k in (0..20_000u32).step_by(37).chain([u32::MAX]) {
        let x = 0.4 * (k as f32 / 1000.0);
        // SAFETY: valid pointers.
        assert_eq!(unsafe { omrctl_sin_cos_f32(x, &mut s, &mut c) }, OMRCTL_OK);
        let (ws, wc) = omrctl_core::sin_cos_f32(x);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (ws.to_bits(), wc.to_bits()),
            "x = {x}"
        );
    }
    // SAFETY: NULLs are refused.
    unsafe {
        assert_eq!(omrctl_sin_cos_f32(1.0, null_mut(), &mut c), OMRCTL_ERR_NULL);
        assert_eq!(omrctl_sin_cos_f32(1.0, &mut s, null_mut()), OMRCTL_ERR_NULL);
    }
}
