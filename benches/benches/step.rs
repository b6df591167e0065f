//! Latency of one steady-state control step, its fuzzy basis, the 3375-rule variant, and
//! the libm calls that bound it from below (see docs/BENCHMARKS.md).
//!
//! `cargo bench -p omrctl-benches` (or `cargo bench` from the repository root). Every
//! group is short (0.5 s warm-up, 1–3 s of samples): the whole run takes about 40 s
//! on two cores, plus the build.

use std::hint::black_box;
use std::time::Duration;

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion, Throughput};
use nalgebra::{SVector, Vector3};
use omrctl_benches::{full_grid_params, per_axis_135_params, Replay};
use omrctl_core::{FuzzyBasis, PaperCase, PaperParams, PerAxisFls, Real};

/// Recorded steady state: 10 s of closed loop (ρ = 0.053, ρ_∞ = 0.05), then 4096 steps
/// (4.1 s of the circle) that the benches cycle through.
const WARM_S: f64 = 10.0;
const N_REC: usize = 4096;

fn short(g: &mut BenchmarkGroup<'_, WallTime>) {
    g.warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(60);
}

fn step<T: Real>(c: &mut Criterion, name: &str) {
    let mut r = Replay::new(PaperParams::<T>::paper(PaperCase::Case1), WARM_S, N_REC);
    let mut g = c.benchmark_group("step");
    short(&mut g);
    g.bench_function(name, |b| b.iter(|| black_box(r.step())));
    g.finish();
}

fn step_f64(c: &mut Criterion) {
    step::<f64>(c, "f64_45_rules");
}

fn step_f32(c: &mut Criterion) {
    step::<f32>(c, "f32_45_rules");
}

fn step_135(c: &mut Criterion) {
    let mut r = Replay::new(per_axis_135_params(), WARM_S, N_REC);
    let mut g = c.benchmark_group("step");
    short(&mut g);
    g.bench_function("f64_135_rules", |b| b.iter(|| black_box(r.step())));
    g.finish();
}

fn step_full_grid(c: &mut Criterion) {
    // Fewer recorded steps: each costs tens of µs, and the state is 160 KB.
    let mut r = Replay::new(full_grid_params(), WARM_S, 1024);
    let mut g = c.benchmark_group("step");
    g.warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3))
        .sample_size(30);
    g.bench_function("f64_3375_rules", |b| b.iter(|| black_box(r.step())));
    g.finish();
}

/// The basis alone, on the recorded poses and velocities (cycled).
fn basis<T: Real>(c: &mut Criterion, name: &str) {
    let r = Replay::new(PaperParams::<T>::paper(PaperCase::Case1), WARM_S, N_REC);
    let xs: Vec<(Vector3<T>, Vector3<T>)> =
        r.trace.inputs.iter().map(|i| (i.xi, i.xi_dot)).collect();
    let fls = PerAxisFls::<T, 5, 3>::paper();
    let mut out = SVector::<T, 45>::zeros();
    let mut k = 0;
    let mut g = c.benchmark_group("basis");
    short(&mut g);
    g.bench_function(name, |b| {
        b.iter(|| {
            let (xi, xd) = &xs[k];
            k = (k + 1) % xs.len();
            fls.basis_into(black_box(xi), black_box(xd), &mut out);
            black_box(&out);
        })
    });
    g.finish();
}

fn basis_f64(c: &mut Criterion) {
    basis::<f64>(c, "f64_45");
}

fn basis_f32(c: &mut Criterion) {
    basis::<f32>(c, "f32_45");
}

/// 64 arguments spread evenly over `[lo, hi]`.
fn spread<T: Real>(lo: f64, hi: f64) -> [T; 64] {
    core::array::from_fn(|k| nalgebra::convert(lo + (hi - lo) * k as f64 / 63.0))
}

/// One libm function over 64 independent arguments per iteration: the per-call cost when
/// calls overlap, as the step's 27 exp, 3 atanh, ... mostly do (time / 64 = per call).
fn per_call<T: Real>(
    g: &mut BenchmarkGroup<'_, WallTime>,
    name: &str,
    args: [T; 64],
    f: impl Fn(T) -> T,
) {
    g.bench_function(name, |b| {
        let mut out = [T::zero(); 64];
        b.iter(|| {
            // black_box per argument keeps the calls scalar (no vectorised div/sqrt), as
            // they are in the step; storing the results keeps them independent.
            for (o, &x) in out.iter_mut().zip(args.iter()) {
                *o = f(black_box(x));
            }
            black_box(&out);
        })
    });
}

/// Per-call costs of the transcendental functions and divisions the step makes, over the
/// argument ranges it sees in steady state (exp: Gaussian memberships and ρ(t); atanh:
/// |e/ρ| ≤ 0.05; sin_cos: θ; exp_m1: −(det/w)²).
fn floor<T: Real>(c: &mut Criterion, ty: &str) {
    let mut g = c.benchmark_group(format!("floor_{ty}_x64"));
    g.warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(40)
        .throughput(Throughput::Elements(64));
    // The harness alone (black_box, store): subtract it from the others.
    per_call(&mut g, "identity", spread::<T>(-6.0, 0.0), |x| x);
    per_call(&mut g, "exp", spread::<T>(-6.0, 0.0), |x| x.exp());
    per_call(&mut g, "atanh", spread::<T>(-0.05, 0.05), |x| x.atanh());
    per_call(&mut g, "sin_cos", spread::<T>(-0.3, 0.3), |x| {
        let (s, c) = x.sin_cos();
        s + c
    });
    per_call(&mut g, "exp_m1", spread::<T>(-0.01, 0.0), |x| x.exp_m1());
    per_call(&mut g, "sqrt", spread::<T>(0.01, 4.0), |x| x.sqrt());
    let one = T::one();
    per_call(&mut g, "div", spread::<T>(0.5, 2.0), move |x| one / x);
    g.finish();
}

fn floor_f64(c: &mut Criterion) {
    floor::<f64>(c, "f64");
}

fn floor_f32(c: &mut Criterion) {
    floor::<f32>(c, "f32");
}

criterion_group!(
    benches,
    step_f64,
    step_f32,
    step_135,
    basis_f64,
    basis_f32,
    step_full_grid,
    floor_f64,
    floor_f32
);
criterion_main!(benches);
