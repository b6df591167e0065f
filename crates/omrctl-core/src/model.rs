//! The robot's physical description, eqs (9)–(12): the one place its constants live.
//!
//! The controller never needs the model to run the paper's law: it learns ϑ_a and η.
//! A model is a *prior*: [`crate::Params::recommended`] starts the estimates at it and
//! keeps them near it, and the test plants and baselines are built from it.

use crate::error::ParamError;
use crate::kinematics::{h_matrix, y_a_transpose};
use crate::params::check;
use crate::scalar::{c, Real};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// Constants of the plant (11): `M ξ̈ + r⁻² Hᵀ I_b H ξ̇ = r⁻¹ Hᵀ I_a u + h(ξ, ξ̇)`,
/// with `M = diag(m, m, J)` (12), `I_a = diag(a_i)` and `I_b = diag(b_i)` (errata item 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotModel<T> {
    /// m > 0 (kg), the mass. Paper: 10.
    pub m: T,
    /// J > 0 (kg m²), the moment of inertia about the vertical axis. Paper: 0.5.
    pub j: T,
    /// r > 0 (m), the wheel radius. Paper: 0.05.
    pub r: T,
    /// l > 0 (m), the distance from the centre to each wheel, eq (6). Paper: 0.4.
    pub l: T,
    /// a_i > 0 (N m / V), the motor torque constants of (9): `τ_i = a_i u_i − b_i ω_i`.
    /// Paper: 0.2, 0.3, 0.4.
    pub a: Vector3<T>,
    /// b_i ≥ 0 (N m s / rad), the motor damping (back-EMF) constants of (9).
    /// Paper: 0.01, 0.015, 0.02.
    pub b: Vector3<T>,
    /// μ > 0, the tyre–floor (roller–floor) sliding friction coefficient: wheel i can
    /// push on the floor with at most `μ N_i` ([`RobotModel::grip_force`]); `+∞` for
    /// wheels that never slip. Section 4's robot has `+∞`: the paper's (10) assumes the
    /// non-slip condition, and its plant (11) cannot slip. Give a real robot the μ of
    /// its floor (about 1 for rubber on a dry floor, the project's MuJoCo floor), and
    /// [`crate::Params::recommended`] limits its rim forces to what the grip carries.
    pub mu: T,
    /// The share of the robot's weight `m g` that wheel i carries, `N_i = share_i · m g`
    /// ([`RobotModel::normal_load`], `g` = [`GRAVITY`]). Kept as a share, not in newtons,
    /// so that the load follows `m` when a variant changes the mass. Each share in
    /// (0, 1], and their sum at most 1 (casters may carry the rest). Default 1/3 each
    /// (the centre of mass over the centre of the wheel triangle).
    pub load_share: Vector3<T>,
}

/// g (m/s²), the gravity the normal loads are computed with: 9.81, the value the
/// project's MuJoCo model (`omrctl.world.mujoco`) applies, so the model's grip is the engine's.
pub const GRAVITY: f64 = 9.81;

impl<T: Real> RobotModel<T> {
    /// Section 4's robot.
    pub fn paper() -> Self {
        Self {
            m: c(10.0),
            j: c(0.5),
            r: c(0.05),
            l: c(0.4),
            a: Vector3::new(c(0.2), c(0.3), c(0.4)),
            b: Vector3::new(c(0.01), c(0.015), c(0.02)),
            mu: c(f64::INFINITY),
            load_share: Vector3::repeat(c(1.0 / 3.0)),
        }
    }

