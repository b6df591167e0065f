//! `Snapshot`: a copy of a controller's runtime state (`omrctl_core::State`, plus the time
//! of the last step that Python's `t` is measured from), picklable and convertible to and
//! from a dict of numpy arrays. A snapshot keeps the dtype of the controller it came from,
//! so restoring it continues bit for bit.

use crate::convert::{integer, real};
use crate::scalar::{AnyState, Dtype, PaperState, Scalar, NB};
use crate::timed::{AnyController, Timed};
use numpy::{PyArrayDescrMethods, PyUntypedArray, PyUntypedArrayMethods};
use omrctl_core::Estimates;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// A copy of a controller's runtime state: the estimates ϑ̂_a (6×3), ϑ̂_b (45×3), the SPM
/// state ŝ, the held voltage and its adaptive share, the funnel clock `elapsed`, the time
/// `t_prev` of the last step (float64, the reference for the next `t`), and the step count.
#[pyclass(frozen, module = "omrctl", name = "Snapshot")]
#[derive(Clone, Debug)]
pub struct PySnapshot {
    pub(crate) s: AnyState,
    pub(crate) t_prev: f64,
}

fn first_non_finite<T: Scalar>(s: &PaperState<T>) -> Option<String> {
    values(s)
        .into_iter()
        .find(|(_, v)| !v.is_finite())
        .map(|(n, _)| n)
}

/// The snapshot's CRC-32: of the core state's checksum and of `t_prev`'s bits. A corrupted
/// state changes its own CRC, a difference within 4 bytes, and a flipped bit of `t_prev`
/// is a one-bit error; CRC-32 detects every burst of up to 32 bits, so both are refused.
fn checksum_of(state: u32, t_prev: f64) -> u32 {
    let mut crc = omrctl_core::crc::Crc32::new();
    crc.update(&state.to_le_bytes());
    crc.update(&t_prev.to_bits().to_le_bytes());
    crc.finish()
}

/// How each kind of state field (the `kind` column of `omrctl_core::for_each_state!`)
/// crosses the boundary: its values by name (widened to f64), its Python object, its
/// value read back, and its value in another scalar type.
mod kinds {
    use crate::scalar::Scalar;

    fn mat_values<T: Scalar, const R: usize, const C: usize>(
        name: &str,
        m: &nalgebra::SMatrix<T, R, C>,
        out: &mut Vec<(String, f64)>,
    ) {
        for i in 0..R {
            for j in 0..C {
                if let Some(x) = m.get((i, j)) {
                    out.push((format!("{name}[{i}, {j}]"), x.widen()));
                }
            }
        }
    }

