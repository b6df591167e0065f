//! The scalar bound shared by every module: `f32` and `f64` both satisfy it.

use nalgebra::RealField;

/// A real scalar the controller can run on (`f32` or `f64`).
///
/// All transcendental functions go through [`RealField`]; under `no_std` nalgebra's
/// `libm` feature provides them.
pub trait Real: RealField + Copy {}

impl<T: RealField + Copy> Real for T {}

/// Converts an `f64` literal into `T`.
#[inline(always)]
pub(crate) fn c<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}
