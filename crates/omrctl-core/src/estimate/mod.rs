//! State estimation from the robot's own sensors: three wrapping wheel-encoder counters,
//! a z rate gyro, optionally the applied voltages (a model-based predictor from
//! [`RobotModel`], eqs (9)–(12)) and optionally a delayed absolute pose fix.
//!
//! [`Estimator`] turns them into ξ̂ and ξ̂̇ in the form [`crate::Input`] takes, with a
//! per-wheel slip score and flag, the gyro-bias estimate and whether a pose fix was
//! accepted. Like the controller, validated [`EstimatorParams`] are kept apart from a
//! `Copy` [`EstimatorState`] that snapshots and restores bitwise, with a checksum.
//! The method and its equations (E1)–(E10) are in `docs/estimator.md`.

mod filter;
pub mod params;

pub use params::EstimatorParams;

use crate::error::ParamError;
use crate::model::RobotModel;
use crate::scalar::{c, mul3, sqrt, tr_mul3, Real};
use core::fmt;
use filter::{
    diag4, dot4, pack, ph, predict_cov, rotate, rotate_sc, row3, scalar_update, sin_cos_of, unpack,
    wrap_pi, Mat4,
};
use nalgebra::{Matrix3, Vector3};

/// The samples of past poses kept for delayed fusion by [`DefaultEstimator`]: 64, which
/// covers fixes up to 64 ms old at 1 kHz (320 ms at 200 Hz).
pub const DEFAULT_HORIZON: usize = 64;

/// An absolute pose measurement and how long ago it was taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseFix<T> {
    /// The measured pose `(x, y, θ)` (m, m, rad); θ on any branch.
    pub xi: Vector3<T>,
    /// Its age (s) at this update, `≥ 0`: the latency of the localisation.
    pub age: T,
}

/// One sample of the robot's sensors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorInput<T> {
    /// Interval since the previous accepted update (s); ignored on the first update.
    pub dt: T,
    /// The three free-running encoder counters (wrap modulo 2³²; an `i32` counter cast to
    /// `u32` wraps the same way).
    pub counts: [u32; 3],
    /// The z rate gyro (rad/s), bias included.
    pub gyro_z: T,
    /// The wheel voltages applied over the last interval (V), for the model predictor.
    pub u: Option<Vector3<T>>,
    /// An absolute pose fix, if one arrived.
    pub pose_fix: Option<PoseFix<T>>,
}

/// What one update estimated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorOutput<T> {
    /// ξ̂ = (x, y, θ) (m, m, rad), θ unwrapped: the controller's `xi` (the filter's pose
    /// with the fixes' corrections passed through the lag of (E11)).
    pub xi: Vector3<T>,
    /// ξ̂̇ (m/s, m/s, rad/s) in the world frame: the controller's `xi_dot`.
    pub xi_dot: Vector3<T>,
    /// ν̂ = Rᵀ(θ̂) ξ̂̇, the body-frame velocity the filter estimates.
    pub nu: Vector3<T>,
    /// The wheel rates the encoders measured over the interval (rad/s).
    pub wheel_speeds: Vector3<T>,
    /// Per-wheel slip score: the low-passed normalised innovation's magnitude (E7).
    pub slip: Vector3<T>,
    /// Per-wheel slip flag: the score above `slip_threshold`.
    pub slipping: [bool; 3],
    /// The gyro-bias estimate b̂ (rad/s).
    pub gyro_bias: T,
    /// Standard deviation of ξ̂ (m, m, rad) the filter carries.
    pub xi_sigma: Vector3<T>,
    /// `true` when a pose fix was given and fused.
    pub fix_accepted: bool,
    /// `true` when a pose fix was given and refused (outlier gate or older than the horizon).
    pub fix_rejected: bool,
    /// `true` when the fix reset the pose after `fix_reset_after` refusals in a row.
    pub fix_reset: bool,
    /// The squared Mahalanobis distance of the fix (0 without one, or when too old).
    pub fix_distance: T,
    /// Interval of this update (0 on the first).
    pub dt: T,
}

/// The table of every [`EstimatorOutput`] field (`name: kind = "doc"`, kinds `vec3`,
/// `scalar`, `flag`, `flag3`): the bindings are generated from it.
#[macro_export]
macro_rules! for_each_estimator_output {
    ($cb:ident) => {
        $cb! {
            xi: vec3 = "ξ̂ = (x, y, θ) (m, m, rad), θ unwrapped: the controller's xi.",
            xi_dot: vec3 = "ξ̂̇ (m/s, m/s, rad/s), world frame: the controller's xi_dot.",
            nu: vec3 = "ν̂ = Rᵀ(θ̂) ξ̂̇, the body-frame velocity (E2).",
            wheel_speeds: vec3 = "Wheel rates the encoders measured over the interval (rad/s).",
            slip: vec3 = "Per-wheel slip score, the low-passed normalised innovation (E7).",
            slipping: flag3 = "Per-wheel slip flag: score above slip_threshold (E7).",
            gyro_bias: scalar = "The gyro-bias estimate (rad/s).",
            xi_sigma: vec3 = "Standard deviation of ξ̂ (m, m, rad).",
            fix_accepted: flag = "True when a pose fix was given and fused (E9).",
            fix_rejected: flag = "True when a pose fix was given and refused (gate or older than the horizon).",
            fix_reset: flag = "True when the fix reset the pose after fix_reset_after refusals in a row (E9').",
            fix_distance: scalar = "Squared Mahalanobis distance of the fix (0 without one).",
            dt: scalar = "Interval of this update (0 on the first).",
        }
    };
}