    macro_rules! matrix_kind {
        ($kind:ident) => {
            pub mod $kind {
                use super::mat_values;
                use crate::convert::{mat_from_py, mat_to_py};
                use crate::scalar::Scalar;
                use omrctl_core::Real;
                use pyo3::prelude::*;
                pub fn values<T: Scalar, const R: usize>(
                    name: &str,
                    m: &nalgebra::SMatrix<T, R, 3>,
                    out: &mut Vec<(String, f64)>,
                ) {
                    mat_values(name, m, out);
                }
                pub fn to_py<'py, T: Scalar, const R: usize>(
                    py: Python<'py>,
                    m: &nalgebra::SMatrix<T, R, 3>,
                ) -> PyResult<Bound<'py, PyAny>> {
                    Ok(mat_to_py(py, m).into_any())
                }
                pub fn from_py<T: Scalar, const R: usize>(
                    obj: &Bound<'_, PyAny>,
                    what: &str,
                ) -> PyResult<nalgebra::SMatrix<T, R, 3>> {
                    mat_from_py(obj, what)
                }
                pub fn map<A: Real, B: Real, const R: usize>(
                    m: &nalgebra::SMatrix<A, R, 3>,
                    f: impl Fn(A) -> B,
                ) -> nalgebra::SMatrix<B, R, 3> {
                    m.map(f)
                }
            }
        };
    }
    matrix_kind!(mat6x3);
    matrix_kind!(mat_nb);

    pub mod vec3 {
        use crate::convert::{vec_from_py, vec_to_py};
        use crate::scalar::Scalar;
        use nalgebra::Vector3;
        use omrctl_core::Real;
        use pyo3::prelude::*;
        pub fn values<T: Scalar>(name: &str, v: &Vector3<T>, out: &mut Vec<(String, f64)>) {
            for (i, x) in v.iter().enumerate() {
                out.push((format!("{name}[{i}]"), x.widen()));
            }
        }
        pub fn to_py<'py, T: Scalar>(
            py: Python<'py>,
            v: &Vector3<T>,
        ) -> PyResult<Bound<'py, PyAny>> {
            Ok(vec_to_py(py, v).into_any())
        }
        pub fn from_py<T: Scalar>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vector3<T>> {
            vec_from_py(obj, what, false)
        }
        pub fn map<A: Real, B: Real>(v: &Vector3<A>, f: impl Fn(A) -> B) -> Vector3<B> {
            v.map(f)
        }
    }

    pub mod scalar {
        use crate::convert::real;
        use crate::scalar::Scalar;
        use numpy::PyArray1;
        use pyo3::prelude::*;
        pub fn values<T: Scalar>(name: &str, x: &T, out: &mut Vec<(String, f64)>) {
            out.push((name.into(), x.widen()));
        }
        pub fn to_py<'py, T: Scalar>(py: Python<'py>, x: &T) -> PyResult<Bound<'py, PyAny>> {
            // Indexing a numpy array yields a numpy scalar of its dtype (np.float64 / np.float32).
            PyArray1::from_slice(py, &[*x]).into_any().get_item(0)
        }
        pub fn from_py<T: Scalar>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
            Ok(T::narrow(real(obj, what)?))
        }
        pub fn map<A, B>(x: &A, f: impl Fn(A) -> B) -> B
        where
            A: Copy,
        {
            f(*x)
        }
    }

    pub mod count {
        use crate::convert::integer;
        use pyo3::prelude::*;
        pub fn to_py<'py>(py: Python<'py>, n: &u64) -> PyResult<Bound<'py, PyAny>> {
            Ok(n.into_pyobject(py)?.into_any())
        }
        pub fn from_py(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<u64> {
            integer(obj, what, u64::MAX)
        }
    }
}

