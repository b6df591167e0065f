//! Adaptation: the serial-parallel model (35) and the composite updates (37), as
//! corrected by ERRATA items 3–4 (`G` for `g`, and `G⁻¹` in the first ϑ̂_a term):
//!
//! ```text
//! ŝ̇   = G⁻¹ (Y_aᵀ ϑ̂_a u + ϑ̂_bᵀ Y_b + ψ) + β s̃,            s̃ = s − ŝ
//! ϑ̂̇_a = γ₁ [ Y_a G⁻¹ s (ϱ u_a)ᵀ + γ₂ Y_a G⁻¹ s̃ uᵀ − σ₁ (ϑ̂_a − ϑ_c) ]
//! ϑ̂̇_b = γ₁ [ Y_b (G⁻¹ s)ᵀ    + γ₂ Y_b (G⁻¹ s̃)ᵀ   − σ₁ ϑ̂_b ]
//! ```
//!
//! with the σ-modification centre `ϑ_c = 0` (the paper) or the prior ϑ_a,prior, and ϑ̂_a
//! projected onto a box after each update (deviation D9; `ψ` here includes the known
//! damping term of η when a prior gives one).
//!
//! Two discrete-time realisations are offered ([`Realisation`]); `docs/derivation.md`
//! derives both. Over one sampling interval `h` the measured signals (`s`, `G`, `ψ`,
//! `Y_a`, `Y_b`) are those of the new sample and the voltage `u` is the one held over
//! the interval (zero-order hold).

use crate::kinematics::YaT;
use crate::scalar::{amax_of3, c, norm_sq3, zip3, Real};
use nalgebra::{SMatrix, SVector, Vector3};

/// How the continuous adaptation laws are turned into a discrete update.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Realisation {
    /// Forward Euler of (35) and (37): the literal transcription. Diverges at realistic
    /// rates (ERRATA item 12); kept so that evaluations can show why it is not the default.
    ForwardEuler,
    /// Backward (implicit) Euler of the linear subsystem formed by ŝ, ϑ̂_a, ϑ̂_b with the
    /// composite and σ terms, solved in closed form through one 3×3 SPD system. The
    /// Lyapunov (tracking-error) terms are explicit. Unconditionally stable for the stiff
    /// composite loop whose gain grows with `|G⁻¹|²|u|²`. The default.
    Implicit,
}

pub use crate::state::Estimates;

/// Gains and sets the adaptation uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptGains<'a, T> {
    /// γ₁.
    pub gamma_1: T,
    /// γ₂.
    pub gamma_2: T,
    /// σ₁.
    pub sigma_1: T,
    /// β.
    pub beta: T,
    /// The centre ϑ_c of the σ-modification of ϑ̂_a; `None` is zero (the paper's law).
    pub centre: Option<&'a SMatrix<T, 6, 3>>,
    /// The projection box `(lower, upper)` of ϑ̂_a; `None` is no projection.
    pub bounds: Option<(&'a SMatrix<T, 6, 3>, &'a SMatrix<T, 6, 3>)>,
    /// False: the tracking-error (Lyapunov) terms `Y G⁻¹ s (·)ᵀ` are left out and only the
    /// prediction-error (composite) and σ terms act: the update on a traction-limited
    /// step, where the voltage applied is not the one the law asked for (D10).
    pub tracking: bool,
}

/// The signals of one sampling interval.
///
/// The fuzzy basis enters only through two numbers per step: the FLS output at the old
/// weights, `ϑ̂_bᵀY_b`, and `|Y_b|²`. Every ϑ̂_b update of both realisations is a
/// rank-one update `ϑ̂_b⁺ = c ϑ̂_b + Y_b wᵀ` ([`RankOne`]), so `ϑ̂_b⁺ᵀY_b = c ϑ̂_bᵀY_b +
/// |Y_b|² w` follows in closed form, and the NB×3 matrix is read once ([`fls_output`])
/// and written once ([`RankOne::apply`]) per step.
#[derive(Clone, Copy, Debug)]
pub struct Signals<T> {
    /// Interval length `h` (s).
    pub dt: T,
    /// Diagonal of `G⁻¹`.
    pub g_inv: Vector3<T>,
    /// Sliding variable `s` at the new sample.
    pub s: Vector3<T>,
    /// ψ at the new sample.
    pub psi: Vector3<T>,
    /// `Y_aᵀ` at the new sample.
    pub y_a_t: YaT<T>,
    /// `ϑ̂_bᵀY_b` at the old weights and the new sample.
    pub fls: Vector3<T>,
    /// `|Y_b|²` at the new sample.
    pub y_b_sq: T,
    /// Voltage applied over the interval.
    pub u: Vector3<T>,
    /// The adaptive share `ϱ u_a` of that voltage (after the voltage limit's scaling).
    pub q_u_a: Vector3<T>,
}