    /// Checks every constant; the error names the first bad one (`"model.m"`, `"model.a[2]"`).
    pub fn validate(&self) -> Result<(), ParamError> {
        check::positive(self.m, "model.m")?;
        check::positive(self.j, "model.J")?;
        check::positive(self.r, "model.r")?;
        check::positive(self.l, "model.l")?;
        const A: [&str; 3] = ["model.a[0]", "model.a[1]", "model.a[2]"];
        const B: [&str; 3] = ["model.b[0]", "model.b[1]", "model.b[2]"];
        for i in 0..3 {
            check::positive(self.a[i], A[i])?;
            check::non_negative(self.b[i], B[i])?;
        }
        check::positive_or_inf(self.mu, "model.mu")?;
        const S: [&str; 3] = [
            "model.load_share[0]",
            "model.load_share[1]",
            "model.load_share[2]",
        ];
        for (i, field) in S.into_iter().enumerate() {
            check::positive(self.load_share[i], field)?;
            if self.load_share[i] > T::one() {
                return Err(ParamError::new(field, "must be <= 1 (a share of m g)"));
            }
        }
        // Three shares of 1/3 each round to a sum one ulp above 1 in f32.
        if self.load_share.sum() > c::<T>(1.0 + 1e-6) {
            return Err(ParamError::new(
                "model.load_share",
                "must sum to at most 1 (the wheels carry at most the weight m g)",
            ));
        }
        Ok(())
    }

    /// The same constants in another scalar type.
    pub fn cast<U: Real + simba::scalar::SupersetOf<T>>(&self) -> RobotModel<U> {
        RobotModel {
            m: nalgebra::convert_ref(&self.m),
            j: nalgebra::convert_ref(&self.j),
            r: nalgebra::convert_ref(&self.r),
            l: nalgebra::convert_ref(&self.l),
            a: self.a.cast(),
            b: self.b.cast(),
            mu: nalgebra::convert_ref(&self.mu),
            load_share: self.load_share.cast(),
        }
    }

    /// The normal load on each wheel, `N_i = share_i · m g` (N).
    pub fn normal_load(&self) -> Vector3<T> {
        self.load_share * (self.m * c::<T>(GRAVITY))
    }

    /// The grip of each wheel, `μ N_i` (N): the largest rim force it can put on the floor
    /// before it slips (Coulomb friction).
    pub fn grip_force(&self) -> Vector3<T> {
        self.normal_load() * self.mu
    }

    /// The rim force per volt, `a_i / r` (N/V): the motor force of (9)–(10) at the rim is
    /// `f_i = (a_i u_i − b_i ω_i) / r = (a_i/r) u_i − (b_i/r²) (H ξ̇)_i`.
    pub fn rim_gain(&self) -> Vector3<T> {
        self.a / self.r
    }

    /// `diag(M⁻¹) = (1/m, 1/m, 1/J)`.
    pub fn inv_mass(&self) -> Vector3<T> {
        Vector3::new(T::one() / self.m, T::one() / self.m, T::one() / self.j)
    }

    /// The wheel damping as rim forces per rim speed, `b_i / r²` (N s / m), so that the
    /// damping force of (11) is `r⁻² Hᵀ I_b H ξ̇ = Hᵀ diag(b_i/r²) H ξ̇`.
    pub fn rim_damping(&self) -> Vector3<T> {
        self.b / (self.r * self.r)
    }

    /// The 6×3 input-gain parameters of eq (23), `ϑ_a = (1/r) [diag(a_i/m); diag(a_i/J)]`
    /// (errata item 2: the paper prints `a_i m`, `a_i J`), so that
    /// `Y_aᵀ(θ) ϑ_a = r⁻¹ M⁻¹ Hᵀ I_a` for every θ.
    pub fn theta_a(&self) -> SMatrix<T, 6, 3> {
        let mut th = SMatrix::<T, 6, 3>::zeros();
        for i in 0..3 {
            th[(i, i)] = self.a[i] / (self.m * self.r);
            th[(3 + i, i)] = self.a[i] / (self.j * self.r);
        }
        th
    }

    /// The input gain `B(θ) = r⁻¹ M⁻¹ Hᵀ(θ) I_a` of `ξ̈ = B u + η` (docs/derivation.md §1).
    pub fn input_gain(&self, theta: T) -> Matrix3<T> {
        y_a_transpose(theta, self.l) * self.theta_a()
    }

    /// `det B`, which does not depend on θ: `(3√3/2) l · (a₁a₂a₃) / (r³ m² J)`.
    pub fn det_input_gain(&self) -> T {
        self.input_gain(T::zero()).determinant()
    }