/// The snapshot's keys and conversions, from the core's state table.
macro_rules! py_state {
    (est { $($e:ident : $ekind:ident = $edoc:literal),* $(,)? }
     held { $($h:ident : $hkind:ident = $hdoc:literal),* $(,)? }
     count { $($n:ident : $nkind:ident = $ndoc:literal),* $(,)? }) => {
        /// The keys of `Snapshot.to_dict()`, in order: the state's values, the time of the
        /// last step `t_prev`, the counter, and the checksum.
        pub const SNAPSHOT_KEYS: &[&str] = &[
            $(stringify!($e),)* $(stringify!($h),)* "t_prev", $(stringify!($n),)* "checksum"
        ];

        /// `(key, kind, doc)` of every key of `Snapshot.to_dict()`, in order.
        pub const SNAPSHOT_TABLE: &[(&str, &str, &str)] = &[
            $((stringify!($e), stringify!($ekind), $edoc),)*
            $((stringify!($h), stringify!($hkind), $hdoc),)*
            ("t_prev", "time", "The time t of the last step (float64), the reference from which the next step's interval is measured."),
            $((stringify!($n), stringify!($nkind), $ndoc),)*
            ("checksum", "crc", "CRC-32 of the state's values and t_prev; from_dict refuses a snapshot whose contents do not match it."),
        ];

        /// Every value of the state with its name, widened to f64, in [`SNAPSHOT_KEYS`]
        /// order (matrices row by row). The counter is left out.
        fn values<T: Scalar>(s: &PaperState<T>) -> Vec<(String, f64)> {
            let mut out = Vec::with_capacity(6 * 3 + NB * 3 + 10);
            $( kinds::$ekind::values(stringify!($e), &s.est.$e, &mut out); )*
            $( kinds::$hkind::values(stringify!($h), &s.$h, &mut out); )*
            out
        }

        fn to_dict<'py, T: Scalar>(
            py: Python<'py>,
            s: &PaperState<T>,
            t_prev: f64,
        ) -> PyResult<Bound<'py, PyDict>> {
            let d = PyDict::new(py);
            $( d.set_item(stringify!($e), kinds::$ekind::to_py(py, &s.est.$e)?)?; )*
            $( d.set_item(stringify!($h), kinds::$hkind::to_py(py, &s.$h)?)?; )*
            d.set_item("t_prev", t_prev)?;
            $( d.set_item(stringify!($n), kinds::$nkind::to_py(py, &s.$n)?)?; )*
            d.set_item("checksum", checksum_of(s.checksum(), t_prev))?;
            Ok(d)
        }

        fn from_dict<T: Scalar>(d: &Bound<'_, PyDict>) -> PyResult<PaperState<T>> {
            let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
                d.get_item(k)?
                    .ok_or_else(|| PyValueError::new_err(format!("snapshot is missing `{k}`")))
            };
            let what = |k: &str| format!("snapshot `{k}`");
            Ok(PaperState {
                est: Estimates {
                    $( $e: kinds::$ekind::from_py(&get(stringify!($e))?, &what(stringify!($e)))?, )*
                },
                $( $h: kinds::$hkind::from_py(&get(stringify!($h))?, &what(stringify!($h)))?, )*
                $( $n: kinds::$nkind::from_py(&get(stringify!($n))?, &what(stringify!($n)))?, )*
            })
        }

        /// `s` with every value mapped by `f` (a widening or a rounding).
        fn map_state<A: Scalar, B: Scalar>(s: &PaperState<A>, f: impl Fn(A) -> B + Copy) -> PaperState<B> {
            PaperState {
                est: Estimates { $( $e: kinds::$ekind::map(&s.est.$e, f), )* },
                $( $h: kinds::$hkind::map(&s.$h, f), )*
                $( $n: s.$n, )*
            }
        }
    };
}
omrctl_core::for_each_state!(py_state);

fn widen_state(s: &PaperState<f32>) -> PaperState<f64> {
    map_state(s, f64::from)
}

fn narrow_state(s: &PaperState<f64>) -> PaperState<f32> {
    map_state(s, |x: f64| x as f32)
}

impl PySnapshot {
    /// The state of `c`.
    pub fn of<T: Scalar>(c: &Timed<T>) -> Self {
        Self {
            s: T::wrap_state(c.ctrl.snapshot()),
            t_prev: c.t_prev,
        }
    }

    /// The dtype.
    pub fn dtype(&self) -> Dtype {
        match self.s {
            AnyState::F64(_) => Dtype::F64,
            AnyState::F32(_) => Dtype::F32,
        }
    }

    /// CRC-32 of the core state's checksum (`omrctl_core::State::checksum`) and `t_prev`,
    /// so a flipped bit in the clock reference is refused as one in the estimates is (a
    /// corrupted `t_prev` far in the future would reject every later step).
    pub fn checksum(&self) -> u32 {
        let state = match &self.s {
            AnyState::F64(s) => s.checksum(),
            AnyState::F32(s) => s.checksum(),
        };
        checksum_of(state, self.t_prev)
    }

    /// Accepted steps.
    pub fn steps(&self) -> u64 {
        match &self.s {
            AnyState::F64(s) => s.steps,
            AnyState::F32(s) => s.steps,
        }
    }

    fn non_finite(&self) -> Option<String> {
        match &self.s {
            AnyState::F64(s) => first_non_finite(s),
            AnyState::F32(s) => first_non_finite(s),
        }
    }