/// The update of the FLS weights one step computed: `ϑ̂_b⁺ = scale · ϑ̂_b + Y_b wᵀ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RankOne<T> {
    /// The leak factor `c = 1/(1 + hγ₁σ₁)` (implicit) or `1 − hγ₁σ₁` (forward Euler).
    pub scale: T,
    /// The drive `w`, one entry per output of η.
    pub w: Vector3<T>,
}

impl<T: Real> RankOne<T> {
    /// `ϑ̂_b⁺ᵀY_b = scale · ϑ̂_bᵀY_b + |Y_b|² w`, from the old FLS output `fls`.
    #[inline]
    pub fn fls_output(&self, fls: &Vector3<T>, y_b_sq: T) -> Vector3<T> {
        let (scale, w) = (self.scale, &self.w);
        zip3(fls, w, |f, w| f * scale + w * y_b_sq)
    }

    /// An upper bound on `max |ϑ̂_b⁺|`, given one on `max |ϑ̂_b|` and `|Y_b|` (which bounds
    /// `max |Y_b|`): `|scale| B + |Y_b| max|w|`, widened by 2⁻¹⁶ for the rounding of the
    /// update (each entry is one product and one multiply-add) and of the bound itself.
    #[inline]
    pub fn bound(&self, theta_b_bound: T, y_b_norm: T) -> T {
        (self.scale.abs() * theta_b_bound + y_b_norm * amax_of3(&self.w))
            * c::<T>(1.0 + 1.0 / 65536.0)
    }

    /// `ϑ̂_b ← scale · ϑ̂_b + Y_b wᵀ`, in place, one pass over the NB×3 matrix.
    #[inline]
    pub fn apply<const NB: usize>(&self, theta_b: &mut SMatrix<T, NB, 3>, y_b: &SVector<T, NB>) {
        // The drive's entries as locals: loaded once, not once a row.
        let (scale, w0, w1, w2) = (self.scale, self.w[0], self.w[1], self.w[2]);
        // The three columns (column-major storage); chunks, not `split_at`, so that no
        // panic path is compiled in.
        let mut cols = theta_b.as_mut_slice().chunks_exact_mut(NB);
        let (c0, c1, c2) = (
            cols.next().unwrap_or_default(),
            cols.next().unwrap_or_default(),
            cols.next().unwrap_or_default(),
        );
        let rows = c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut());
        for (((t0, t1), t2), &y) in rows.zip(y_b.as_slice()) {
            *t0 = *t0 * scale + y * w0;
            *t1 = *t1 * scale + y * w1;
            *t2 = *t2 * scale + y * w2;
        }
    }
}

/// `ϑ̂_bᵀY_b` and `|Y_b|²`, in one read of the NB×3 matrix (row by row: the three
/// outputs of η share each basis value).
#[inline]
pub fn fls_output<T: Real, const NB: usize>(
    theta_b: &SMatrix<T, NB, 3>,
    y_b: &SVector<T, NB>,
) -> (Vector3<T>, T) {
    let mut cols = theta_b.as_slice().chunks_exact(NB);
    let (c0, c1, c2) = (
        cols.next().unwrap_or_default(),
        cols.next().unwrap_or_default(),
        cols.next().unwrap_or_default(),
    );
    let (mut a0, mut a1, mut a2, mut sq) = (T::zero(), T::zero(), T::zero(), T::zero());
    for (((&t0, &t1), &t2), &y) in c0.iter().zip(c1).zip(c2).zip(y_b.as_slice()) {
        a0 += t0 * y;
        a1 += t1 * y;
        a2 += t2 * y;
        sq += y * y;
    }
    (Vector3::new(a0, a1, a2), sq)
}