macro_rules! output_is_complete {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        #[allow(dead_code)]
        fn _every_output_is_in_the_table<T>(o: EstimatorOutput<T>) {
            let EstimatorOutput { $($field: _),* } = o;
        }
    };
}
for_each_estimator_output!(output_is_complete);

/// A rejected [`Estimator::update`]: the state is exactly what it was.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EstimateError {
    /// An input is NaN or infinite (`field` names it, e.g. `"gyro_z"`, `"u[1]"`).
    NonFinite {
        /// The input field.
        field: &'static str,
    },
    /// An input is finite but outside its range.
    OutOfRange {
        /// The input field.
        field: &'static str,
        /// What its range is.
        reason: &'static str,
    },
    /// `dt` is zero or negative (time must increase).
    IntervalNotPositive,
    /// `dt` exceeds `dt_max`.
    IntervalTooLong,
    /// A computed quantity overflowed (`field` names it); nothing was committed.
    Overflow {
        /// The first non-finite result.
        field: &'static str,
    },
}

impl fmt::Display for EstimateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { field } => {
                write!(f, "input `{field}` is not finite; state unchanged")
            }
            Self::OutOfRange { field, reason } => {
                write!(f, "input `{field}` {reason}; state unchanged")
            }
            Self::IntervalNotPositive => write!(
                f,
                "input `dt` must be > 0 (time must increase); state unchanged"
            ),
            Self::IntervalTooLong => write!(f, "input `dt` exceeds `dt_max`; state unchanged"),
            Self::Overflow { field } => write!(
                f,
                "inputs are finite but too large: computed `{field}` overflowed; state unchanged"
            ),
        }
    }
}

impl core::error::Error for EstimateError {}

/// One past sample kept for delayed fusion: `[dt, x, y, θ, P (6 numbers, see E8)]`,
/// `dt` being the interval that ended at it.
pub type HistoryEntry<T> = [T; 10];

/// The estimator's runtime state: a plain `Copy` value (read, stored, restored bitwise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorState<T, const N: usize> {
    /// The filter state `x = (ν_x, ν_y, ω, b)`: body velocity and gyro bias (E1).
    pub x: [T; 4],
    /// Its covariance `P` (4×4, row-major).
    pub p: Mat4<T>,
    /// The pose ξ̂ (m, m, rad).
    pub pose: Vector3<T>,
    /// Its covariance (3×3).
    pub p_pose: Matrix3<T>,
    /// The signed low-passed normalised wheel innovations (E7).
    pub score: Vector3<T>,
    /// The slip flags of the last update.
    pub slipping: [bool; 3],
    /// The encoder counters of the last accepted update.
    pub counts_prev: [u32; 3],
    /// Accepted updates since construction or reset.
    pub steps: u64,
    /// Past samples for delayed fusion, a ring; `head` is the newest.
    pub history: [HistoryEntry<T>; N],
    /// Index of the newest history entry.
    pub head: u32,
    /// Valid history entries (≤ N).
    pub len: u32,
    /// Pose fixes refused by the gate in a row (E9').
    pub rejections: u32,
    /// The tick counter of the last accepted [`Estimator::update_at_ticks`].
    pub ticks_prev: u32,
    /// The part of the fixes' corrections not yet passed to the output pose (E11): the
    /// output is `pose + offset`.
    pub offset: Vector3<T>,
}

impl<T: Real, const N: usize> EstimatorState<T, N> {
    fn initial(p: &EstimatorParams<T>) -> Self {
        let s = p.velocity_sigma_0;
        let sp = p.pose_sigma_0;
        Self {
            x: [T::zero(); 4],
            p: diag4([s[0], s[1], s[2], p.gyro_bias_sigma_0]),
            pose: p.pose_0,
            p_pose: Matrix3::from_diagonal(&sp.component_mul(&sp)),
            score: Vector3::zeros(),
            slipping: [false; 3],
            counts_prev: [0; 3],
            steps: 0,
            history: [[T::zero(); 10]; N],
            head: 0,
            len: 0,
            rejections: 0,
            ticks_prev: 0,
            offset: Vector3::zeros(),
        }
    }

    /// CRC-32 of every value (the little-endian bits of its exact `f64` value: x, P
    /// row-major, pose, its covariance column-major, score, the history in storage order),
    /// then the flags, counters, `steps`, `head` and `len`. The same state gives the same
    /// checksum in f32 and f64 and on every target.
    pub fn checksum(&self) -> u32 {
        let mut crc = crate::crc::Crc32::new();
        let mut add = |s: &[T]| {
            for x in s {
                let v: f64 = x.to_subset().unwrap_or(f64::NAN);
                crc.update(&v.to_bits().to_le_bytes());
            }
        };
        add(&self.x);
        for row in &self.p {
            add(row);
        }
        add(self.pose.as_slice());
        add(self.p_pose.as_slice());
        add(self.score.as_slice());
        add(self.offset.as_slice());
        for e in &self.history {
            add(e);
        }
        for f in self.slipping {
            crc.update(&[f as u8]);
        }
        for k in self.counts_prev {
            crc.update(&k.to_le_bytes());
        }
        crc.update(&self.steps.to_le_bytes());
        crc.update(&self.head.to_le_bytes());
        crc.update(&self.len.to_le_bytes());
        crc.update(&self.rejections.to_le_bytes());
        crc.update(&self.ticks_prev.to_le_bytes());
        crc.finish()
    }