    /// Restores into `c`: rejects another dtype, a non-finite value, a `t_prev` beyond
    /// the clock's range ([`crate::scalar::clock_limit`]) and a state the core's
    /// `check_state` refuses against `c`'s parameters (a held voltage beyond `u_max`, an
    /// estimate outside its box, a negative funnel clock), naming the field and leaving
    /// `c` as it was.
    pub fn restore_into<T: Scalar>(&self, c: &mut Timed<T>) -> PyResult<()> {
        let Some(state) = T::unwrap_state(&self.s) else {
            return Err(PyValueError::new_err(format!(
                "snapshot is {} but the controller is {}; convert it with \
                 snapshot.astype({:?}) first",
                self.dtype().name(),
                T::DTYPE.name(),
                T::DTYPE.name()
            )));
        };
        if let Some(field) = self.non_finite() {
            return Err(PyValueError::new_err(format!(
                "snapshot `{field}` is not finite"
            )));
        }
        if !self.t_prev.is_finite() {
            return Err(PyValueError::new_err("snapshot `t_prev` is not finite"));
        }
        if self.t_prev.abs() > c.t_limit {
            return Err(PyValueError::new_err(format!(
                "snapshot `t_prev` = {:e} is beyond the clock's range |t| <= 2^52 * dt_max \
                 = {:e}, from which no later step could follow",
                self.t_prev, c.t_limit
            )));
        }
        c.ctrl.restore(*state).map_err(|e| {
            PyValueError::new_err(format!(
                "snapshot `{}`: {}",
                e.field.trim_start_matches("state."),
                e.reason
            ))
        })?;
        c.t_prev = self.t_prev;
        c.stall = None;
        Ok(())
    }

    fn bits(&self) -> Vec<u64> {
        let v = match &self.s {
            AnyState::F64(s) => values(s),
            AnyState::F32(s) => values(s),
        };
        v.into_iter()
            .map(|(_, x)| x.to_bits())
            .chain([self.t_prev.to_bits()])
            .collect()
    }
}

