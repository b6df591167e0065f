//! `Snapshot`: a copy of a controller's runtime state (`omrctl_core::State`, plus the time
//! of the last step that Python's `t` is measured from), picklable and convertible to and
//! from a dict of numpy arrays. A snapshot keeps the dtype of the controller it came from,
//! so restoring it continues bit for bit.

use crate::convert::{integer, mat_from_py, mat_to_py, real, vec_from_py, vec_to_py};
use crate::scalar::{Dtype, PaperState, Scalar, Timed, NB};
use numpy::{PyArray1, PyArrayDescrMethods, PyUntypedArray, PyUntypedArrayMethods};
use omrctl_core::Estimates;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// The keys of `Snapshot.to_dict()`, in order.
pub const SNAPSHOT_KEYS: [&str; 9] = [
    "theta_a_hat",
    "theta_b_hat",
    "s_hat",
    "u_prev",
    "q_u_a_prev",
    "elapsed",
    "t_prev",
    "steps",
    "checksum",
];

/// A state of either dtype.
#[derive(Clone, Copy, Debug)]
#[allow(clippy::large_enum_variant)] // one per Python object: the padding is immaterial
pub enum AnyState {
    /// `f64`.
    F64(PaperState<f64>),
    /// `f32`.
    F32(PaperState<f32>),
}

/// A copy of a controller's runtime state: the estimates ϑ̂_a (6×3), ϑ̂_b (45×3), the SPM
/// state ŝ, the held voltage and its adaptive share, the funnel clock `elapsed`, the time
/// `t_prev` of the last step (float64, the reference for the next `t`), and the step count.
#[pyclass(frozen, module = "omrctl", name = "Snapshot")]
#[derive(Clone, Debug)]
pub struct PySnapshot {
    pub(crate) s: AnyState,
    pub(crate) t_prev: f64,
}

/// Every value of the state with its name, widened to f64, in [`SNAPSHOT_KEYS`] order
/// (matrices row by row). `steps` is left out.
fn values<T: Scalar>(s: &PaperState<T>) -> Vec<(String, f64)> {
    let mut out = Vec::with_capacity(6 * 3 + NB * 3 + 11);
    let e = &s.est;
    for i in 0..6 {
        for j in 0..3 {
            if let Some(x) = e.theta_a_hat.get((i, j)) {
                out.push((format!("theta_a_hat[{i}, {j}]"), x.widen()));
            }
        }
    }
    for i in 0..NB {
        for j in 0..3 {
            if let Some(x) = e.theta_b_hat.get((i, j)) {
                out.push((format!("theta_b_hat[{i}, {j}]"), x.widen()));
            }
        }
    }
    for (name, v) in [
        ("s_hat", e.s_hat),
        ("u_prev", s.u_prev),
        ("q_u_a_prev", s.q_u_a_prev),
    ] {
        for (i, x) in v.iter().enumerate() {
            out.push((format!("{name}[{i}]"), x.widen()));
        }
    }
    out.push(("elapsed".into(), s.elapsed.widen()));
    out
}

fn first_non_finite<T: Scalar>(s: &PaperState<T>) -> Option<String> {
    values(s)
        .into_iter()
        .find(|(_, v)| !v.is_finite())
        .map(|(n, _)| n)
}

fn scalar_to_py<'py, T: Scalar>(py: Python<'py>, x: T) -> PyResult<Bound<'py, PyAny>> {
    // Indexing a numpy array yields a numpy scalar of its dtype (np.float64 / np.float32).
    PyArray1::from_slice(py, &[x]).into_any().get_item(0)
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

fn to_dict<'py, T: Scalar>(
    py: Python<'py>,
    s: &PaperState<T>,
    t_prev: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("theta_a_hat", mat_to_py(py, &s.est.theta_a_hat))?;
    d.set_item("theta_b_hat", mat_to_py(py, &s.est.theta_b_hat))?;
    d.set_item("s_hat", vec_to_py(py, &s.est.s_hat))?;
    d.set_item("u_prev", vec_to_py(py, &s.u_prev))?;
    d.set_item("q_u_a_prev", vec_to_py(py, &s.q_u_a_prev))?;
    d.set_item("elapsed", scalar_to_py(py, s.elapsed)?)?;
    d.set_item("t_prev", t_prev)?;
    d.set_item("steps", s.steps)?;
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
            theta_a_hat: mat_from_py(&get("theta_a_hat")?, &what("theta_a_hat"))?,
            theta_b_hat: mat_from_py(&get("theta_b_hat")?, &what("theta_b_hat"))?,
            s_hat: vec_from_py(&get("s_hat")?, &what("s_hat"), false)?,
        },
        u_prev: vec_from_py(&get("u_prev")?, &what("u_prev"), false)?,
        q_u_a_prev: vec_from_py(&get("q_u_a_prev")?, &what("q_u_a_prev"), false)?,
        elapsed: T::narrow(real(&get("elapsed")?, &what("elapsed"))?),
        steps: integer(&get("steps")?, &what("steps"), u64::MAX)?,
    })
}

fn widen_state(s: &PaperState<f32>) -> PaperState<f64> {
    let g = f64::from;
    PaperState {
        est: Estimates {
            theta_a_hat: s.est.theta_a_hat.map(g),
            theta_b_hat: s.est.theta_b_hat.map(g),
            s_hat: s.est.s_hat.map(g),
        },
        u_prev: s.u_prev.map(g),
        q_u_a_prev: s.q_u_a_prev.map(g),
        elapsed: g(s.elapsed),
        steps: s.steps,
    }
}

fn narrow_state(s: &PaperState<f64>) -> PaperState<f32> {
    let f = |x: f64| x as f32;
    PaperState {
        est: Estimates {
            theta_a_hat: s.est.theta_a_hat.map(f),
            theta_b_hat: s.est.theta_b_hat.map(f),
            s_hat: s.est.s_hat.map(f),
        },
        u_prev: s.u_prev.map(f),
        q_u_a_prev: s.q_u_a_prev.map(f),
        elapsed: f(s.elapsed),
        steps: s.steps,
    }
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