/// `max |ϑ̂_b|` (exact; the controller keeps an upper bound of it between steps).
#[inline]
pub fn amax<T: Real, const NB: usize>(theta_b: &SMatrix<T, NB, 3>) -> T {
    theta_b
        .as_slice()
        .iter()
        .fold(T::zero(), |m, x| if x.abs() > m { x.abs() } else { m })
}

/// One adaptation step: advances `theta_a_hat` and `s_hat` to the end of the interval, in
/// place, and returns the update of ϑ̂_b for the caller to apply ([`RankOne::apply`])
/// once it has accepted the step.
#[inline]
pub fn update<T: Real>(
    realisation: Realisation,
    gains: &AdaptGains<'_, T>,
    theta_a_hat: &mut SMatrix<T, 6, 3>,
    s_hat: &mut Vector3<T>,
    sig: &Signals<T>,
) -> RankOne<T> {
    let b = match realisation {
        Realisation::ForwardEuler => forward_euler(gains, theta_a_hat, s_hat, sig),
        Realisation::Implicit => implicit(gains, theta_a_hat, s_hat, sig),
    };
    if let Some((lo, hi)) = gains.bounds {
        project(theta_a_hat, lo, hi);
    }
    b
}

/// Euclidean projection onto the box `[lo, hi]` (entry by entry). It never moves ϑ̂_a
/// away from a ϑ_a inside the box, `‖ϑ̂⁺ − ϑ_a‖ ≤ ‖ϑ̂ − ϑ_a‖`, so the Lyapunov decrease of
/// (45) is kept; with the structural entries bounded away from zero and the others held at
/// 0 it keeps `det(Y_aᵀ ϑ̂_a) ≥ (3√3/2) l · 3 min(lo)³ > 0` (`docs/derivation.md` §9).
#[inline]
pub fn project<T: Real>(
    theta: &mut SMatrix<T, 6, 3>,
    lo: &SMatrix<T, 6, 3>,
    hi: &SMatrix<T, 6, 3>,
) {
    // Over the column-major slices, not nalgebra's matrix iterators (a stride-aware loop
    // of about 30 instructions an entry at opt-level "s"): the same entries in the same
    // order.
    let bounds = lo.as_slice().iter().zip(hi.as_slice());
    for (x, (&l, &h)) in theta.as_mut_slice().iter_mut().zip(bounds) {
        if *x < l {
            *x = l;
        } else if *x > h {
            *x = h;
        }
    }
}

/// `Θ ← (Θ + hγ₁ (a pᵀ + σ₁ ϑ_c)) · scale` for the 6×3 ϑ̂_a, entry by entry.
#[inline]
fn rank_one_a<T: Real>(
    theta: &mut SMatrix<T, 6, 3>,
    a: &[T; 6],
    p: &Vector3<T>,
    hg: T,
    scale: T,
    centre: Option<(&SMatrix<T, 6, 3>, T)>,
) {
    if let Some((centre, sigma_1)) = centre {
        let k = hg * sigma_1;
        for (x, &c) in theta.as_mut_slice().iter_mut().zip(centre.as_slice()) {
            *x += k * c;
        }
    }
    for (col, &pj) in theta.as_mut_slice().chunks_exact_mut(6).zip(p.as_slice()) {
        let hp = hg * pj;
        for (x, &ai) in col.iter_mut().zip(a.iter()) {
            *x = (*x + ai * hp) * scale;
        }
    }
}

/// `Θ u` for the 6×3 ϑ̂_a, a 6-vector.
#[inline]
fn times_u<T: Real>(theta: &SMatrix<T, 6, 3>, u: &Vector3<T>) -> [T; 6] {
    let mut z = [T::zero(); 6];
    for (col, &uj) in theta.as_slice().chunks_exact(6).zip(u.as_slice()) {
        for (zi, &x) in z.iter_mut().zip(col.iter()) {
            *zi += x * uj;
        }
    }
    z
}

