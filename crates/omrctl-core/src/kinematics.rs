//! Kinematics of the three-wheeled platform, eqs (5)–(7), the regressor `Y_aᵀ` of eq (23),
//! and the odometry of Algorithm 1 (lines 2–5).
//!
//! Wheel `i` sits at angle `φ_i ∈ {0, +2π/3, −2π/3}` from the body axis, at distance `l`
//! from the centre; `r` is the wheel radius. Pose `ξ = [x_p, y_p, θ]` is in the world frame.

use crate::scalar::{c, sin_cos, Real};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// `sin` and `cos` of `θ`, `θ + 2π/3` and `θ − 2π/3`, from one `sin_cos` by the angle
/// addition formulas (in `f32`, `sin_cos_f32`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelAngles<T> {
    /// `[S_θ, S_{θ+2π/3}, S_{θ−2π/3}]`.
    pub sin: [T; 3],
    /// `[C_θ, C_{θ+2π/3}, C_{θ−2π/3}]`.
    pub cos: [T; 3],
}

impl<T: Real> WheelAngles<T> {
    /// The wheel angles at heading `theta`.
    #[inline]
    pub fn new(theta: T) -> Self {
        let (s, co) = sin_cos(theta);
        let half = c::<T>(0.5);
        let k = c::<T>(0.866_025_403_784_438_6); // sin(2π/3) = √3/2
        Self {
            sin: [s, -half * s + k * co, -half * s - k * co],
            cos: [co, -half * co - k * s, -half * co + k * s],
        }
    }
}

/// `H(θ)`, eq (6): maps world velocity `ξ̇` to wheel rim speeds, `ω = r⁻¹ H ξ̇` (eq 5).
#[inline]
pub fn h_matrix<T: Real>(theta: T, l: T) -> Matrix3<T> {
    h_from(&WheelAngles::new(theta), l)
}

#[inline]
pub(crate) fn h_from<T: Real>(w: &WheelAngles<T>, l: T) -> Matrix3<T> {
    Matrix3::new(
        -w.sin[0], w.cos[0], l, //
        -w.sin[1], w.cos[1], l, //
        -w.sin[2], w.cos[2], l,
    )
}

/// `H⁻¹(θ)` in the closed form of eq (7). `H` is nonsingular for every `θ` (`det H = 3√3 l / 2`).
#[inline]
pub fn h_inverse<T: Real>(theta: T, l: T) -> Matrix3<T> {
    let w = WheelAngles::new(theta);
    let k = c::<T>(2.0 / 3.0);
    let q = T::one() / (c::<T>(2.0) * l);
    Matrix3::new(
        -w.sin[0], -w.sin[1], -w.sin[2], //
        w.cos[0], w.cos[1], w.cos[2], //
        q, q, q,
    ) * k
}

/// `Y_aᵀ(θ)`, the 3×6 regressor of eq (23): `Y_aᵀ ϑ_a = r⁻¹ M⁻¹ Hᵀ I_a`.
#[inline]
pub fn y_a_transpose<T: Real>(theta: T, l: T) -> SMatrix<T, 3, 6> {
    y_a_transpose_from(&WheelAngles::new(theta), l)
}

#[inline]
pub(crate) fn y_a_transpose_from<T: Real>(w: &WheelAngles<T>, l: T) -> SMatrix<T, 3, 6> {
    let z = T::zero();
    SMatrix::<T, 3, 6>::from_row_slice(&[
        -w.sin[0], -w.sin[1], -w.sin[2], z, z, z, //
        w.cos[0], w.cos[1], w.cos[2], z, z, z, //
        z, z, z, l, l, l,
    ])
}

/// `Y_aᵀ(θ)` of eq (23) kept as its nine non-zero entries: rows `[−S_i | 0]`, `[C_i | 0]`
/// and `[0 | l, l, l]`. Its products skip the zeros (the dense 3×6 product with a 6×3
/// matrix is 54 multiply-adds, this one 27), and `Y_aᵀY_a = diag(3/2, 3/2, 3l²)` for every
/// θ ([`YaT::gram_diagonal`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YaT<T> {
    /// `[S_θ, S_{θ+2π/3}, S_{θ−2π/3}]`.
    pub sin: [T; 3],
    /// `[C_θ, C_{θ+2π/3}, C_{θ−2π/3}]`.
    pub cos: [T; 3],
    /// The wheel distance `l`.
    pub l: T,
}

