//! Fuzzy logic system, eqs (1)–(4): singleton fuzzifier, Gaussian memberships, product
//! inference and centre-average defuzzifier. The output is `y = θᵀ φ(x)` with the
//! normalised fuzzy basis vector φ of eq (3); the controller calls it `Y_b` (eq 25).
//!
//! The rule bases offered here are complete grids (every combination of one term per
//! input is a rule). For a grid, the normalised basis of eq (3) factorises:
//! `φ_{k,l}(x₁, x₂) = μ_k(x₁)/Σμ · ν_l(x₂)/Σν`, so the basis costs one exponential per
//! membership, not per rule. On a uniformly spaced grid such as (48) the memberships of
//! one input follow from a single exponential ([`MembershipSet::prepare`]).
//!
//! The membership grid is data ([`MembershipSet`]): users can configure their own.
//! [`PerAxisFls::paper`] gives Section 4's memberships (47)–(48).

use crate::error::ParamError;
use crate::scalar::{c, Real};
use nalgebra::{SVector, Vector3};

/// Gaussian memberships of one input, eq (48): `μ_k(x) = exp(−((x − c_k)/σ_k)²)`.
///
/// `K` is the number of linguistic terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MembershipSet<T, const K: usize> {
    /// Centres `c_k`.
    pub centres: [T; K],
    /// Widths `σ_k` (> 0).
    pub widths: [T; K],
}

impl<T: Real, const K: usize> MembershipSet<T, K> {
    /// Evenly spaced centres `c_k = first + k·step` with one common width.
    pub fn uniform(first: T, step: T, width: T) -> Self {
        let mut centres = [first; K];
        let mut k = T::zero();
        for ck in centres.iter_mut() {
            *ck = first + k * step;
            k += T::one();
        }
        Self {
            centres,
            widths: [width; K],
        }
    }

    /// Normalised memberships `μ_k(x) / Σ_j μ_j(x)`.
    ///
    /// The result stays finite and sums to 1 however far `x` lies outside the region,
    /// where every raw membership underflows to 0 (the nearest centre takes the weight).
    /// A uniform grid is evaluated with one `exp` per input (`prepare`); any other
    /// grid with one per membership, by log-sum-exp.
    #[inline]
    pub fn normalised(&self, x: T) -> [T; K] {
        self.prepare().eval(x)
    }