/// The tracking-error terms' weights: the adaptive share `ϱ u_a` of the ϑ̂_a term and the
/// factor 1 of the ϑ̂_b term, or zero for both when the step adapts on the prediction error
/// alone ([`AdaptGains::tracking`]). With them, `q + γ₂ u` and `1 + γ₂` are the same bits
/// as without this indirection.
#[inline(always)]
fn tracking_terms<T: Real>(k: &AdaptGains<'_, T>, sig: &Signals<T>) -> (Vector3<T>, T) {
    if k.tracking {
        (sig.q_u_a, T::one())
    } else {
        (Vector3::zeros(), T::zero())
    }
}

#[inline(never)]
fn forward_euler<T: Real>(
    k: &AdaptGains<'_, T>,
    theta_a_hat: &mut SMatrix<T, 6, 3>,
    s_hat: &mut Vector3<T>,
    sig: &Signals<T>,
) -> RankOne<T> {
    let h = sig.dt;
    let s_tilde = sig.s - *s_hat;
    let gs = sig.g_inv.component_mul(&sig.s);
    let gst = sig.g_inv.component_mul(&s_tilde);
    // All right-hand sides at the old estimates.
    let pred = sig.y_a_t.mul_vec(&times_u(theta_a_hat, &sig.u)) + sig.fls + sig.psi;
    *s_hat += (sig.g_inv.component_mul(&pred) + s_tilde * k.beta) * h;
    // ϑ̂_a += hγ₁ [Y_a G⁻¹s (ϱu_a)ᵀ + γ₂ Y_a G⁻¹s̃ uᵀ − σ₁ (ϑ̂_a − ϑ_c)], entry by entry.
    let gh = k.gamma_1 * h;
    let leak = T::one() - gh * k.sigma_1;
    let (a, a_t) = (sig.y_a_t.tr_mul_vec(&gs), sig.y_a_t.tr_mul_vec(&gst));
    let cols = theta_a_hat.as_mut_slice().chunks_exact_mut(6);
    let (q_u_a, tau) = tracking_terms(k, sig);
    for ((col, &qj), &uj) in cols.zip(q_u_a.iter()).zip(sig.u.iter()) {
        let (hq, hu) = (gh * qj, gh * k.gamma_2 * uj);
        for ((x, &ai), &ati) in col.iter_mut().zip(a.iter()).zip(a_t.iter()) {
            *x = *x * leak + ai * hq + ati * hu;
        }
    }
    if let Some(centre) = k.centre {
        let ghs = gh * k.sigma_1;
        for (x, &c) in theta_a_hat.iter_mut().zip(centre.iter()) {
            *x += ghs * c;
        }
    }
    RankOne {
        scale: leak,
        w: (gs * tau + gst * k.gamma_2) * gh,
    }
}