#[pymethods]
impl PySnapshot {
    /// The state as a dict: `theta_a_hat` (6, 3), `theta_b_hat` (45, 3), `s_hat`,
    /// `u_prev`, `q_u_a_prev` (3,) as new arrays of the snapshot's dtype, `elapsed` as a
    /// numpy scalar of that dtype, `t_prev` as a float and `steps` as an int.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match &self.s {
            AnyState::F64(s) => to_dict(py, s, self.t_prev),
            AnyState::F32(s) => to_dict(py, s, self.t_prev),
        }
    }

    /// The inverse of `to_dict`. `dtype` defaults to that of `d["theta_a_hat"]` when it
    /// is a float32 array, else float64. Raises `ValueError` for a missing or unknown key,
    /// a wrong shape, or a `checksum` that does not match the contents (a snapshot
    /// corrupted in storage; the key is optional); non-finite values are rejected later,
    /// by `Controller.restore`.
    #[staticmethod]
    #[pyo3(signature = (d, dtype = None))]
    fn from_dict(d: &Bound<'_, PyDict>, dtype: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        for k in d.keys() {
            let k: String = k.extract()?;
            if !SNAPSHOT_KEYS.contains(&k.as_str()) {
                return Err(PyValueError::new_err(format!(
                    "snapshot has an unknown key `{k}` (keys: {})",
                    SNAPSHOT_KEYS.join(", ")
                )));
            }
        }
        let dtype = match dtype {
            Some(d) => Dtype::from_py(d)?,
            None => {
                let f32_array = d
                    .get_item("theta_a_hat")?
                    .and_then(|a| {
                        a.cast::<PyUntypedArray>()
                            .ok()
                            .map(|a| a.dtype().is_equiv_to(&numpy::dtype::<f32>(d.py())))
                    })
                    .unwrap_or(false);
                if f32_array {
                    Dtype::F32
                } else {
                    Dtype::F64
                }
            }
        };
        let t_prev = real(
            &d.get_item("t_prev")?
                .ok_or_else(|| PyValueError::new_err("snapshot is missing `t_prev`"))?,
            "snapshot `t_prev`",
        )?;
        let snap = Self {
            s: match dtype {
                Dtype::F64 => AnyState::F64(from_dict(d)?),
                Dtype::F32 => AnyState::F32(from_dict(d)?),
            },
            t_prev,
        };
        if let Some(c) = d.get_item("checksum")? {
            let stored = integer(&c, "snapshot `checksum`", u64::from(u32::MAX))?;
            if stored != u64::from(snap.checksum()) {
                return Err(PyValueError::new_err(format!(
                    "snapshot `checksum` {stored:#010x} does not match its contents \
                     ({:#010x}): the snapshot is corrupted; it was not restored",
                    snap.checksum()
                )));
            }
        }
        Ok(snap)
    }

    /// `(key, kind, description)` of every key of `to_dict()`, in order: the state's
    /// values from the core's table (`for_each_state!`), then `t_prev`, `steps` and
    /// `checksum`.
    #[staticmethod]
    fn schema() -> Vec<(&'static str, &'static str, &'static str)> {
        SNAPSHOT_TABLE.to_vec()
    }

    /// This snapshot in `dtype`: exact from float32 to float64, rounded the other way.
    fn astype(&self, dtype: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = match (Dtype::from_py(dtype)?, &self.s) {
            (Dtype::F64, AnyState::F32(s)) => AnyState::F64(widen_state(s)),
            (Dtype::F32, AnyState::F64(s)) => AnyState::F32(narrow_state(s)),
            (_, s) => *s,
        };
        Ok(Self {
            s,
            t_prev: self.t_prev,
        })
    }

    /// "float64" or "float32".
    #[getter(dtype)]
    fn dtype_name(&self) -> &'static str {
        self.dtype().name()
    }

    /// Accepted steps since construction or reset.
    #[getter(steps)]
    fn steps_py(&self) -> u64 {
        self.steps()
    }

    /// CRC-32 of the state's values and `t_prev` (dtype-independent): `to_dict` stores it,
    /// `from_dict` checks it.
    #[getter(checksum)]
    fn checksum_py(&self) -> u32 {
        self.checksum()
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let ctor = py.get_type::<Self>().getattr("from_dict")?;
        let d = slf.get().to_dict(py)?;
        let dtype = slf.get().dtype().name().into_pyobject(py)?;
        PyTuple::new(
            py,
            [
                ctor,
                PyTuple::new(py, [d.into_any(), dtype.into_any()])?.into_any(),
            ],
        )
    }

    /// Bitwise equality (same dtype, same bits in every value, same step count).
    fn __eq__(&self, other: PyRef<'_, Self>) -> bool {
        self.dtype() == other.dtype()
            && self.steps() == other.steps()
            && self.bits() == other.bits()
    }

    #[classattr]
    const __hash__: Option<Py<PyAny>> = None;

    fn __repr__(&self) -> String {
        let elapsed = match &self.s {
            AnyState::F64(s) => s.elapsed,
            AnyState::F32(s) => f64::from(s.elapsed),
        };
        format!(
            "Snapshot(dtype='{}', steps={}, elapsed={elapsed:?}, t_prev={:?})",
            self.dtype().name(),
            self.steps(),
            self.t_prev
        )
    }
}

impl<T: Scalar> Timed<T> {
    /// The state and the clock.
    pub fn snapshot(&self) -> PySnapshot {
        PySnapshot::of(self)
    }

    /// Restores `snap` (see [`PySnapshot::restore_into`]).
    pub fn restore(&mut self, snap: &PySnapshot) -> PyResult<()> {
        snap.restore_into(self)
    }
}

impl AnyController {
    /// A copy of the state.
    pub fn snapshot(&self) -> PySnapshot {
        match self {
            AnyController::F64(c) => c.snapshot(),
            AnyController::F32(c) => c.snapshot(),
        }
    }

    /// Restores `snap` (see [`PySnapshot::restore_into`]).
    pub fn restore(&mut self, snap: &PySnapshot) -> PyResult<()> {
        match self {
            AnyController::F64(c) => c.restore(snap),
            AnyController::F32(c) => c.restore(snap),
        }
    }
}