    /// The set ready for evaluation: the constants of a uniform grid (computed here, once
    /// for all the inputs that share the set), or the general data.
    ///
    /// The grid counts as uniform when all widths are equal to `σ = widths[0]`, the
    /// spacing `Δ = (c_{K−1} − c_0)/(K − 1)` is positive and every centre lies within
    /// `4 ε σ` of `c_0 + kΔ` (ε the scalar's machine epsilon): then using `c_0 + kΔ` moves
    /// each `(x − c_k)/σ` by at most 4 ε, less than the rounding of the general path.
    /// `uniform(first, step, width)` grids with `step > 0`, and Section 4's, qualify.
    #[inline]
    pub(crate) fn prepare(&self) -> Prepared<'_, T, K> {
        self.with(&self.grid())
    }

    /// The set's evaluation constants (`prepare`'s test): [`Grid::Uniform`] with
    /// the constants of a uniform grid, else [`Grid::General`]. Computed once when a
    /// controller is built ([`FuzzyBasis::grids`]), not at every step.
    pub fn grid(&self) -> Grid<T> {
        match UniformGrid::detect(self) {
            Some(g) => Grid::Uniform(g),
            None => Grid::General,
        }
    }

    /// The set ready for evaluation with `grid`, which must be [`Self::grid`] of this set
    /// (or [`Grid::General`], always valid).
    #[inline]
    pub(crate) fn with(&self, grid: &Grid<T>) -> Prepared<'_, T, K> {
        match grid {
            Grid::Uniform(g) => Prepared::Uniform(*g),
            Grid::General => Prepared::General(self),
        }
    }

    /// The general path: any centres and widths. Exponents are shifted by their maximum
    /// (log-sum-exp), so the largest term is `exp(0) = 1` and nothing overflows.
    ///
    /// Out of line: Section 4's grids never take it, and inlined it would cost flash
    /// once per membership set of every basis.
    #[inline(never)]
    fn normalised_general(&self, x: T) -> [T; K] {
        let mut z = [T::zero(); K];
        for (k, zk) in z.iter_mut().enumerate() {
            let d = (x - self.centres[k]) / self.widths[k];
            *zk = -(d * d);
        }
        let mut zmax = z.first().copied().unwrap_or_else(T::zero);
        for &zk in z.iter() {
            if zk > zmax {
                zmax = zk;
            }
        }
        if !zmax.is_finite() {
            // Every squared distance overflowed (|x| beyond ~1e154 σ): the nearest
            // centre takes all the weight, as it would in the limit.
            let mut best = 0;
            for k in 1..K {
                if (x - self.centres[k]).abs() < (x - self.centres[best]).abs() {
                    best = k;
                }
            }
            let mut one_hot = [T::zero(); K];
            if let Some(b) = one_hot.get_mut(best) {
                *b = T::one();
            }
            return one_hot;
        }
        let mut sum = T::zero();
        for zk in z.iter_mut() {
            *zk = (*zk - zmax).exp();
            sum += *zk;
        }
        // sum >= 1: the largest term is exp(0).
        let inv = T::one() / sum;
        for zk in z.iter_mut() {
            *zk *= inv;
        }
        z
    }

    /// Checks that centres are finite and at most 1e6 in magnitude, and widths in
    /// `[1e-6, 1e6]` ([`crate::params::PARAM_LIMIT`]).
    pub fn validate(&self, centres: &'static str, widths: &'static str) -> Result<(), ParamError> {
        let limit = c::<T>(crate::params::PARAM_LIMIT);
        if K == 0 {
            return Err(ParamError::new(centres, "needs at least one membership"));
        }
        for k in 0..K {
            let ck = self.centres[k];
            if !ck.is_finite() || ck.abs() > limit {
                return Err(ParamError::new(
                    centres,
                    "must be finite and at most 1e6 in magnitude",
                ));
            }
            let w = self.widths[k];
            if !w.is_finite() || w < T::one() / limit || w > limit {
                return Err(ParamError::new(widths, "must lie in [1e-6, 1e6]"));
            }
        }
        Ok(())
    }
}

/// Grids with `δ² = (Δ/σ)²` above this (memberships narrower than a ninth of their
/// spacing) take the general path: [`UniformGrid::eval`] divides `exp(−δ²)` by `e`, and
/// both must stay normal numbers (`exp(−80) ≈ 1.8·10⁻³⁵` is still a normal `f32`).
const DELTA_SQ_MAX: f64 = 80.0;

/// The constants of a uniform grid `c_k = c_0 + kΔ`, common width `σ`, `δ = Δ/σ`.
///
/// With `j` the centre nearest to `x` (clamped to the grid) and `v = (x − c_j)/σ`,
/// `μ_{j+m}(x)/μ_j(x) = exp(2mδv − m²δ²)`: every membership follows from one
/// exponential `e = exp(−2δ|v|)` and the constant `a = exp(−δ²)` by the recurrence
/// `t_m = t_{m−1} r_m`, `r_{m+1} = r_m a²`, starting from `r_1 = e·a` on the side away
/// from `x` and `r_1 = a/e` on its side (`= exp(2δ|v| − δ²) ≤ 1`, as `|v| ≤ δ/2` there).
/// Every factor is at most 1, so nothing overflows; far outside the grid `e` underflows
/// to 0 and the nearest end takes all the weight, as on the general path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniformGrid<T> {
    c0: T,
    inv_spacing: T,
    delta: T,
    a: T,
    a_sq: T,
}