impl<T: Real> YaT<T> {
    /// `Y_aᵀ` at the wheel angles `w`.
    #[inline]
    pub fn new(w: &WheelAngles<T>, l: T) -> Self {
        Self {
            sin: w.sin,
            cos: w.cos,
            l,
        }
    }

    /// The dense 3×6 matrix ([`y_a_transpose`]).
    pub fn to_matrix(&self) -> SMatrix<T, 3, 6> {
        y_a_transpose_from(
            &WheelAngles {
                sin: self.sin,
                cos: self.cos,
            },
            self.l,
        )
    }

    /// `Y_aᵀ x` for a 6-vector `x`.
    #[inline]
    pub fn mul_vec(&self, x: &[T; 6]) -> Vector3<T> {
        let (s, co) = (&self.sin, &self.cos);
        Vector3::new(
            -(s[0] * x[0] + s[1] * x[1] + s[2] * x[2]),
            co[0] * x[0] + co[1] * x[1] + co[2] * x[2],
            self.l * (x[3] + x[4] + x[5]),
        )
    }

    /// `Y_a g` (the transpose's product), a 6-vector.
    #[inline]
    pub fn tr_mul_vec(&self, g: &Vector3<T>) -> [T; 6] {
        let (s, co) = (&self.sin, &self.cos);
        let lg = self.l * g[2];
        [
            co[0] * g[1] - s[0] * g[0],
            co[1] * g[1] - s[1] * g[0],
            co[2] * g[1] - s[2] * g[0],
            lg,
            lg,
            lg,
        ]
    }

    /// `Y_aᵀ Θ` for a 6×3 matrix `Θ` (e.g. `B̂ = Y_aᵀ ϑ̂_a`).
    #[inline]
    pub fn mul_mat(&self, m: &SMatrix<T, 6, 3>) -> Matrix3<T> {
        // Column by column, written out (no zero-filled result, no loop over columns).
        let col = |j: usize| {
            self.mul_vec(&[
                m[(0, j)],
                m[(1, j)],
                m[(2, j)],
                m[(3, j)],
                m[(4, j)],
                m[(5, j)],
            ])
        };
        let (c0, c1, c2) = (col(0), col(1), col(2));
        Matrix3::new(
            c0[0], c1[0], c2[0], //
            c0[1], c1[1], c2[1], //
            c0[2], c1[2], c2[2],
        )
    }

    /// The diagonal of `Y_aᵀY_a = diag(Σ S_i², Σ C_i², 3l²) = diag(3/2, 3/2, 3l²)`: the
    /// wheels sit 120° apart, so `Σ S_i C_i = 0` and `Σ S_i² = Σ C_i² = 3/2` for every θ.
    #[inline]
    pub fn gram_diagonal(&self) -> Vector3<T> {
        let three_halves = c::<T>(1.5);
        Vector3::new(three_halves, three_halves, c::<T>(3.0) * self.l * self.l)
    }
}

/// Wheel angular speeds from world velocity, eq (5): `ω = r⁻¹ H(θ) ξ̇`.
#[inline]
pub fn wheel_speeds<T: Real>(theta: T, xi_dot: &Vector3<T>, r: T, l: T) -> Vector3<T> {
    h_matrix(theta, l) * xi_dot / r
}

/// World velocity from wheel angular speeds, Algorithm 1 line 4: `ζ̇ = r H⁻¹(θ) ω`.
#[inline]
pub fn world_velocity<T: Real>(theta: T, omega: &Vector3<T>, r: T, l: T) -> Vector3<T> {
    h_inverse(theta, l) * omega * r
}