    /// The known part of η (24): the motor damping, `η_b(ξ, ξ̇) = −M⁻¹ r⁻² Hᵀ I_b H ξ̇`.
    pub fn damping_accel(&self, theta: T, xi_dot: &Vector3<T>) -> Vector3<T> {
        let h = h_matrix(theta, self.l);
        -(h.transpose() * (h * xi_dot).component_mul(&self.rim_damping()))
            .component_mul(&self.inv_mass())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn paper_model_gives_the_input_gain_of_eq_11() {
        let m = RobotModel::<f64>::paper();
        for &theta in &[0.0, 0.3, 1.9, -2.5] {
            let minv = Matrix3::from_diagonal(&m.inv_mass());
            let expect =
                minv * h_matrix(theta, m.l).transpose() * Matrix3::from_diagonal(&m.a) / m.r;
            assert_relative_eq!(m.input_gain(theta), expect, epsilon = 1e-12);
        }
        // errata item 2: det ≈ 3.99 for every θ, and the closed form.
        let closed =
            1.5 * 3f64.sqrt() * m.l * (m.a[0] * m.a[1] * m.a[2]) / (m.r.powi(3) * m.m * m.m * m.j);
        assert_relative_eq!(m.det_input_gain(), closed, epsilon = 1e-12);
        assert_relative_eq!(m.det_input_gain(), 3.9907, epsilon = 1e-3);
    }

    #[test]
    fn damping_accel_is_the_friction_term_of_eq_24() {
        let m = RobotModel::<f64>::paper();
        let xd = Vector3::new(0.2, -0.1, 0.3);
        let h = h_matrix(0.7, m.l);
        let ib = Matrix3::from_diagonal(&m.b);
        let minv = Matrix3::from_diagonal(&m.inv_mass());
        let expect = -(minv * h.transpose() * ib * h * xd) / (m.r * m.r);
        assert_relative_eq!(m.damping_accel(0.7, &xd), expect, epsilon = 1e-12);
    }

    #[test]
    fn validation_names_the_constant() {
        let mut m = RobotModel::<f64>::paper();
        assert!(m.validate().is_ok());
        m.a[2] = 0.0;
        assert_eq!(m.validate().unwrap_err().field, "model.a[2]");
        m.a[2] = 0.4;
        m.b[1] = -1.0;
        assert_eq!(m.validate().unwrap_err().field, "model.b[1]");
        m.b[1] = 0.0;
        m.j = f64::NAN;
        assert_eq!(m.validate().unwrap_err().field, "model.J");
        let mut m = RobotModel::<f64>::paper();
        m.mu = 0.0;
        assert_eq!(m.validate().unwrap_err().field, "model.mu");
        m.mu = f64::NEG_INFINITY;
        assert_eq!(m.validate().unwrap_err().field, "model.mu");
        m.mu = f64::NAN;
        assert_eq!(m.validate().unwrap_err().field, "model.mu");
        m.mu = 0.8;
        m.load_share[1] = 1.5;
        assert_eq!(m.validate().unwrap_err().field, "model.load_share[1]");
        m.load_share = Vector3::new(0.5, 0.4, 0.3);
        assert_eq!(m.validate().unwrap_err().field, "model.load_share");
        assert!(RobotModel::<f32>::paper().validate().is_ok());
    }

    #[test]
    fn grip_follows_the_mass() {
        let mut m = RobotModel::<f64>::paper();
        assert!(m.mu.is_infinite() && m.grip_force().iter().all(|f| *f == f64::INFINITY));
        m.mu = 1.0;
        assert_relative_eq!(m.grip_force(), Vector3::repeat(10.0 * GRAVITY / 3.0));
        m.m = 30.0;
        m.mu = 0.5;
        assert_relative_eq!(m.normal_load(), Vector3::repeat(30.0 * GRAVITY / 3.0));
        assert_relative_eq!(m.grip_force(), Vector3::repeat(15.0 * GRAVITY / 3.0));
    }
}