impl<T: Real> UniformGrid<T> {
    /// The grid constants if `set` is uniform (see [`MembershipSet::prepare`]).
    #[inline]
    fn detect<const K: usize>(set: &MembershipSet<T, K>) -> Option<Self> {
        if K < 2 {
            return None;
        }
        let (c0, sigma) = (set.centres[0], set.widths[0]);
        let spacing = (set.centres[K - 1] - c0) / c::<T>((K - 1) as f64);
        if !spacing.is_finite() || spacing <= T::zero() {
            return None;
        }
        let tol = c::<T>(4.0) * T::default_epsilon() * sigma;
        let mut ok = true;
        let mut nominal = c0;
        for k in 0..K {
            ok &= set.widths[k] == sigma;
            ok &= (set.centres[k] - nominal).abs() <= tol;
            nominal += spacing;
        }
        if !ok {
            return None;
        }
        let inv_sigma = T::one() / sigma;
        let delta = spacing * inv_sigma;
        let delta_sq = delta * delta;
        if delta_sq > c(DELTA_SQ_MAX) {
            return None;
        }
        let a = (-delta_sq).exp();
        Some(Self {
            c0,
            inv_spacing: T::one() / spacing,
            delta,
            a,
            a_sq: a * a,
        })
    }

    /// Normalised memberships at `x`.
    #[inline]
    fn eval<const K: usize>(&self, x: T) -> [T; K] {
        let one = T::one();
        let half = c::<T>(0.5);
        // Position in grid steps; j = the nearest centre, clamped to [0, K − 1] (the
        // number of midpoints at or below `pos`; NaN passes none).
        let pos = (x - self.c0) * self.inv_spacing;
        let mut j = 0;
        let mut jf = T::zero();
        let mut midpoint = half;
        for _ in 1..K {
            let above = pos >= midpoint;
            j += above as usize;
            jf += if above { one } else { T::zero() };
            midpoint += one;
        }
        let v = (pos - jf) * self.delta;
        let two_dv = (v + v).abs() * self.delta;
        let mut e = (-two_dv).exp();
        if !e.is_finite() {
            // NaN x (e is at most 1 otherwise): the first centre takes the weight, as on
            // the general path.
            e = T::zero();
        }
        let away = e * self.a;
        // On x's side. Only used where that side has a centre, i.e. |v| ≤ δ/2 and
        // e ≥ a > 0 (on the other side of an end centre it may be inf or NaN, unused).
        let toward = self.a / e;
        let (r_up, r_down) = if v >= T::zero() {
            (toward, away)
        } else {
            (away, toward)
        };
        // Every entry is written below (the nearest centre, then each side); ones, not
        // zeros, so that the initialisation is a few stores and no `memclr` call.
        let mut mu = [one; K];
        let mut sum = one;
        let (below, from_j) = mu.split_at_mut(j.min(K));
        if let Some((mu_j, above)) = from_j.split_first_mut() {
            *mu_j = one;
            let (mut t, mut r) = (one, r_up);
            for m in above {
                t *= r;
                r *= self.a_sq;
                *m = t;
                sum += t;
            }
        }
        let (mut t, mut r) = (one, r_down);
        for m in below.iter_mut().rev() {
            t *= r;
            r *= self.a_sq;
            *m = t;
            sum += t;
        }
        // sum >= 1: the nearest centre's term is 1.
        let inv = one / sum;
        for m in mu.iter_mut() {
            *m *= inv;
        }
        mu
    }
}

/// How a [`MembershipSet`] is evaluated ([`MembershipSet::grid`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Grid<T> {
    /// A uniform grid, with its constants: one `exp` per input.
    Uniform(UniformGrid<T>),
    /// Any other grid: one `exp` per membership (log-sum-exp).
    General,
}

/// A [`MembershipSet`] ready for evaluation.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Prepared<'a, T, const K: usize> {
    /// A uniform grid: one `exp` per input.
    Uniform(UniformGrid<T>),
    /// Any other grid: one `exp` per membership.
    General(&'a MembershipSet<T, K>),
}

impl<T: Real, const K: usize> Prepared<'_, T, K> {
    /// Normalised memberships at `x`.
    #[inline]
    pub(crate) fn eval(&self, x: T) -> [T; K] {
        match self {
            Prepared::Uniform(g) => g.eval(x),
            Prepared::General(set) => set.normalised_general(x),
        }
    }
}

/// A fuzzy basis `Y_b(ζ, ζ̇) ∈ R^NB` (eq 25), evaluated on the robot's pose and velocity.
pub trait FuzzyBasis<T: Real, const NB: usize> {
    /// Writes the basis vector for pose `xi` and velocity `xi_dot` into `out`.
    fn basis_into(&self, xi: &Vector3<T>, xi_dot: &Vector3<T>, out: &mut SVector<T, NB>);