    fn check(&self) -> Result<(), ParamError> {
        let fin = |s: &[T]| s.iter().all(|v| v.is_finite());
        if !(fin(&self.x)
            && self.p.iter().all(|r| fin(r))
            && fin(self.pose.as_slice())
            && fin(self.p_pose.as_slice())
            && fin(self.score.as_slice())
            && fin(self.offset.as_slice())
            && self.history.iter().all(|e| fin(e)))
        {
            return Err(ParamError::new("state", "must be finite"));
        }
        if (0..4).any(|i| self.p[i][i] < T::zero())
            || (0..3).any(|i| self.p_pose[(i, i)] < T::zero())
        {
            return Err(ParamError::new("state.p", "variances must be >= 0"));
        }
        if self.head as usize >= N.max(1) || self.len as usize > N {
            return Err(ParamError::new("state.head", "must index the history"));
        }
        if self.history.iter().any(|e| e[0] < T::zero()) {
            return Err(ParamError::new("state.history", "intervals must be >= 0"));
        }
        Ok(())
    }
}

/// Constants derived once from the parameters and the model.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Derived<T> {
    /// `G = M⁻¹ r⁻¹ H₀ᵀ I_a`, the body-frame input gain of (E2).
    g: Matrix3<T>,
    /// `D = M⁻¹ r⁻² H₀ᵀ I_b H₀`, the body-frame damping of (E2).
    d: Matrix3<T>,
    /// The wheel measurement rows `h_i = r⁻¹ (H₀)_i` of (E6) (the bias enters with 0).
    h: Matrix3<T>,
    /// One count in radians, `2π / N`.
    quantum: T,
}

impl<T: Real> Derived<T> {
    fn of(p: &EstimatorParams<T>, m: &RobotModel<T>) -> Self {
        let h0 = crate::kinematics::h_matrix(T::zero(), m.l);
        let minv = Matrix3::from_diagonal(&m.inv_mass());
        let g = minv * h0.transpose() * Matrix3::from_diagonal(&m.a) / m.r;
        let d = minv * h0.transpose() * Matrix3::from_diagonal(&m.b) * h0 / (m.r * m.r);
        Self {
            g,
            d,
            h: h0 / m.r,
            quantum: T::two_pi() / p.counts_per_rev,
        }
    }
}

/// The estimator with a history of `N` samples for delayed pose fixes.
#[derive(Clone, Debug)]
pub struct Estimator<T, const N: usize> {
    params: EstimatorParams<T>,
    model: RobotModel<T>,
    derived: Derived<T>,
    state: EstimatorState<T, N>,
}

/// The estimator with [`DEFAULT_HORIZON`] samples of history.
pub type DefaultEstimator<T> = Estimator<T, DEFAULT_HORIZON>;

const COUNTS: [&str; 3] = ["counts[0]", "counts[1]", "counts[2]"];
const U: [&str; 3] = ["u[0]", "u[1]", "u[2]"];
const FIX: [&str; 3] = ["pose_fix.xi[0]", "pose_fix.xi[1]", "pose_fix.xi[2]"];

/// The largest pose-fix coordinate accepted (m or rad): beyond, a finite fix could
/// overflow f32 arithmetic; far outside any workspace.
const FIX_LIMIT: f64 = 1e6;

/// The part of [`EstimatorState`] one update recomputes: what [`Estimator::update`]
/// works on before it commits (the history, 10 N numbers, is only appended to).
struct Filter<T> {
    x: [T; 4],
    p: Mat4<T>,
    pose: Vector3<T>,
    p_pose: Matrix3<T>,
    score: Vector3<T>,
    slipping: [bool; 3],
    offset: Vector3<T>,
}

/// `true` when every value (of type `$t`) is finite: `0 + Σ 0 · v` is `±0` then, NaN
/// otherwise (written out: a loop over an array would be one on the Cortex-M4F).
macro_rules! all_finite {
    ($t:ty, $($v:expr),+ $(,)?) => {
        (<$t>::zero() $(+ $v * <$t>::zero())+) == <$t>::zero()
    };
}

/// What fusing a fix did.
struct FixResult<T> {
    accepted: bool,
    rejected: bool,
    reset: bool,
    distance: T,
}

