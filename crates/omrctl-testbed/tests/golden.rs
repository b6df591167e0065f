//! The cross-language golden file `tests/golden/plant11.json`, written from this test bed
//! and read by both test suites (`tests/test_package_golden.py` on the Python side):
//!
//! - `plant`: plant (11) (Section 4's robot and h, [`Plant::default`]) from ξ(0) = (0.1,
//!   0.1, 0.1), ξ̇(0) = 0, under a fixed voltage sequence held for 10 ms each; its states,
//!   the error `e` to Section 4's circle at each sample, and the IAE, control energy and
//!   tail of that error over the samples ([`Integrals`], the definitions of `omrctl.loop.metrics`);
//! - `closed_loop`: Section 4's Case 1 with the paper preset (f64) at 1 kHz for 6 s
//!   ([`Scenario::paper`]): the IAE, the control energy, the tail max |e| over the last
//!   5 s and the max |e_i|/ρ_i.
//!
//! Here the file must be what this code writes: its text outside the numbers to the byte,
//! each number within 1e-12 relative. Within one build the numbers are bitwise equal; the
//! core's sin and cos (in `H(θ)` and the controller) come from `std` or from `libm`
//! depending on the build's features (`cargo test -p omrctl-testbed` builds the core
//! without `std`, `cargo test --workspace` with it, as the bindings enable it), which
//! moves the last bits (measured: at most 1.2e-13 relative, on an error component near
//! zero; the closed-loop figures agree to the bit). `OMRCTL_BLESS=1`
//! rewrites it (`scripts/codegen` does, with `-p omrctl-testbed`).

use nalgebra::Vector3;
use omrctl_core::{PaperCase, PaperParams};
use omrctl_testbed::{circle, Integrals, Plant, Scenario, PAPER_XI0};
use std::fmt::Write;

/// Samples of the plant section and their interval (s).
const N: usize = 100;
const DT: f64 = 0.01;
/// The tail window of the plant section (s).
const TAIL: f64 = 0.5;

/// The fixed voltage sequence: smooth, within ±6 V, different on each wheel.
fn voltage(k: usize) -> [f64; 3] {
    let x = k as f64;
    [
        6.0 * (0.3 * x).sin(),
        4.0 * (0.2 * x).cos(),
        3.0 * (0.1 * x + 1.0).sin(),
    ]
}