    /// What the basis derives from its memberships once: the grids of its pose and
    /// velocity sets ([`MembershipSet::grid`]). A controller computes them when it is
    /// built and passes them to [`Self::basis_with`] at every step. The default derives
    /// nothing.
    fn grids(&self) -> [Grid<T>; 2] {
        [Grid::General, Grid::General]
    }

    /// [`Self::basis_into`] with the grids of [`Self::grids`] (the default ignores them).
    #[inline]
    fn basis_with(
        &self,
        grids: &[Grid<T>; 2],
        xi: &Vector3<T>,
        xi_dot: &Vector3<T>,
        out: &mut SVector<T, NB>,
    ) {
        let _ = grids;
        self.basis_into(xi, xi_dot, out);
    }

    /// Checks the membership data.
    fn validate(&self) -> Result<(), ParamError>;
}

/// Reading (a) of ERRATA item 9: one two-input FLS per axis `i` on `(ζ_i, ζ̇_i)`, with
/// `P·V` rules each (`IF ζ_i is A_k AND ζ̇_i is B_l`), stacked into one `Y_b` of length
/// `NB = 3·P·V` shared by the three outputs of η.
///
/// Layout: `Y_b[i·P·V + k·V + l] = φ_k(ζ_i) φ_l(ζ̇_i)`. Each axis block sums to 1, so
/// `Y_b` sums to 3. The same memberships serve every axis, as in (48).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerAxisFls<T, const P: usize, const V: usize> {
    /// Memberships of the pose inputs `ζ_p` (first line of eq 48).
    pub position: MembershipSet<T, P>,
    /// Memberships of the velocity inputs `ζ̇_p` (second line of eq 48).
    pub velocity: MembershipSet<T, V>,
}

impl<T: Real> PerAxisFls<T, 5, 3> {
    /// Section 4, eq (48): five pose terms centred at `0.3(k − 3)`, width 0.45, and three
    /// velocity terms centred at `0.5(l − 2)`, width 0.75 (covering the region (47)).
    pub fn paper() -> Self {
        Self {
            position: MembershipSet {
                centres: [c(-0.6), c(-0.3), c(0.0), c(0.3), c(0.6)],
                widths: [c(0.45); 5],
            },
            velocity: MembershipSet {
                centres: [c(-0.5), c(0.0), c(0.5)],
                widths: [c(0.75); 3],
            },
        }
    }
}

impl<T: Real, const P: usize, const V: usize, const NB: usize> FuzzyBasis<T, NB>
    for PerAxisFls<T, P, V>
{
    #[inline]
    fn basis_into(&self, xi: &Vector3<T>, xi_dot: &Vector3<T>, out: &mut SVector<T, NB>) {
        let grids = <Self as FuzzyBasis<T, NB>>::grids(self);
        self.basis_with(&grids, xi, xi_dot, out);
    }

    fn grids(&self) -> [Grid<T>; 2] {
        [self.position.grid(), self.velocity.grid()]
    }

    #[inline]
    fn basis_with(
        &self,
        grids: &[Grid<T>; 2],
        xi: &Vector3<T>,
        xi_dot: &Vector3<T>,
        out: &mut SVector<T, NB>,
    ) {
        const {
            assert!(
                NB == 3 * P * V && P > 0 && V > 0,
                "PerAxisFls needs P, V ≥ 1 and NB = 3·P·V"
            )
        };
        let (pos, vel) = (self.position.with(&grids[0]), self.velocity.with(&grids[1]));
        let axes = out
            .as_mut_slice()
            .chunks_exact_mut(P * V)
            .zip(xi.as_slice().iter().zip(xi_dot.as_slice()));
        for (block, (&x, &xd)) in axes {
            let mp = pos.eval(x);
            let mv = vel.eval(xd);
            for (row, &p) in block.chunks_exact_mut(V).zip(mp.iter()) {
                for (o, &v) in row.iter_mut().zip(mv.iter()) {
                    *o = p * v;
                }
            }
        }
    }

    fn validate(&self) -> Result<(), ParamError> {
        self.position
            .validate("fls_position_centres", "fls_position_widths")?;
        self.velocity
            .validate("fls_velocity_centres", "fls_velocity_widths")
    }
}

