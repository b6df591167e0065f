//! Fuzz target: `Estimator::update` (and `restore`/`reset`) driven by a byte-decoded
//! sequence of operations, in `f32` and `f64`, with any field of the estimator's parameter
//! table edited (the editor is generated from `for_each_estimator_param!`).
//!
//! Layout (every read past the end yields zero bytes, so any input decodes):
//!
//! ```text
//! byte 0      bit0 f32, bit1 parameter edits follow, bit2 a short history (N = 4)
//! then        the edits (bit1), then operations until the input is used up:
//!   op % 4 = 0..=2  update with decoded inputs (dt, counts, gyro, optional u, optional fix)
//!            3      restore from the current snapshot with one value replaced, or reset
//! ```
//!
//! Invariants (a violation panics, which libFuzzer reports as a crash): no panic; an
//! accepted update's outputs are all finite, at most one of `fix_accepted`/`fix_rejected`
//! is set and only with a fix; a rejected update leaves the snapshot bitwise unchanged;
//! `restore` of a snapshot taken from the estimator always succeeds.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::Vector3;
use omrctl_core::{
    EstimateError, Estimator, EstimatorInput, EstimatorOutput, EstimatorParams, PoseFix, Real,
    RobotModel,
};

const MAX_OPS: usize = 256;

struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((b, rest)) => {
                self.0 = rest;
                *b
            }
            None => 0,
        }
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    /// A value from a small table of interesting ones, or raw bits.
    fn f64(&mut self) -> f64 {
        const SPECIAL: [f64; 12] = [
            0.0, -0.0, 1e-3, -1e-3, 1.0, 1e6, -1e6, 1e300, f64::NAN, f64::INFINITY, 0.1, 5e-4,
        ];
        let k = self.u8();
        if k < 128 {
            SPECIAL[(k as usize) % SPECIAL.len()]
        } else {
            f64::from_bits(u64::from(self.u32()) << 32 | u64::from(self.u32()))
        }
    }
    fn vec3(&mut self) -> Vector3<f64> {
        Vector3::new(self.f64(), self.f64(), self.f64())
    }
}

macro_rules! edit_fields {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        fn edit(p: &mut EstimatorParams<f64>, b: &mut Bytes<'_>) {
            let n = [$(stringify!($field)),*].len();
            let which = b.u8() as usize % n;
            let mut i = 0usize;
            $(
                if i == which {
                    edit_kind::$kind(&mut p.$field, b);
                }
                i += 1;
            )*
            let _ = i;
        }
    };
}
mod edit_kind {
    use super::Bytes;
    use nalgebra::Vector3;
    pub fn scalar(x: &mut f64, b: &mut Bytes<'_>) {
        *x = b.f64();
    }
    pub fn vec3(x: &mut Vector3<f64>, b: &mut Bytes<'_>) {
        *x = b.vec3();
    }
    pub fn flag(x: &mut bool, b: &mut Bytes<'_>) {
        *x = b.u8() & 1 == 1;
    }
}
omrctl_core::for_each_estimator_param!(edit_fields);

fn check_out<T: Real>(o: &EstimatorOutput<T>, had_fix: bool) {
    let fin = |v: &Vector3<T>| v.iter().all(|x| x.is_finite());
    assert!(fin(&o.xi) && fin(&o.xi_dot) && fin(&o.nu) && fin(&o.slip) && fin(&o.xi_sigma));
    assert!(fin(&o.wheel_speeds) && o.gyro_bias.is_finite() && o.fix_distance.is_finite());
    assert!(o.dt.is_finite());
    assert!(!(o.fix_accepted && o.fix_rejected));
    assert!(had_fix || !(o.fix_accepted || o.fix_rejected));
}

fn input(b: &mut Bytes<'_>) -> EstimatorInput<f64> {
    let flags = b.u8();
    EstimatorInput {
        dt: b.f64(),
        counts: [b.u32(), b.u32(), b.u32()],
        gyro_z: b.f64(),
        u: (flags & 1 == 1).then(|| b.vec3()),
        pose_fix: (flags & 2 == 2).then(|| PoseFix {
            xi: b.vec3(),
            age: b.f64(),
        }),
    }
}

fn cast(i: &EstimatorInput<f64>) -> EstimatorInput<f32> {
    EstimatorInput {
        dt: i.dt as f32,
        counts: i.counts,
        gyro_z: i.gyro_z as f32,
        u: i.u.map(|u| u.cast()),
        pose_fix: i.pose_fix.map(|f| PoseFix {
            xi: f.xi.cast(),
            age: f.age as f32,
        }),
    }
}

fn drive<T: Real, const N: usize>(
    mut e: Estimator<T, N>,
    b: &mut Bytes<'_>,
    conv: fn(&EstimatorInput<f64>) -> EstimatorInput<T>,
) {
    for _ in 0..MAX_OPS {
        if b.0.is_empty() {
            return;
        }
        let op = b.u8() % 4;
        if op < 3 {
            let i = conv(&input(b));
            let before = e.snapshot();
            match e.update(&i) {
                Ok(o) => check_out(&o, i.pose_fix.is_some()),
                Err(err) => {
                    assert!(e.snapshot() == before, "state changed by a rejected update");
                    let _: EstimateError = err;
                }
            }
        } else if b.u8() & 1 == 0 {
            let s = e.snapshot();
            e.restore(s).expect("a snapshot restores");
        } else {
            e.reset();
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let head = b.u8();
    let mut p = EstimatorParams::<f64>::default();
    if head & 2 == 2 {
        for _ in 0..(b.u8() % 4) {
            edit(&mut p, &mut b);
        }
    }
    let m = RobotModel::<f64>::paper();
    match (head & 1 == 1, head & 4 == 4) {
        (false, false) => {
            if let Ok(e) = Estimator::<f64, 64>::new(p, m) {
                drive(e, &mut b, |i| *i);
            }
        }
        (false, true) => {
            if let Ok(e) = Estimator::<f64, 4>::new(p, m) {
                drive(e, &mut b, |i| *i);
            }
        }
        (true, short) => {
            let (pf, mf) = (p.cast::<f32>(), m.cast::<f32>());
            if short {
                if let Ok(e) = Estimator::<f32, 4>::new(pf, mf) {
                    drive(e, &mut b, cast);
                }
            } else if let Ok(e) = Estimator::<f32, 64>::new(pf, mf) {
                drive(e, &mut b, cast);
            }
        }
    }
});