fn vec(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

fn rows(rows: &[[f64; 3]]) -> String {
    let items: Vec<String> = rows.iter().map(|r| vec(r)).collect();
    format!("[\n      {}\n    ]", items.join(",\n      "))
}

/// Largest |e_i| over the samples with `t >= t_end - window`, as `omrctl.loop.metrics`.
fn tail_max(t: &[f64], e: &[[f64; 3]], window: f64) -> f64 {
    let t_end = t.last().copied().unwrap_or(0.0);
    t.iter()
        .zip(e)
        .filter(|(&tk, _)| tk >= t_end - window)
        .flat_map(|(_, ek)| ek.iter().map(|x| x.abs()))
        .fold(0.0, f64::max)
}

fn plant_section() -> String {
    let plant = Plant::default();
    let (mut xi, mut xd) = (Vector3::from(PAPER_XI0), Vector3::zeros());
    let (mut t, mut u, mut xis, mut xds, mut e) = (vec![], vec![], vec![], vec![], vec![]);
    let mut integrals = Integrals::default();
    for k in 0..N {
        let tk = k as f64 * DT;
        let uk = Vector3::from(voltage(k));
        let ek = xi - circle(tk).0;
        integrals.add(&ek, &uk, DT);
        t.push(tk);
        u.push(uk.into());
        xis.push(xi.into());
        xds.push(xd.into());
        e.push(ek.into());
        plant.advance(&mut xi, &mut xd, &uk, &Vector3::zeros(), DT);
    }
    xis.push(xi.into());
    xds.push(xd.into());
    let mut s = String::new();
    let _ = write!(
        s,
        "  \"plant\": {{\n    \"dt\": {DT:?},\n    \"xi0\": {},\n    \"tail_window\": {TAIL:?},\n    \
         \"t\": {},\n    \"u\": {},\n    \"xi\": {},\n    \"xi_dot\": {},\n    \
         \"e\": {},\n    \"iae\": {:?},\n    \"energy\": {:?},\n    \"tail_max_e\": {:?}\n  }}",
        vec(&PAPER_XI0),
        vec(&t),
        rows(&u),
        rows(&xis),
        rows(&xds),
        rows(&e),
        integrals.iae,
        integrals.energy,
        tail_max(&t, &e, TAIL),
    );
    s
}

fn closed_loop_section() -> String {
    let (rate, duration) = (1000.0, 6.0);
    let (mut t, mut e) = (vec![], vec![]);
    let run = Scenario::paper(rate, duration).run_with(
        PaperParams::<f64>::paper(PaperCase::Case1),
        |s| {
            t.push(s.t);
            e.push((s.xi - circle(s.t).0).into());
        },
    );
    assert!(run.all_finite && run.errors == 0, "{run:?}");
    format!(
        "  \"closed_loop\": {{\n    \"preset\": \"paper\",\n    \"case\": 1,\n    \
         \"rate_hz\": {rate:?},\n    \"duration\": {duration:?},\n    \"samples\": {},\n    \
         \"iae\": {:?},\n    \"energy\": {:?},\n    \"tail_max_e\": {:?},\n    \"max_ratio\": {:?}\n  }}",
        t.len(),
        run.iae,
        run.energy,
        tail_max(&t, &e, 5.0),
        run.max_ratio,
    )
}

fn golden() -> String {
    format!("{{\n{},\n{}\n}}\n", plant_section(), closed_loop_section())
}

#[test]
fn golden_file_is_what_the_test_bed_computes() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/golden/plant11.json");
    let want = golden();
    if std::env::var_os("OMRCTL_BLESS").is_some() {
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        agree(&have, &want, 1e-12),
        "tests/golden/plant11.json differs from what the test bed computes: if the change \
         is meant, rewrite it with scripts/codegen (OMRCTL_BLESS=1) and say why"
    );
}

fn is_number_char(c: char) -> bool {
    c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')
}

/// The text with every number replaced by `#`, and the numbers.
fn split(text: &str) -> (String, Vec<f64>) {
    let (mut shape, mut numbers, mut token) = (String::new(), vec![], String::new());
    for c in text.chars().chain(std::iter::once(' ')) {
        if is_number_char(c) && !(token.is_empty() && matches!(c, 'e' | 'E')) {
            token.push(c);
            continue;
        }
        if !token.is_empty() {
            match token.parse::<f64>() {
                Ok(x) => {
                    shape.push('#');
                    numbers.push(x);
                }
                Err(_) => shape.push_str(&token),
            }
            token.clear();
        }
        shape.push(c);
    }
    (shape, numbers)
}

/// Same text outside the numbers, and every number within `rel` of the other.
fn agree(a: &str, b: &str, rel: f64) -> bool {
    let ((sa, na), (sb, nb)) = (split(a), split(b));
    sa == sb
        && na.len() == nb.len()
        && na
            .iter()
            .zip(&nb)
            .all(|(x, y)| x == y || (x - y).abs() <= rel * x.abs().max(y.abs()))
}

/// The comparison is not vacuous: a figure moved by 1e-9 relative, or a changed key, is
/// refused; the same figure a few ulps away is accepted.
#[test]
fn the_comparison_sees_a_moved_figure() {
    let want = golden();
    let iae = "\"iae\": 0.4797999309297234";
    assert!(want.contains(iae));
    let moved = want.replacen(iae, "\"iae\": 0.4797999313", 1);
    assert!(!agree(&moved, &want, 1e-12));
    let ulps = want.replacen(iae, "\"iae\": 0.4797999309297236", 1);
    assert!(agree(&ulps, &want, 1e-12) && ulps != want);
    assert!(!agree(
        &want.replacen("\"iae\"", "\"iea\"", 1),
        &want,
        1e-12
    ));
}