/// Reading (b) of ERRATA item 9: one FLS on all six inputs `(ζ₁, ζ₂, ζ₃, ζ̇₁, ζ̇₂, ζ̇₃)`
/// with the full rule grid, `NB = P³·V³` rules (3375 for Section 4's memberships).
///
/// Layout: mixed radix, `ζ₁`'s term varying slowest and `ζ̇₃`'s fastest. The basis sums to 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FullGridFls<T, const P: usize, const V: usize> {
    /// Memberships of each pose input.
    pub position: MembershipSet<T, P>,
    /// Memberships of each velocity input.
    pub velocity: MembershipSet<T, V>,
}

impl<T: Real> FullGridFls<T, 5, 3> {
    /// Section 4's memberships (48) on the full six-input grid.
    pub fn paper() -> Self {
        let a = PerAxisFls::<T, 5, 3>::paper();
        Self {
            position: a.position,
            velocity: a.velocity,
        }
    }
}

impl<T: Real, const P: usize, const V: usize, const NB: usize> FuzzyBasis<T, NB>
    for FullGridFls<T, P, V>
{
    fn basis_into(&self, xi: &Vector3<T>, xi_dot: &Vector3<T>, out: &mut SVector<T, NB>) {
        let grids = <Self as FuzzyBasis<T, NB>>::grids(self);
        self.basis_with(&grids, xi, xi_dot, out);
    }

    fn grids(&self) -> [Grid<T>; 2] {
        [self.position.grid(), self.velocity.grid()]
    }

    fn basis_with(
        &self,
        grids: &[Grid<T>; 2],
        xi: &Vector3<T>,
        xi_dot: &Vector3<T>,
        out: &mut SVector<T, NB>,
    ) {
        const { assert!(NB == P * P * P * V * V * V, "FullGridFls needs NB = P³·V³") };
        let (pos, vel) = (self.position.with(&grids[0]), self.velocity.with(&grids[1]));
        let p = [pos.eval(xi[0]), pos.eval(xi[1]), pos.eval(xi[2])];
        let v = [
            vel.eval(xi_dot[0]),
            vel.eval(xi_dot[1]),
            vel.eval(xi_dot[2]),
        ];
        let mut idx = 0;
        for &p1 in &p[0] {
            for &p2 in &p[1] {
                let p12 = p1 * p2;
                for &p3 in &p[2] {
                    let p123 = p12 * p3;
                    for &v1 in &v[0] {
                        for &v2 in &v[1] {
                            let q = p123 * v1 * v2;
                            for &v3 in &v[2] {
                                out[idx] = q * v3;
                                idx += 1;
                            }
                        }
                    }
                }
            }
        }
    }

    fn validate(&self) -> Result<(), ParamError> {
        self.position
            .validate("fls_position_centres", "fls_position_widths")?;
        self.velocity
            .validate("fls_velocity_centres", "fls_velocity_widths")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The grids computed once give the same basis as the ones derived at every call,
    /// for the paper's (uniform) and a non-uniform set, on both bases.
    #[test]
    fn basis_with_precomputed_grids_is_basis_into() {
        let mut uneven = PerAxisFls::<f64, 5, 3>::paper();
        uneven.position.centres[1] = -0.25;
        for fls in [PerAxisFls::<f64, 5, 3>::paper(), uneven] {
            let grids = <PerAxisFls<f64, 5, 3> as FuzzyBasis<f64, 45>>::grids(&fls);
            let full = FullGridFls {
                position: fls.position,
                velocity: fls.velocity,
            };
            let full_grids = <FullGridFls<f64, 5, 3> as FuzzyBasis<f64, 3375>>::grids(&full);
            assert_eq!(grids, full_grids);
            let mut rng = crate::rng::SplitMix64::new(11);
            for _ in 0..100 {
                let xi = Vector3::from_fn(|_, _| rng.uniform(-1.5, 1.5));
                let xd = Vector3::from_fn(|_, _| rng.uniform(-1.5, 1.5));
                let (mut a, mut b) = (SVector::<f64, 45>::zeros(), SVector::<f64, 45>::zeros());
                fls.basis_into(&xi, &xd, &mut a);
                fls.basis_with(&grids, &xi, &xd, &mut b);
                assert_eq!(a, b);
            }
        }
        assert!(matches!(
            PerAxisFls::<f64, 5, 3>::paper().position.grid(),
            Grid::Uniform(_)
        ));
        assert_eq!(uneven.position.grid(), Grid::General);
    }

    #[test]
    fn paper_grid_matches_eq_48() {
        let f = PerAxisFls::<f64, 5, 3>::paper();
        assert_eq!(f.position.centres, [-0.6, -0.3, 0.0, 0.3, 0.6]);
        assert_eq!(f.velocity.centres, [-0.5, 0.0, 0.5]);
        assert_eq!(f.position.widths, [0.45; 5]);
        assert_eq!(f.velocity.widths, [0.75; 3]);
    }

    #[test]
    fn hand_computed_case() {
        // x = 0.15 lies midway between the centres 0 and 0.3. Its distances to the five
        // centres are 0.75, 0.45, 0.15, 0.15, 0.45, so the raw memberships are
        // exp(-25/9), exp(-1), exp(-1/9), exp(-1/9), exp(-1).
        let f = PerAxisFls::<f64, 5, 3>::paper();
        let x: f64 = 0.15;
        let raw: [f64; 5] = [
            (-((x + 0.6) / 0.45).powi(2)).exp(),
            (-((x + 0.3) / 0.45).powi(2)).exp(),
            (-(x / 0.45).powi(2)).exp(),
            (-((x - 0.3) / 0.45).powi(2)).exp(),
            (-((x - 0.6) / 0.45).powi(2)).exp(),
        ];
        let sum: f64 = raw.iter().sum();
        let got = f.position.normalised(x);
        for k in 0..5 {
            assert_relative_eq!(got[k], raw[k] / sum, epsilon = 1e-15);
        }
        assert_relative_eq!(got[2], got[3], epsilon = 1e-15);
        // By hand: exp(-25/9) = 0.062177, exp(-1) = 0.367879, exp(-1/9) = 0.894839;
        // sum = 0.062177 + 2(0.367879) + 2(0.894839) = 2.587613.
        assert_relative_eq!(got[2], 0.894_839 / 2.587_613, epsilon = 1e-6);
    }

    #[test]
    fn partition_of_unity_and_far_outside() {
        let f = PerAxisFls::<f64, 5, 3>::paper();
        let mut y = SVector::<f64, 45>::zeros();
        for &(a, b) in &[
            (0.0, 0.0),
            (0.3, -0.2),
            (5.0, -40.0),
            (1e6, 1e9),
            (-1e12, 3.0),
        ] {
            let xi = Vector3::new(a, -a, 0.5 * a);
            let xd = Vector3::new(b, 0.1, -b);
            f.basis_into(&xi, &xd, &mut y);
            assert!(y.iter().all(|v| v.is_finite() && *v >= 0.0), "{y:?}");
            for i in 0..3 {
                let block: f64 = y.rows(15 * i, 15).sum();
                assert_relative_eq!(block, 1.0, epsilon = 1e-12);
            }
        }
        // Beyond the point where (x − c)/σ squared overflows: still a partition of unity.
        for x in [1e160, -1e300, f64::MAX] {
            let m = f.position.normalised(x);
            assert!(m.iter().all(|v| v.is_finite()));
            assert_relative_eq!(m.iter().sum::<f64>(), 1.0);
        }
        // Far outside, the nearest corner rule takes all the weight.
        f.basis_into(
            &Vector3::new(1e6, 1e6, 1e6),
            &Vector3::new(1e6, 1e6, 1e6),
            &mut y,
        );
        assert_relative_eq!(y[14], 1.0);
    }

    #[test]
    fn full_grid_sums_to_one_and_matches_per_axis_products() {
        let full = FullGridFls::<f64, 5, 3>::paper();
        let axis = PerAxisFls::<f64, 5, 3>::paper();
        let xi = Vector3::new(0.1, -0.4, 0.25);
        let xd = Vector3::new(0.05, 0.3, -0.2);
        let mut yf = SVector::<f64, 3375>::zeros();
        let mut ya = SVector::<f64, 45>::zeros();
        full.basis_into(&xi, &xd, &mut yf);
        axis.basis_into(&xi, &xd, &mut ya);
        assert_relative_eq!(yf.sum(), 1.0, epsilon = 1e-12);
        // Rule (k1,k2,k3,l1,l2,l3) = (2,0,4,1,2,0).
        let idx = (((2 * 25 + 4) * 3 + 1) * 3 + 2) * 3; // k1=2, k2=0, k3=4, l1=1, l2=2, l3=0
        let expect = (ya[2 * 3] + ya[2 * 3 + 1] + ya[2 * 3 + 2])
            * (ya[15] + ya[16] + ya[17])
            * (ya[30 + 4 * 3] + ya[30 + 4 * 3 + 1] + ya[30 + 4 * 3 + 2])
            * (ya[1] + ya[4] + ya[7] + ya[10] + ya[13])
            * (ya[15 + 2] + ya[15 + 5] + ya[15 + 8] + ya[15 + 11] + ya[15 + 14])
            * (ya[30] + ya[33] + ya[36] + ya[39] + ya[42]);
        assert_relative_eq!(yf[idx], expect, epsilon = 1e-14);
    }

    /// The inputs the path comparisons sweep: the region (47), its surroundings and far
    /// outside. (Beyond about 1e15 the general path loses the nearest centre to rounding:
    /// every `x − c_k` rounds to the same value.)
    fn sweep() -> impl Iterator<Item = f64> {
        (-3000..=3000)
            .map(|k| k as f64 * 1e-3)
            .chain((-400..=400).map(|k| k as f64 * 0.05))
            .chain([1e3, -1e6, 1e12, -1e12])
    }

    /// The same grid through the general path: centres in decreasing order are never
    /// taken as uniform, and reversing the output restores the layout.
    fn general<const K: usize>(set: &MembershipSet<f64, K>, x: f64) -> [f64; K] {
        let mut rev = *set;
        rev.centres.reverse();
        rev.widths.reverse();
        assert!(matches!(rev.prepare(), Prepared::General(_)));
        let mut m = rev.normalised(x);
        m.reverse();
        m
    }

    /// The one-exponential evaluation of a uniform grid against the log-sum-exp one: the
    /// same memberships to a few ulps, for Section 4's grids and the 9 × 5 one.
    #[test]
    fn uniform_grid_matches_the_general_path() {
        let paper = PerAxisFls::<f64, 5, 3>::paper();
        assert!(matches!(paper.position.prepare(), Prepared::Uniform(_)));
        assert!(matches!(paper.velocity.prepare(), Prepared::Uniform(_)));
        let p9 = MembershipSet::<f64, 9>::uniform(-0.6, 0.15, 0.225);
        let v5 = MembershipSet::<f64, 5>::uniform(-0.5, 0.25, 0.375);
        assert!(matches!(p9.prepare(), Prepared::Uniform(_)));
        assert!(matches!(v5.prepare(), Prepared::Uniform(_)));
        let mut worst = 0.0f64;
        for x in sweep() {
            let mut diff = |fast: &[f64], slow: &[f64]| {
                assert!(
                    fast.iter().all(|m| m.is_finite() && *m >= 0.0),
                    "{x}: {fast:?}"
                );
                assert_relative_eq!(fast.iter().sum::<f64>(), 1.0, epsilon = 1e-15);
                for (a, b) in fast.iter().zip(slow) {
                    worst = worst.max((a - b).abs());
                }
            };
            diff(&paper.position.normalised(x), &general(&paper.position, x));
            diff(&paper.velocity.normalised(x), &general(&paper.velocity, x));
            diff(&p9.normalised(x), &general(&p9, x));
            diff(&v5.normalised(x), &general(&v5, x));
        }
        assert!(worst < 2e-15, "{worst}");
        // Beyond overflow of (x − c)/σ the nearest end takes all the weight.
        for x in [1e160, f64::MAX, f64::INFINITY] {
            assert_eq!(paper.position.normalised(x), [0.0, 0.0, 0.0, 0.0, 1.0]);
            assert_eq!(paper.position.normalised(-x), [1.0, 0.0, 0.0, 0.0, 0.0]);
        }
        // NaN: the first centre takes the weight on both paths.
        assert_eq!(
            paper.position.normalised(f64::NAN),
            [1.0, 0.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(
            paper.position.normalised_general(f64::NAN),
            [1.0, 0.0, 0.0, 0.0, 0.0]
        );
    }

    /// f32: the two paths agree to a few f32 ulps (up to |x| = 1e6: beyond, the general
    /// path's `x − c_k` round to one value in f32).
    #[test]
    fn uniform_grid_matches_the_general_path_f32() {
        let set = PerAxisFls::<f32, 5, 3>::paper().position;
        assert!(matches!(set.prepare(), Prepared::Uniform(_)));
        let mut worst = 0.0f32;
        for x in sweep().filter(|x| x.abs() <= 1e6) {
            let x = x as f32;
            let fast = set.normalised(x);
            let slow = set.normalised_general(x);
            assert!(fast.iter().all(|m| m.is_finite()), "{x}: {fast:?}");
            for (a, b) in fast.iter().zip(&slow) {
                worst = worst.max((a - b).abs());
            }
        }
        assert!(worst < 4.0 * f32::EPSILON, "{worst}");
    }

    /// Narrow memberships: up to `DELTA_SQ_MAX` on the one-exponential path, beyond it on
    /// the general one; both neighbours share the weight between two centres.
    #[test]
    fn narrow_uniform_grid() {
        for width in [0.25, 0.115, 0.11, 0.05, 1e-3] {
            let set = MembershipSet::<f64, 4>::uniform(0.0, 1.0, width);
            let uniform = matches!(set.prepare(), Prepared::Uniform(_));
            assert_eq!(uniform, (1.0 / width).powi(2) <= DELTA_SQ_MAX, "σ={width}");
            for k in 0..=3000 {
                let x = -0.5 + k as f64 * 1.3e-3;
                let (fast, slow) = (set.normalised(x), general(&set, x));
                for (a, b) in fast.iter().zip(&slow) {
                    assert!(
                        (a - b).abs() < 1e-12,
                        "σ={width} x={x}: {fast:?} vs {slow:?}"
                    );
                }
            }
            // Midway between two centres: half each.
            let m = set.normalised(1.5);
            assert_relative_eq!(m[1], 0.5, epsilon = 1e-12);
            assert_relative_eq!(m[2], 0.5, epsilon = 1e-12);
        }
    }

    /// Grids that are not uniform take the general path; nearly uniform ones (rounding of
    /// `first + k·step`) do not.
    #[test]
    fn uniformity_detection() {
        let mut set = PerAxisFls::<f64, 5, 3>::paper().position;
        set.widths[3] = 0.46;
        assert!(matches!(set.prepare(), Prepared::General(_)));
        let mut set = PerAxisFls::<f64, 5, 3>::paper().position;
        set.centres[2] = 1e-3;
        assert!(matches!(set.prepare(), Prepared::General(_)));
        let single = MembershipSet::<f64, 1> {
            centres: [0.2],
            widths: [0.5],
        };
        assert!(matches!(single.prepare(), Prepared::General(_)));
        assert_eq!(single.normalised(3.0), [1.0]);
        let uneven = MembershipSet::<f64, 3> {
            centres: [-1.0, 0.0, 3.0],
            widths: [1.0; 3],
        };
        assert!(matches!(uneven.prepare(), Prepared::General(_)));
        let m = uneven.normalised(2.0);
        assert_relative_eq!(m.iter().sum::<f64>(), 1.0, epsilon = 1e-15);
        assert!(m[2] > m[1] && m[1] > m[0]);
    }

    #[test]
    fn rejects_bad_widths() {
        let mut f = PerAxisFls::<f64, 5, 3>::paper();
        f.velocity.widths[1] = 0.0;
        let e = <PerAxisFls<f64, 5, 3> as FuzzyBasis<f64, 45>>::validate(&f).unwrap_err();
        assert_eq!(e.field, "fls_velocity_widths");
        f.velocity.widths[1] = 0.75;
        f.position.centres[0] = f64::NAN;
        let e = <PerAxisFls<f64, 5, 3> as FuzzyBasis<f64, 45>>::validate(&f).unwrap_err();
        assert_eq!(e.field, "fls_position_centres");
    }
}