impl<T: Real, const N: usize> Estimator<T, N> {
    /// An estimator with validated parameters and model, in its initial state.
    pub fn new(params: EstimatorParams<T>, model: RobotModel<T>) -> Result<Self, ParamError> {
        params.validate()?;
        model.validate()?;
        if N == 0 || N > u32::MAX as usize {
            return Err(ParamError::new(
                "N",
                "the history must hold 1 to 2^32 - 1 samples",
            ));
        }
        Ok(Self {
            derived: Derived::of(&params, &model),
            state: EstimatorState::initial(&params),
            params,
            model,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &EstimatorParams<T> {
        &self.params
    }

    /// The robot model of the predictor.
    pub fn model(&self) -> &RobotModel<T> {
        &self.model
    }

    /// The current state.
    pub fn state(&self) -> &EstimatorState<T, N> {
        &self.state
    }

    /// A copy of the current state.
    pub fn snapshot(&self) -> EstimatorState<T, N> {
        self.state
    }

    /// Replaces the state by `state`; rejects a non-finite one, negative variances or a
    /// history index out of range, leaving the current state in place.
    pub fn restore(&mut self, state: EstimatorState<T, N>) -> Result<(), ParamError> {
        state.check()?;
        self.state = state;
        Ok(())
    }

    /// Back to the initial state.
    pub fn reset(&mut self) {
        self.state = EstimatorState::initial(&self.params);
    }

    fn check_input(&self, inp: &EstimatorInput<T>, first: bool) -> Result<(), EstimateError> {
        if !inp.gyro_z.is_finite() {
            return Err(EstimateError::NonFinite { field: "gyro_z" });
        }
        if let Some(u) = inp.u {
            for (i, f) in U.iter().enumerate() {
                if !u[i].is_finite() {
                    return Err(EstimateError::NonFinite { field: f });
                }
            }
        }
        if let Some(fix) = inp.pose_fix {
            for (i, f) in FIX.iter().enumerate() {
                if !fix.xi[i].is_finite() {
                    return Err(EstimateError::NonFinite { field: f });
                }
                if fix.xi[i].abs() > c(FIX_LIMIT) {
                    return Err(EstimateError::OutOfRange {
                        field: f,
                        reason: "must be at most 1e6 in magnitude",
                    });
                }
            }
            if !fix.age.is_finite() {
                return Err(EstimateError::NonFinite {
                    field: "pose_fix.age",
                });
            }
            if fix.age < T::zero() {
                return Err(EstimateError::OutOfRange {
                    field: "pose_fix.age",
                    reason: "must be >= 0",
                });
            }
        }
        if first {
            return Ok(());
        }
        if !inp.dt.is_finite() {
            return Err(EstimateError::NonFinite { field: "dt" });
        }
        if inp.dt <= T::zero() {
            return Err(EstimateError::IntervalNotPositive);
        }
        if inp.dt > self.params.dt_max {
            return Err(EstimateError::IntervalTooLong);
        }
        Ok(())
    }

    /// One update timed by a free-running `u32` tick counter (a hardware timer) of
    /// `period` seconds per tick: `dt = (ticks − ticks_prev mod 2³²) · period` since the
    /// last *accepted* update (so the encoder increments and the interval always cover
    /// the same span); `input.dt` is ignored. A counter that did not move, or moved back
    /// (more than 2³¹ ticks), is [`EstimateError::IntervalNotPositive`].
    pub fn update_at_ticks(
        &mut self,
        ticks: u32,
        period: T,
        input: &EstimatorInput<T>,
    ) -> Result<EstimatorOutput<T>, EstimateError> {
        let d = ticks.wrapping_sub(self.state.ticks_prev);
        let dt = if self.state.steps == 0 {
            T::zero()
        } else if d == 0 || d > u32::MAX / 2 {
            return Err(EstimateError::IntervalNotPositive);
        } else {
            c::<T>(f64::from(d)) * period
        };
        let out = self.update(&EstimatorInput { dt, ..*input })?;
        self.state.ticks_prev = ticks;
        Ok(out)
    }

    /// One update. On error nothing changes: the state is exactly what it was.
    pub fn update(&mut self, inp: &EstimatorInput<T>) -> Result<EstimatorOutput<T>, EstimateError> {
        let first = self.state.steps == 0;
        self.check_input(inp, first)?;
        let dt = if first { T::zero() } else { inp.dt };
        // Encoder increments, wrap-safe (E6).
        let mut z = [T::zero(); 3];
        if !first {
            for (i, f) in COUNTS.iter().enumerate() {
                let (Some(&now), Some(&before), Some(zi)) = (
                    inp.counts.get(i),
                    self.state.counts_prev.get(i),
                    z.get_mut(i),
                ) else {
                    continue;
                };
                let d = now.wrapping_sub(before) as i32;
                let rate = c::<T>(f64::from(d)) * self.derived.quantum / dt;
                if rate.abs() > self.params.omega_max || !rate.is_finite() {
                    return Err(EstimateError::OutOfRange {
                        field: f,
                        reason: "implies a wheel faster than omega_max since the previous update",
                    });
                }
                *zi = rate;
            }
        }
        // The filter's part of the state, computed aside from the state (the history is
        // not copied): committed only once every value is finite, so a refused update
        // changes nothing.
        let s = if first {
            let st = &self.state;
            Filter {
                x: st.x,
                p: st.p,
                pose: st.pose,
                p_pose: st.p_pose,
                score: st.score,
                slipping: st.slipping,
                offset: st.offset,
            }
        } else {
            self.propagate(inp, &z, dt)
        };
        // P is symmetric as propagated (written so), so its upper triangle stands for it
        // (and a committed state is finite).
        let (x, p) = (&s.x, &s.p);
        if !all_finite!(
            T, x[0], x[1], x[2], x[3], p[0][0], p[0][1], p[0][2], p[0][3], p[1][1], p[1][2],
            p[1][3], p[2][2], p[2][3], p[3][3]
        ) {
            return Err(EstimateError::Overflow { field: "nu" });
        }
        let (o, q, sc, f) = (&s.pose, &s.p_pose, &s.score, &s.offset);
        if !all_finite!(
            T,
            o[0],
            o[1],
            o[2],
            q[(0, 0)],
            q[(1, 0)],
            q[(2, 0)],
            q[(0, 1)],
            q[(1, 1)],
            q[(2, 1)],
            q[(0, 2)],
            q[(1, 2)],
            q[(2, 2)],
            sc[0],
            sc[1],
            sc[2],
            f[0],
            f[1],
            f[2]
        ) {
            return Err(EstimateError::Overflow { field: "xi" });
        }
        // Commit: the small state, then this sample into the history.
        let st = &mut self.state;
        let head = if st.len == 0 {
            0
        } else {
            (st.head as usize + 1) % N
        };
        if let Some(slot) = st.history.get_mut(head) {
            let c = pack(&s.p_pose);
            *slot = [
                dt, s.pose[0], s.pose[1], s.pose[2], c[0], c[1], c[2], c[3], c[4], c[5],
            ];
        }
        st.x = s.x;
        st.p = s.p;
        st.pose = s.pose;
        st.p_pose = s.p_pose;
        st.score = s.score;
        st.offset = s.offset;
        st.slipping = s.slipping;
        st.counts_prev = inp.counts;
        st.steps = st.steps.wrapping_add(1).max(1);
        st.head = head as u32;
        st.len = (st.len + 1).min(N as u32);
        let fix = match inp.pose_fix {
            Some(f) => self.fuse_fix(&f),
            None => FixResult {
                accepted: false,
                rejected: false,
                reset: false,
                distance: T::zero(),
            },
        };
        Ok(self.output(&z, dt, &fix))
    }

    /// (E2)–(E8) from the committed state: predict, the gyro and wheel updates, the slip
    /// scores, the pose; the variances floored at zero.
    fn propagate(&self, inp: &EstimatorInput<T>, z: &[T; 3], dt: T) -> Filter<T> {
        let p = &self.params;
        let dv = &self.derived;
        let st = &self.state;
        let (zero, one) = (T::zero(), T::one());
        let [nx, ny, w, bias] = st.x;
        // (E2)/(E3): the body-frame acceleration and its Jacobian A (as the matrix sums
        // `acc + (G u − D ν)`, `A − D`, `I + A dt` compute them, element by element).
        let mut acc = [w * ny, -w * nx, zero];
        let mut a = [[zero, w, ny], [-w, zero, -nx], [zero, zero, zero]];
        let model_u = if p.model_predictor { inp.u } else { None };
        let (sa, sal) = if let Some(u) = model_u {
            let [g0, g1, g2] = [row3(&dv.g, 0), row3(&dv.g, 1), row3(&dv.g, 2)];
            let [d0, d1, d2] = [row3(&dv.d, 0), row3(&dv.d, 1), row3(&dv.d, 2)];
            let (u0, u1, u2) = (u[0], u[1], u[2]);
            let mv = |m: &[T; 3], v0: T, v1: T, v2: T| m[0] * v0 + m[1] * v1 + m[2] * v2;
            let sub = |r: [T; 3], d: &[T; 3]| [r[0] - d[0], r[1] - d[1], r[2] - d[2]];
            acc = [
                acc[0] + (mv(&g0, u0, u1, u2) - mv(&d0, nx, ny, w)),
                acc[1] + (mv(&g1, u0, u1, u2) - mv(&d1, nx, ny, w)),
                acc[2] + (mv(&g2, u0, u1, u2) - mv(&d2, nx, ny, w)),
            ];
            a = [sub(a[0], &d0), sub(a[1], &d1), sub(a[2], &d2)];
            (p.accel_noise, p.yaw_accel_noise)
        } else {
            (p.free_accel_noise, p.free_yaw_accel_noise)
        };
        let f3 = [
            [one + a[0][0] * dt, zero + a[0][1] * dt, zero + a[0][2] * dt],
            [zero + a[1][0] * dt, one + a[1][1] * dt, zero + a[1][2] * dt],
            [zero + a[2][0] * dt, zero + a[2][1] * dt, one + a[2][2] * dt],
        ];
        let q = [
            sa * sa * dt,
            sa * sa * dt,
            sal * sal * dt,
            p.gyro_bias_walk * p.gyro_bias_walk * dt,
        ];
        let mut x = [nx + acc[0] * dt, ny + acc[1] * dt, w + acc[2] * dt, bias];
        let mut pm = predict_cov(&st.p, &f3, &q);
        // (E5): the gyro, ω + b.
        if p.use_gyro {
            let hg = [zero, zero, one, one];
            let y = inp.gyro_z - dot4(&hg, &x);
            let r_g = p.gyro_noise * p.gyro_noise;
            // (One update for both rows, each row's P hᵀ with its constants folded: the
            // update's code once in the flash.)
            let ((v, hph), r) = if p.slip_detector && st.slipping.iter().any(|f| *f) {
                // While a wheel slips, the wheels cannot tell the bias: the gyro, its
                // bias taken as known, measures ω alone (E5').
                let ho = [zero, zero, one, zero];
                (ph(&pm, &ho), r_g + pm[3][3])
            } else {
                (ph(&pm, &hg), r_g)
            };
            scalar_update(&mut x, &mut pm, &v, hph, y, r);
        }
        // (E6)–(E7): the wheels, scored against the same prior, then fused one by one.
        let qr = dv.quantum / dt;
        let r_w = qr * qr / c(6.0) + p.wheel_rate_noise * p.wheel_rate_noise;
        let k = dt / (p.slip_tau + dt);
        let hrow = |i: usize| {
            let h = row3(&dv.h, i);
            [h[0], h[1], h[2], zero]
        };
        let mut score: [T; 3] = st.score.into();
        let mut slipping = st.slipping;
        // Each wheel's P hᵀ, h P hᵀ and innovation against the prior: the first wheel
        // fused uses them as they are (nothing changed in between).
        let against_prior = |i: usize| {
            let h = hrow(i);
            let (v, hph) = ph(&pm, &h);
            (v, hph, z.get(i).copied().unwrap_or(zero) - dot4(&h, &x))
        };
        let prior: [_; 3] = core::array::from_fn(against_prior);
        let mut use_wheel = [true; 3];
        for (i, &(_, hph, y)) in prior.iter().enumerate() {
            let nis = y / sqrt(hph + r_w);
            let prev = score[i];
            score[i] = prev + k * (nis - prev);
            slipping[i] = score[i].abs() > p.slip_threshold;
            if p.slip_detector {
                use_wheel[i] = !(slipping[i] || nis.abs() > p.wheel_gate);
            }
        }
        let mut fresh = true;
        for (i, &(v, hph, y)) in prior.iter().enumerate() {
            if use_wheel[i] {
                let (v, hph, y) = if fresh {
                    (v, hph, y)
                } else {
                    let h = hrow(i);
                    let (v, hph) = ph(&pm, &h);
                    (v, hph, z[i] - dot4(&h, &x))
                };
                scalar_update(&mut x, &mut pm, &v, hph, y, r_w);
                fresh = false;
            }
        }
        // (E8): the pose, by the midpoint rule.
        let half = c::<T>(0.5);
        let w = x[2];
        let th_mid = st.pose[2] + half * dt * w;
        let (vx, vy) = rotate(th_mid, x[0], x[1]);
        let pose = Vector3::new(
            st.pose[0] + dt * vx,
            st.pose[1] + dt * vy,
            st.pose[2] + dt * w,
        );
        let pw = p.pose_walk;
        let vxy = half * (pm[0][0] + pm[1][1]) * dt * dt;
        let qp = [
            pw[0] * pw[0] * dt + vxy,
            pw[1] * pw[1] * dt + vxy,
            pw[2] * pw[2] * dt + pm[2][2] * dt * dt,
        ];
        let mut p_pose = propagate_pose_cov(&st.p_pose, -dt * vy, dt * vx, &qp);
        // (E11): the output's lag behind the fixes' corrections decays.
        let keep = p.output_tau / (p.output_tau + dt);
        let offset = st.offset * keep;
        // Sequential scalar updates can round a variance below zero; a variance is never
        // negative, and a state with one would not restore.
        for (i, r) in pm.iter_mut().enumerate() {
            if let Some(v) = r.get_mut(i) {
                floor_at_zero(v);
            }
        }
        for i in 0..3 {
            if let Some(v) = p_pose.get_mut((i, i)) {
                floor_at_zero(v);
            }
        }
        Filter {
            x,
            p: pm,
            pose,
            p_pose,
            score: score.into(),
            slipping,
            offset,
        }
    }

    /// (E9)–(E10): fuse `fix` at the stored sample nearest its time, then carry the
    /// correction to every later sample and to now.
    fn fuse_fix(&mut self, fix: &PoseFix<T>) -> FixResult<T> {
        let rejected = FixResult {
            accepted: false,
            rejected: true,
            reset: false,
            distance: T::zero(),
        };
        let st = &self.state;
        let age = if self.params.latency_compensation {
            fix.age
        } else {
            T::zero()
        };
        // Walk back from the newest entry: entry k (k back) is Σ_{j<k} dt_j old.
        let len = st.len as usize;
        let head = st.head as usize;
        let idx = move |k: usize| (head + N - k) % N;
        let mut k = 0usize;
        let mut age_k = T::zero();
        while k + 1 < len {
            let Some(e) = st.history.get(idx(k)) else {
                return rejected;
            };
            let older = age_k + e[0];
            if (older - age).abs() < (age_k - age).abs() {
                k += 1;
                age_k = older;
            } else {
                break;
            }
        }
        if (age_k - age).abs() > self.params.dt_max {
            return rejected;
        }
        let Some(then) = st.history.get(idx(k)).copied() else {
            return rejected;
        };
        let pose_then = Vector3::new(then[1], then[2], then[3]);
        let p_then = unpack(&[then[4], then[5], then[6], then[7], then[8], then[9]]);
        let y = Vector3::new(
            fix.xi[0] - pose_then[0],
            fix.xi[1] - pose_then[1],
            wrap_pi(fix.xi[2] - pose_then[2]),
        );
        let sf = self.params.fix_noise;
        // P_k + diag(σ_fix²), as the matrix sum computes it (`+ 0` off the diagonal).
        let s_mat = {
            let z = T::zero();
            let e = |i: usize, j: usize| p_then.get((i, j)).copied().unwrap_or(z);
            let r = |i: usize| sf.get(i).map_or(z, |v| *v * *v);
            Matrix3::new(
                e(0, 0) + r(0),
                e(0, 1) + z,
                e(0, 2) + z,
                e(1, 0) + z,
                e(1, 1) + r(1),
                e(1, 2) + z,
                e(2, 0) + z,
                e(2, 1) + z,
                e(2, 2) + r(2),
            )
        };
        let Some(s_inv) = s_mat.try_inverse() else {
            return rejected;
        };
        let d2 = quad3(&y, &s_inv);
        if !d2.is_finite() {
            return rejected;
        }
        let n_reset = self.params.fix_reset_after;
        let reset = d2 > self.params.fix_gate
            && n_reset > T::zero()
            && c::<T>(f64::from(st.rejections) + 1.0) > n_reset;
        if d2 > self.params.fix_gate && !reset {
            self.state.rejections = self.state.rejections.saturating_add(1);
            return FixResult {
                accepted: false,
                rejected: true,
                reset: false,
                distance: d2,
            };
        }
        // (E9), or with `reset` (E9') the gain I: the pose becomes the fix and its
        // covariance the fix's.
        let (gain, dp) = if reset {
            let r = Matrix3::from_diagonal(&sf.component_mul(&sf));
            (Matrix3::identity(), p_then - r)
        } else {
            let g = mul33(&p_then, &s_inv);
            (g, mul33(&g, &p_then))
        };
        let delta = mul3(&gain, &y);
        let dp = symmetrised(&dp);
        // (dp is symmetric bit for bit: its upper triangle stands for it.)
        if !all_finite!(
            T,
            delta[0],
            delta[1],
            delta[2],
            dp[(0, 0)],
            dp[(0, 1)],
            dp[(0, 2)],
            dp[(1, 1)],
            dp[(1, 2)],
            dp[(2, 2)]
        ) {
            return rejected;
        }
        let (px, py) = (pose_then[0], pose_then[1]);
        // One turn for every sample: its sine and cosine once.
        let turn = sin_cos_of(delta[2]);
        let move_pose = |x: T, y: T, th: T| {
            let (rx, ry) = rotate_sc(turn, x - px, y - py);
            (px + delta[0] + rx, py + delta[1] + ry, th + delta[2])
        };
        // The stored samples' covariances are symmetric (kept packed): conditioned so.
        let dp_packed = pack(&dp);
        for j in 0..=k {
            let i = idx(j);
            if let Some(e) = self.state.history.get_mut(i) {
                let (x, y, th) = move_pose(e[1], e[2], e[3]);
                let c = condition_packed(&[e[4], e[5], e[6], e[7], e[8], e[9]], &dp_packed);
                *e = [e[0], x, y, th, c[0], c[1], c[2], c[3], c[4], c[5]];
            }
        }
        let now = self.state.pose;
        let (x, y, th) = move_pose(now[0], now[1], now[2]);
        let pose = Vector3::new(x, y, th);
        let mut cov = condition(&self.state.p_pose, &dp);
        for i in 0..3 {
            if let Some(v) = cov.get_mut((i, i)) {
                floor_at_zero(v);
            }
        }
        if self.params.output_tau > T::zero() {
            let (o, was) = (&self.state.offset, &self.state.pose);
            let off = Vector3::new(
                o[0] - (pose[0] - was[0]),
                o[1] - (pose[1] - was[1]),
                o[2] - (pose[2] - was[2]),
            );
            if all_finite!(T, off[0], off[1], off[2]) {
                self.state.offset = off;
            }
        }
        self.state.pose = pose;
        self.state.p_pose = cov;
        self.state.rejections = 0;
        FixResult {
            accepted: true,
            rejected: false,
            reset,
            distance: d2,
        }
    }

    fn output(&self, z: &[T; 3], dt: T, fix: &FixResult<T>) -> EstimatorOutput<T> {
        let s = &self.state;
        let (vx, vy) = rotate(s.pose[2], s.x[0], s.x[1]);
        let sd = |v: T| if v > T::zero() { sqrt(v) } else { T::zero() };
        EstimatorOutput {
            xi: s.pose + s.offset,
            xi_dot: Vector3::new(vx, vy, s.x[2]),
            nu: Vector3::new(s.x[0], s.x[1], s.x[2]),
            wheel_speeds: Vector3::from(*z),
            slip: s.score.map(|v| v.abs()),
            slipping: s.slipping,
            gyro_bias: s.x[3],
            xi_sigma: Vector3::new(
                sd(s.p_pose[(0, 0)]),
                sd(s.p_pose[(1, 1)]),
                sd(s.p_pose[(2, 2)]),
            ),
            fix_accepted: fix.accepted,
            fix_rejected: fix.rejected,
            fix_reset: fix.reset,
            fix_distance: fix.distance,
            dt,
        }
    }
}

/// `prior − dp` with each variance kept at least 1 % of `prior`'s and each correlation
/// below 0.999 in magnitude: the subtraction of (E10) is exact at the fix's sample only, so
/// at later samples it is kept a covariance this way. (Each bound `0.999 √(pᵢᵢ pⱼⱼ)` serves
/// both `(i, j)` and `(j, i)`: the product commutes, and the clamps leave the variances.)
fn condition<T: Real>(prior: &Matrix3<T>, dp: &Matrix3<T>) -> Matrix3<T> {
    let z = T::zero();
    let e = |m: &Matrix3<T>, i: usize, j: usize| m.get((i, j)).copied().unwrap_or(z);
    let d = |i: usize, j: usize| e(prior, i, j) - e(dp, i, j);
    let v0 = floor_variance(d(0, 0), e(prior, 0, 0));
    let v1 = floor_variance(d(1, 1), e(prior, 1, 1));
    let v2 = floor_variance(d(2, 2), e(prior, 2, 2));
    let [m01, m02, m12] = correlation_bounds(v0, v1, v2);
    Matrix3::new(
        v0,
        clamp_abs(d(0, 1), m01),
        clamp_abs(d(0, 2), m02),
        clamp_abs(d(1, 0), m01),
        v1,
        clamp_abs(d(1, 2), m12),
        clamp_abs(d(2, 0), m02),
        clamp_abs(d(2, 1), m12),
        v2,
    )
}

/// [`condition`] of a symmetric `prior` and `dp`, both packed ([`pack`]): the packed
/// result (`prior − dp` is symmetric bit for bit, and so is what [`condition`] makes of
/// it, so the upper triangle is all of it).
fn condition_packed<T: Real>(prior: &[T; 6], dp: &[T; 6]) -> [T; 6] {
    let [p00, p01, p02, p11, p12, p22] = *prior;
    let [d00, d01, d02, d11, d12, d22] = *dp;
    let v0 = floor_variance(p00 - d00, p00);
    let v1 = floor_variance(p11 - d11, p11);
    let v2 = floor_variance(p22 - d22, p22);
    let [m01, m02, m12] = correlation_bounds(v0, v1, v2);
    [
        v0,
        clamp_abs(p01 - d01, m01),
        clamp_abs(p02 - d02, m02),
        v1,
        clamp_abs(p12 - d12, m12),
        v2,
    ]
}

/// `v`, or 1 % of the variance before the correction, `prior`, when `v` is below that or
/// not finite ([`condition`]).
#[inline(always)]
fn floor_variance<T: Real>(v: T, prior: T) -> T {
    let lo = prior * c::<T>(0.01);
    if v < lo || !v.is_finite() {
        lo
    } else {
        v
    }
}

/// `0.999 √(vᵢ vⱼ)` for (0, 1), (0, 2), (1, 2) ([`condition`]).
#[inline(always)]
fn correlation_bounds<T: Real>(v0: T, v1: T, v2: T) -> [T; 3] {
    let lim = c::<T>(0.999);
    [
        sqrt(v0 * v1) * lim,
        sqrt(v0 * v2) * lim,
        sqrt(v1 * v2) * lim,
    ]
}

/// `v` clamped to `[−m, m]` (`v` itself when it is within, or NaN).
#[inline(always)]
fn clamp_abs<T: Real>(v: T, m: T) -> T {
    if v > m {
        m
    } else if v < -m {
        -m
    } else {
        v
    }
}

/// `A B` for 3×3 matrices, written out: each entry `Aᵢ₀B₀ⱼ + Aᵢ₁B₁ⱼ + Aᵢ₂B₂ⱼ` left to right,
/// the bits of nalgebra's product. (Out of line: a fix takes two, and the flash one copy.)
#[inline(never)]
fn mul33<T: Real>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    let z = T::zero();
    let e = |m: &Matrix3<T>, i: usize, j: usize| m.get((i, j)).copied().unwrap_or(z);
    let ab = |i: usize, j: usize| {
        e(a, i, 0) * e(b, 0, j) + e(a, i, 1) * e(b, 1, j) + e(a, i, 2) * e(b, 2, j)
    };
    Matrix3::new(
        ab(0, 0),
        ab(0, 1),
        ab(0, 2),
        ab(1, 0),
        ab(1, 1),
        ab(1, 2),
        ab(2, 0),
        ab(2, 1),
        ab(2, 2),
    )
}

/// `(M + Mᵀ) / 2` as nalgebra's `(m + m.transpose()) * 0.5` computes it.
fn symmetrised<T: Real>(m: &Matrix3<T>) -> Matrix3<T> {
    let z = T::zero();
    let half = c::<T>(0.5);
    let e = |i: usize, j: usize| m.get((i, j)).copied().unwrap_or(z);
    let s = |i: usize, j: usize| (e(i, j) + e(j, i)) * half;
    let (s01, s02, s12) = (s(0, 1), s(0, 2), s(1, 2));
    Matrix3::new(s(0, 0), s01, s02, s01, s(1, 1), s12, s02, s12, s(2, 2))
}

/// `yᵀ S y` as nalgebra's `(y.transpose() * s * y)[(0, 0)]` computes it: the row `yᵀ S`
/// first, each entry summed left to right.
fn quad3<T: Real>(y: &Vector3<T>, s: &Matrix3<T>) -> T {
    let r = tr_mul3(s, y);
    r[0] * y[0] + r[1] * y[1] + r[2] * y[2]
}

/// `F_ξ P_ξ F_ξᵀ + diag(q)` of (E8), `F_ξ = [[1, 0, a], [0, 1, b], [0, 0, 1]]`: the bits
/// of the two 3×3 products (each entry `Σₖ` over k = 0..2 from the first term) and the sum
/// with the diagonal matrix (`+ 0` off the diagonal), with the products by one left out;
/// those by zero stay (their sign can matter).
fn propagate_pose_cov<T: Real>(p: &Matrix3<T>, a: T, b: T, q: &[T; 3]) -> Matrix3<T> {
    let z = T::zero();
    let e = |i: usize, j: usize| p.get((i, j)).copied().unwrap_or(z);
    // M = F_ξ P, by columns.
    let col = |j: usize| {
        let (p0, p1, p2) = (e(0, j), e(1, j), e(2, j));
        let (z0, z1) = (z * p0, z * p1);
        [p0 + z1 + a * p2, z0 + p1 + b * p2, z0 + z1 + p2]
    };
    let [m00, m10, m20] = col(0);
    let [m01, m11, m21] = col(1);
    let [m02, m12, m22] = col(2);
    // M F_ξᵀ: row i of M against rows (1, 0, a), (0, 1, b), (0, 0, 1) of F_ξ.
    let row = |m0: T, m1: T, m2: T| {
        let (z0, z1) = (m0 * z, m1 * z);
        [m0 + z1 + m2 * a, z0 + m1 + m2 * b, z0 + z1 + m2]
    };
    let [r00, r01, r02] = row(m00, m01, m02);
    let [r10, r11, r12] = row(m10, m11, m12);
    let [r20, r21, r22] = row(m20, m21, m22);
    Matrix3::new(
        r00 + q[0],
        r01 + z,
        r02 + z,
        r10 + z,
        r11 + q[1],
        r12 + z,
        r20 + z,
        r21 + z,
        r22 + q[2],
    )
}

/// `x = max(x, 0)` for a variance (NaN is left for the finiteness checks to refuse).
fn floor_at_zero<T: Real>(x: &mut T) {
    if *x < T::zero() {
        *x = T::zero();
    }
}