/// Dead-reckoning odometry, Algorithm 1 lines 2–5: read the wheel speeds, form
/// `ζ̇ = r H⁻¹ ω`, integrate `ζ = ∫ ζ̇ dt`.
///
/// Over one interval the wheel speeds are taken constant (they are sampled), so the body
/// twist is constant and the pose follows a circular arc. [`Odometry::update`] integrates
/// that arc exactly (the SE(2) exponential), so a constant-speed motion is reproduced with
/// no integration error at any sampling interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Odometry<T> {
    /// Current pose estimate `ζ = [x_p, y_p, θ]`.
    pub xi: Vector3<T>,
    /// World velocity `ζ̇` from the last wheel-speed reading.
    pub xi_dot: Vector3<T>,
    /// Wheel radius `r` (m).
    pub r: T,
    /// Wheel distance from the centre `l` (m).
    pub l: T,
}

impl<T: Real> Odometry<T> {
    /// Odometry starting at pose `xi0`.
    pub fn new(xi0: Vector3<T>, r: T, l: T) -> Self {
        Self {
            xi: xi0,
            xi_dot: Vector3::zeros(),
            r,
            l,
        }
    }

    /// Advances the pose by `dt` seconds with wheel speeds `omega` (rad/s) held over the
    /// interval. Returns the updated pose.
    pub fn update(&mut self, omega: &Vector3<T>, dt: T) -> Vector3<T> {
        // Body-frame twist (the world velocity at θ = 0).
        let v_body = world_velocity(T::zero(), omega, self.r, self.l);
        let theta0 = self.xi[2];
        let phi = v_body[2] * dt;
        // V(φ) = [[sinφ/φ, −(1−cosφ)/φ], [(1−cosφ)/φ, sinφ/φ]]; series near φ = 0.
        let (a, b) = if phi.abs() < c(1e-4) {
            let p2 = phi * phi;
            (T::one() - p2 / c(6.0), phi / c(2.0) - phi * p2 / c(24.0))
        } else {
            let (s, co) = sin_cos(phi);
            (s / phi, (T::one() - co) / phi)
        };
        let dx_b = (a * v_body[0] - b * v_body[1]) * dt;
        let dy_b = (b * v_body[0] + a * v_body[1]) * dt;
        let (s0, c0) = sin_cos(theta0);
        self.xi[0] += c0 * dx_b - s0 * dy_b;
        self.xi[1] += s0 * dx_b + c0 * dy_b;
        self.xi[2] += phi;
        self.xi_dot = world_velocity(self.xi[2], omega, self.r, self.l);
        self.xi
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The sparse `Y_aᵀ` products equal the dense ones.
    #[test]
    fn sparse_y_a_products_match_the_dense_matrix() {
        let mut rng = crate::rng::SplitMix64::new(3);
        for _ in 0..200 {
            let (theta, l) = (rng.uniform(-10.0, 10.0), rng.uniform(0.05, 1.0));
            let ya = YaT::new(&WheelAngles::new(theta), l);
            let dense = y_a_transpose(theta, l);
            assert_eq!(ya.to_matrix(), dense);
            let x: [f64; 6] = core::array::from_fn(|_| rng.uniform(-2.0, 2.0));
            let g = Vector3::from_fn(|_, _| rng.uniform(-2.0, 2.0));
            let m = SMatrix::<f64, 6, 3>::from_fn(|_, _| rng.uniform(-2.0, 2.0));
            let xv = nalgebra::SVector::<f64, 6>::from_row_slice(&x);
            assert!((ya.mul_vec(&x) - dense * xv).amax() < 1e-14);
            let yg = ya.tr_mul_vec(&g);
            assert!(
                (nalgebra::SVector::<f64, 6>::from_row_slice(&yg) - dense.transpose() * g).amax()
                    < 1e-14
            );
            assert!((ya.mul_mat(&m) - dense * m).amax() < 1e-14);
            let gram = dense * dense.transpose();
            assert!((Matrix3::from_diagonal(&ya.gram_diagonal()) - gram).amax() < 1e-14);
        }
    }

    #[test]
    fn h_times_closed_form_inverse_is_identity() {
        for k in 0..2000 {
            let theta = -20.0 + 0.02 * k as f64;
            let p = h_matrix(theta, 0.4) * h_inverse(theta, 0.4);
            assert_relative_eq!(p, Matrix3::identity(), epsilon = 1e-13);
            let q = h_matrix(theta as f32, 0.4f32) * h_inverse(theta as f32, 0.4f32);
            assert_relative_eq!(q, Matrix3::identity(), epsilon = 2e-5);
        }
    }

    #[test]
    fn angle_addition_matches_direct_trig() {
        let third = 2.0 * core::f64::consts::PI / 3.0;
        for k in 0..100 {
            let t = -3.0 + 0.07 * k as f64;
            let w = WheelAngles::new(t);
            for (i, off) in [0.0, third, -third].into_iter().enumerate() {
                assert_relative_eq!(w.sin[i], (t + off).sin(), epsilon = 1e-14);
                assert_relative_eq!(w.cos[i], (t + off).cos(), epsilon = 1e-14);
            }
        }
    }

    #[test]
    fn y_a_regressor_reproduces_input_matrix() {
        // ϑ_a of ERRATA item 2 with Section 4's values must give r⁻¹ M⁻¹ Hᵀ I_a.
        let (m, j, r, l) = (10.0, 0.5, 0.05, 0.4);
        let a = [0.2, 0.3, 0.4];
        let mut th = SMatrix::<f64, 6, 3>::zeros();
        for i in 0..3 {
            th[(i, i)] = a[i] / (m * r);
            th[(3 + i, i)] = a[i] / (j * r);
        }
        for &theta in &[0.0, 0.3, 1.9, -2.5] {
            let b = y_a_transpose(theta, l) * th;
            let minv = Matrix3::from_diagonal(&Vector3::new(1.0 / m, 1.0 / m, 1.0 / j));
            let ia = Matrix3::from_diagonal(&Vector3::from(a));
            let expect = minv * h_matrix(theta, l).transpose() * ia / r;
            assert_relative_eq!(b, expect, epsilon = 1e-12);
            // ERRATA item 2: det ≈ 3.99 for every θ.
            assert_relative_eq!(b.determinant(), 3.9907, epsilon = 1e-3);
        }
    }

    #[test]
    fn wheel_speed_round_trip() {
        for k in 0..200 {
            let theta = 0.1 * k as f64 - 10.0;
            let v = Vector3::new(0.3 * (k as f64).sin(), -0.2, 0.7 * (k as f64 * 0.3).cos());
            let w = wheel_speeds(theta, &v, 0.05, 0.4);
            let back = world_velocity(theta, &w, 0.05, 0.4);
            assert_relative_eq!(back, v, epsilon = 1e-12);
        }
    }

    #[test]
    fn odometry_reproduces_a_known_circle() {
        // Constant body twist: forward 0.2 m/s along body x, turning at 0.4 rad/s. The centre
        // traces a circle of radius 0.5 m; after one full turn it is back where it started.
        let (r, l) = (0.05, 0.4);
        let omega = wheel_speeds(0.0, &Vector3::new(0.2, 0.0, 0.4), r, l);
        let mut odo = Odometry::new(Vector3::zeros(), r, l);
        let period = 2.0 * core::f64::consts::PI / 0.4;
        let n = 1000;
        for k in 1..=n {
            odo.update(&omega, period / n as f64);
            if k == n / 4 {
                // A quarter turn: at (R, R) with heading π/2.
                assert_relative_eq!(
                    odo.xi,
                    Vector3::new(0.5, 0.5, core::f64::consts::FRAC_PI_2),
                    epsilon = 1e-9
                );
            }
        }
        assert_relative_eq!(odo.xi[0], 0.0, epsilon = 1e-9);
        assert_relative_eq!(odo.xi[1], 0.0, epsilon = 1e-9);
        assert_relative_eq!(odo.xi[2], 2.0 * core::f64::consts::PI, epsilon = 1e-9);
        // The exact arc does not depend on the sampling interval.
        let mut coarse = Odometry::new(Vector3::zeros(), r, l);
        coarse.update(&omega, period / 4.0);
        assert_relative_eq!(
            coarse.xi,
            Vector3::new(0.5, 0.5, core::f64::consts::FRAC_PI_2),
            epsilon = 1e-9
        );
        // Pure translation.
        let mut t = Odometry::new(Vector3::new(1.0, 2.0, 0.3), r, l);
        let om = wheel_speeds(0.3, &Vector3::new(0.1, -0.2, 0.0), r, l);
        t.update(&om, 2.0);
        assert_relative_eq!(t.xi, Vector3::new(1.2, 1.6, 0.3), epsilon = 1e-12);
    }
}