/// Backward Euler of the composite subsystem (derivation in `docs/derivation.md` §5).
///
/// With `c = 1/(1 + hγ₁σ₁)` and `κ = c h γ₁ γ₂`:
///
/// ```text
/// ϑ̄_a = c [ϑ̂_a + hγ₁ (Y_a G⁻¹s (ϱu_a)ᵀ + γ₂ Y_a G⁻¹s uᵀ + σ₁ ϑ_c)]   (explicit parts)
/// ϑ̄_b = c [ϑ̂_b + hγ₁ (1 + γ₂) Y_b (G⁻¹s)ᵀ]
/// ϑ̂_a⁺ = ϑ̄_a − κ Y_a G⁻¹ŝ⁺ uᵀ,   ϑ̂_b⁺ = ϑ̄_b − κ Y_b (G⁻¹ŝ⁺)ᵀ
/// [(1 + hβ) I + hκ G⁻¹ D G⁻¹] ŝ⁺ = ŝ + h [G⁻¹ (Y_aᵀϑ̄_a u + ϑ̄_bᵀY_b + ψ) + β s]
/// D = |u|² Y_aᵀY_a + |Y_b|² I = diag(3/2 |u|² + |Y_b|², 3/2 |u|² + |Y_b|², 3 l² |u|² + |Y_b|²)
/// ```
///
/// `Y_aᵀY_a = diag(3/2, 3/2, 3l²)` for every θ ([`YaT::gram_diagonal`]), so the system is
/// diagonal. ϑ̂_b enters through `ϑ̄_bᵀY_b = c (ϑ̂_bᵀY_b + hγ₁(1 + γ₂)|Y_b|² G⁻¹s)` and
/// leaves as `ϑ̂_b⁺ = c ϑ̂_b + Y_b wᵀ` with `w = c hγ₁(1 + γ₂) G⁻¹s − κ G⁻¹ŝ⁺`.
#[inline(never)]
fn implicit<T: Real>(
    k: &AdaptGains<'_, T>,
    theta_a_hat: &mut SMatrix<T, 6, 3>,
    s_hat: &mut Vector3<T>,
    sig: &Signals<T>,
) -> RankOne<T> {
    let h = sig.dt;
    let one = T::one();
    let hg = h * k.gamma_1;
    let leak = one / (one + hg * k.sigma_1);
    let kappa = leak * hg * k.gamma_2;
    let gs = zip3(&sig.g_inv, &sig.s, |g, s| g * s);
    // ϑ̂_a ← ϑ̄_a, in place (it is the caller's copy).
    let gamma_2 = k.gamma_2;
    let (q_u_a, tau) = tracking_terms(k, sig);
    let p = zip3(&q_u_a, &sig.u, |q, u| q + u * gamma_2);
    let centre = k.centre.map(|c| (c, k.sigma_1));
    rank_one_a(
        theta_a_hat,
        &sig.y_a_t.tr_mul_vec(&gs),
        &p,
        hg,
        leak,
        centre,
    );
    // The diagonal solve, axis by axis (one loop, not one per vector operation: at
    // opt-level "s" each of those is a loop of its own).
    let cw = leak * hg * (tau + k.gamma_2);
    let ya_u = sig.y_a_t.mul_vec(&times_u(theta_a_hat, &sig.u));
    let d0 = norm_sq3(&sig.u);
    let gram = sig.y_a_t.gram_diagonal();
    let (one_hb, hk) = (one + h * k.beta, h * kappa);
    let (mut w_bar, mut s_new, mut gsh) = (gs, gs, gs);
    for i in 0..3 {
        let gi = sig.g_inv[i];
        w_bar[i] = gs[i] * cw;
        let fls_bar = sig.fls[i] * leak + w_bar[i] * sig.y_b_sq;
        let pred_bar = ya_u[i] + fls_bar + sig.psi[i];
        let rhs = s_hat[i] + (gi * pred_bar + sig.s[i] * k.beta) * h;
        let d = gram[i] * d0 + sig.y_b_sq;
        let diag_a = one_hb + gi * gi * d * hk;
        s_new[i] = rhs / diag_a;
        gsh[i] = gi * s_new[i];
    }
    // ϑ̂_a⁺ = ϑ̄_a − κ Y_a G⁻¹ŝ⁺ uᵀ.
    let b = sig.y_a_t.tr_mul_vec(&gsh);
    for (col, &uj) in theta_a_hat
        .as_mut_slice()
        .chunks_exact_mut(6)
        .zip(sig.u.as_slice())
    {
        let ku = kappa * uj;
        for (x, &bi) in col.iter_mut().zip(b.iter()) {
            *x -= bi * ku;
        }
    }
    *s_hat = s_new;
    RankOne {
        scale: leak,
        w: zip3(&w_bar, &gsh, |w, g| w - g * kappa),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn setup() -> (
        AdaptGains<'static, f64>,
        Estimates<f64, 4>,
        SMatrix<f64, 3, 6>,
        SVector<f64, 4>,
    ) {
        let gains = AdaptGains {
            tracking: true,
            gamma_1: 1.3,
            gamma_2: 0.7,
            sigma_1: 0.1,
            beta: 1.0,
            centre: None,
            bounds: None,
        };
        let mut est = Estimates {
            theta_a_hat: SMatrix::<f64, 6, 3>::from_fn(|i, j| 0.1 * (i as f64) - 0.05 * j as f64),
            theta_b_hat: SMatrix::<f64, 4, 3>::from_fn(|i, j| 0.2 * (j as f64) - 0.1 * i as f64),
            s_hat: Vector3::new(0.1, -0.2, 0.3),
        };
        est.theta_a_hat[(2, 1)] = 0.8;
        let y = crate::kinematics::y_a_transpose(0.7, L);
        let yb = SVector::<f64, 4>::new(0.1, 0.4, 0.3, 0.2);
        (gains, est, y, yb)
    }

    /// The measured signals of one interval, without the FLS terms.
    #[derive(Clone, Copy)]
    struct Base {
        dt: f64,
        g_inv: Vector3<f64>,
        s: Vector3<f64>,
        psi: Vector3<f64>,
        u: Vector3<f64>,
        q_u_a: Vector3<f64>,
    }

    const L: f64 = 0.4;

    fn base() -> Base {
        Base {
            dt: 0.01,
            g_inv: Vector3::new(3.0, 20.0, 7.0),
            s: Vector3::new(0.4, -0.3, 0.2),
            psi: Vector3::new(0.05, 0.1, -0.2),
            u: Vector3::new(4.0, -12.0, 6.0),
            q_u_a: Vector3::new(1.0, -2.0, 0.5),
        }
    }

    /// The sparse `Y_aᵀ` of a dense one made by `kinematics::y_a_transpose`.
    fn ya(y: &SMatrix<f64, 3, 6>) -> YaT<f64> {
        YaT {
            sin: [-y[(0, 0)], -y[(0, 1)], -y[(0, 2)]],
            cos: [y[(1, 0)], y[(1, 1)], y[(1, 2)]],
            l: y[(2, 3)],
        }
    }

    /// One whole update of the estimates, as the controller runs it: the FLS output at the
    /// old weights, the small update, then the rank-one update of ϑ̂_b.
    fn full_step(
        r: Realisation,
        k: &AdaptGains<'_, f64>,
        est: &mut Estimates<f64, 4>,
        y: &SMatrix<f64, 3, 6>,
        yb: &SVector<f64, 4>,
        b: &Base,
    ) {
        let (fls, y_b_sq) = fls_output(&est.theta_b_hat, yb);
        assert_relative_eq!(y_b_sq, yb.norm_squared(), epsilon = 1e-15);
        let sig = Signals {
            dt: b.dt,
            g_inv: b.g_inv,
            s: b.s,
            psi: b.psi,
            y_a_t: ya(y),
            fls,
            y_b_sq,
            u: b.u,
            q_u_a: b.q_u_a,
        };
        let rank_one = update(r, k, &mut est.theta_a_hat, &mut est.s_hat, &sig);
        // The closed-form FLS output is the product at the new weights.
        let closed = rank_one.fls_output(&fls, sig.y_b_sq);
        rank_one.apply(&mut est.theta_b_hat, yb);
        assert_relative_eq!(
            closed,
            est.theta_b_hat.tr_mul(yb),
            epsilon = 1e-12,
            max_relative = 1e-12
        );
    }

    /// `Y_aᵀY_a = diag(3/2, 3/2, 3l²)` for every heading, which the implicit solve uses.
    #[test]
    fn y_a_gram_matrix_is_diagonal_for_every_heading() {
        for i in 0..64 {
            let theta = -7.0 + 0.23 * i as f64;
            let y = crate::kinematics::y_a_transpose(theta, L);
            let gram = y * y.transpose();
            let want = nalgebra::Matrix3::from_diagonal(&Vector3::new(1.5, 1.5, 3.0 * L * L));
            assert_relative_eq!(gram, want, epsilon = 1e-14);
        }
    }

    /// `est + h f(at)`: one Euler step from `est` with the dense right-hand sides of (35)
    /// and (37) evaluated at the estimates `at` (the centre of the σ-modification is
    /// `k.centre`, else 0).
    fn euler_from(
        k: &AdaptGains<'_, f64>,
        est: &Estimates<f64, 4>,
        at: &Estimates<f64, 4>,
        y: &SMatrix<f64, 3, 6>,
        yb: &SVector<f64, 4>,
        b: &Base,
    ) -> Estimates<f64, 4> {
        let s_tilde = b.s - at.s_hat;
        let gs = b.g_inv.component_mul(&b.s);
        let gst = b.g_inv.component_mul(&s_tilde);
        let y_a = y.transpose();
        let pred = y * (at.theta_a_hat * b.u) + at.theta_b_hat.tr_mul(yb) + b.psi;
        let c0 = k.centre.copied().unwrap_or_else(SMatrix::zeros);
        let da = (y_a * gs) * b.q_u_a.transpose() + (y_a * gst) * b.u.transpose() * k.gamma_2
            - (at.theta_a_hat - c0) * k.sigma_1;
        let db = yb * (gs + gst * k.gamma_2).transpose() - at.theta_b_hat * k.sigma_1;
        Estimates {
            s_hat: est.s_hat + (b.g_inv.component_mul(&pred) + s_tilde * k.beta) * b.dt,
            theta_a_hat: est.theta_a_hat + da * k.gamma_1 * b.dt,
            theta_b_hat: est.theta_b_hat + db * k.gamma_1 * b.dt,
        }
    }

    fn assert_estimates_eq(a: &Estimates<f64, 4>, b: &Estimates<f64, 4>) {
        assert_relative_eq!(a.s_hat, b.s_hat, epsilon = 1e-12);
        assert_relative_eq!(a.theta_a_hat, b.theta_a_hat, epsilon = 1e-12);
        assert_relative_eq!(a.theta_b_hat, b.theta_b_hat, epsilon = 1e-12);
    }

    /// The closed-form solve must satisfy the backward-Euler equations it claims to solve:
    /// `x⁺ = x + h f(x⁺)` (the composite and σ terms at the new estimates).
    #[test]
    fn implicit_step_satisfies_backward_euler_equations() {
        let (k, est, y, yb) = setup();
        let sig = base();
        let mut n = est;
        full_step(Realisation::Implicit, &k, &mut n, &y, &yb, &sig);
        assert_estimates_eq(&n, &euler_from(&k, &est, &n, &y, &yb, &sig));
    }

    /// Forward Euler is `x⁺ = x + h f(x)` with every right-hand side at the old estimates
    /// (the dense formulas of (35) and (37)), with and without a centre.
    #[test]
    fn forward_euler_step_is_the_explicit_formula() {
        let (mut k, est, y, yb) = setup();
        let centre = SMatrix::<f64, 6, 3>::from_fn(|i, j| 0.3 + 0.1 * i as f64 - 0.2 * j as f64);
        for with_centre in [false, true] {
            k.centre = with_centre.then_some(&centre);
            let b = base();
            let mut n = est;
            full_step(Realisation::ForwardEuler, &k, &mut n, &y, &yb, &b);
            assert_estimates_eq(&n, &euler_from(&k, &est, &est, &y, &yb, &b));
        }
    }

    /// With the σ-modification centred on a prior, the closed form still solves the
    /// backward-Euler equations, now with `−σ₁(ϑ̂_a⁺ − ϑ_c)`.
    #[test]
    fn implicit_step_with_a_centre_satisfies_backward_euler_equations() {
        let (mut k, est, y, yb) = setup();
        let centre = SMatrix::<f64, 6, 3>::from_fn(|i, j| 0.3 + 0.1 * i as f64 - 0.2 * j as f64);
        k.centre = Some(&centre);
        let sig = base();
        let mut n = est;
        full_step(Realisation::Implicit, &k, &mut n, &y, &yb, &sig);
        assert_estimates_eq(&n, &euler_from(&k, &est, &n, &y, &yb, &sig));
        // Without excitation the estimate decays to the centre, not to zero.
        let mut e = est;
        let quiet = Base {
            s: Vector3::zeros(),
            u: Vector3::zeros(),
            q_u_a: Vector3::zeros(),
            dt: 0.1,
            ..sig
        };
        for _ in 0..2000 {
            full_step(Realisation::Implicit, &k, &mut e, &y, &yb, &quiet);
        }
        assert_relative_eq!(e.theta_a_hat, centre, epsilon = 1e-6);
    }

    /// Projection onto the box never moves the estimate away from a point inside it.
    #[test]
    fn projection_is_non_expansive_toward_points_in_the_box() {
        let lo = SMatrix::<f64, 6, 3>::repeat(-0.5);
        let hi = SMatrix::<f64, 6, 3>::repeat(0.7);
        let inside = SMatrix::<f64, 6, 3>::from_fn(|i, j| 0.1 * i as f64 - 0.2 * j as f64);
        let mut rng = crate::rng::SplitMix64::new(9);
        for _ in 0..1000 {
            let x = SMatrix::<f64, 6, 3>::from_fn(|_, _| rng.uniform(-3.0, 3.0));
            let mut y = x;
            project(&mut y, &lo, &hi);
            assert!(y.iter().all(|v| (-0.5..=0.7).contains(v)));
            assert!((y - inside).norm() <= (x - inside).norm() + 1e-15);
        }
    }

    /// The stiff composite loop: forward Euler blows up, backward Euler contracts.
    #[test]
    fn implicit_is_stable_where_forward_euler_diverges() {
        let (k, est0, y, yb) = setup();
        let run = |r: Realisation| {
            let mut est = est0;
            let sig = Base {
                dt: 1e-3,
                g_inv: Vector3::new(20.0, 20.0, 20.0),
                s: Vector3::zeros(),
                psi: Vector3::zeros(),
                u: Vector3::new(12.0, -12.0, 12.0),
                q_u_a: Vector3::zeros(),
            };
            for _ in 0..2000 {
                if est.theta_b_hat.norm().is_nan() || est.theta_b_hat.norm() >= 1e9 {
                    break;
                }
                full_step(r, &k, &mut est, &y, &yb, &sig);
            }
            est.s_hat.norm() + est.theta_a_hat.norm() + est.theta_b_hat.norm()
        };
        let fe = run(Realisation::ForwardEuler);
        let be = run(Realisation::Implicit);
        assert!(
            fe.is_nan() || fe > 1e6,
            "forward Euler stayed bounded: {fe}"
        );
        let start = est0.s_hat.norm() + est0.theta_a_hat.norm() + est0.theta_b_hat.norm();
        assert!(be.is_finite() && be < start, "{be} vs {start}");
    }

    /// The rank-one bound: every updated entry stays at or below it, and so is finite
    /// whenever the bound is below half the largest finite value, in f64 and f32.
    #[test]
    fn rank_one_bound_covers_every_updated_entry() {
        let mut rng = crate::rng::SplitMix64::new(17);
        for _ in 0..2000 {
            let mag = 10f64.powf(rng.uniform(-3.0, 307.5));
            let theta = SMatrix::<f64, 4, 3>::from_fn(|_, _| rng.uniform(-mag, mag));
            let yb = SVector::<f64, 4>::from_fn(|_, _| {
                rng.uniform(-1.0, 1.0) * 10f64.powf(rng.uniform(-5.0, 3.0))
            });
            let wmag = 10f64.powf(rng.uniform(-5.0, 307.0));
            let b = RankOne {
                scale: rng.uniform(0.0, 1.0),
                w: Vector3::from_fn(|_, _| rng.uniform(-wmag, wmag)),
            };
            let bound = b.bound(amax(&theta), yb.norm());
            let mut t = theta;
            b.apply(&mut t, &yb);
            if bound < crate::scalar::half_max::<f64>() {
                assert!(t.iter().all(|x| x.is_finite()), "{bound} {t:?}");
                assert!(amax(&t) <= bound, "{} > {bound}", amax(&t));
            }
            // f32: the same, with the f32 rounding.
            let t32: SMatrix<f32, 4, 3> = theta.map(|x| (x * 1e-270) as f32);
            let b32 = RankOne {
                scale: b.scale as f32,
                w: b.w.map(|x| (x * 1e-270) as f32),
            };
            let y32: SVector<f32, 4> = yb.map(|x| x as f32);
            let bound32 = b32.bound(amax(&t32), y32.norm());
            let mut u32_ = t32;
            b32.apply(&mut u32_, &y32);
            if bound32 < crate::scalar::half_max::<f32>() {
                assert!(u32_.iter().all(|x| x.is_finite()));
                assert!(amax(&u32_) <= bound32);
            }
        }
    }
}
