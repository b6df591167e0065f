//! The controller's runtime state, declared once in [`for_each_state!`]: the structs
//! [`Estimates`] and [`State`], the state's checksum and finiteness check here, the
//! Python snapshot's keys and conversions, and the C API's `omrctl_state` are generated
//! from that table.

/// The table of every value of the controller's runtime [`State`]: it calls `$cb! { ... }`
/// with the adapted estimates (`est { field: kind = "doc", ... }`, the fields of
/// [`Estimates`]), the held values (`held { ... }`, fields of [`State`]) and the counter
/// (`count { ... }`), each `field: kind = "doc"`. Kinds: `mat6x3`, `mat_nb` (NB×3),
/// `vec3`, `scalar` and `count` (a `u64`). The order is the checksum's
/// ([`State::checksum`]) and that of the snapshot's keys.
#[macro_export]
macro_rules! for_each_state {
    ($cb:ident) => {
        $cb! {
            est {
                theta_a_hat: mat6x3 = "ϑ̂_a (6×3), the estimate of the input-gain parameters (23) (ERRATA item 2).",
                theta_b_hat: mat_nb = "ϑ̂_b (NB×3), the FLS weights approximating η (25).",
                s_hat: vec3 = "ŝ, the state of the serial-parallel model (35).",
            }
            held {
                u_prev: vec3 = "The voltage applied since the last step (held until the next): what to keep applying when a sample is rejected (last_u).",
                q_u_a_prev: vec3 = "Its adaptive share κ λ ϱ u_a (κ the voltage-limit scale, λ the traction limit's force scale).",
                elapsed: scalar = "The funnel clock (s): the sum of the accepted intervals since the first step, held once ρ has reached ρ_∞ to machine precision, so it cannot run out (D2).",
            }
            count {
                steps: count = "Accepted steps since construction or reset.",
            }
        }
    };
}

/// Each adds to a checksum the numbers of a state field of its kind, as the little-endian
/// bits of their exact `f64` values, column-major.
mod crc_of {
    use crate::crc::Crc32;
    use crate::scalar::Real;
    use nalgebra::SMatrix;

    fn add<T: Real>(crc: &mut Crc32, s: &[T]) {
        for x in s {
            let v: f64 = x.to_subset().unwrap_or(f64::NAN);
            crc.update(&v.to_bits().to_le_bytes());
        }
    }
    pub fn mat6x3<T: Real>(crc: &mut Crc32, m: &SMatrix<T, 6, 3>) {
        add(crc, m.as_slice());
    }
    pub fn mat_nb<T: Real, const NB: usize>(crc: &mut Crc32, m: &SMatrix<T, NB, 3>) {
        add(crc, m.as_slice());
    }
    pub fn vec3<T: Real>(crc: &mut Crc32, v: &SMatrix<T, 3, 1>) {
        add(crc, v.as_slice());
    }
    pub fn scalar<T: Real>(crc: &mut Crc32, x: &T) {
        add(crc, core::slice::from_ref(x));
    }
    pub fn count(crc: &mut Crc32, n: &u64) {
        crc.update(&n.to_le_bytes());
    }
}

/// Each says whether every number of a state field of its kind is finite. They fold
/// without stopping early, so the compiler can vectorise them (the short-circuiting form
/// cost 15 % of a step).
mod finite {
    use crate::scalar::Real;
    use nalgebra::SMatrix;

    fn all<T: Real>(s: &[T]) -> bool {
        s.iter().fold(true, |ok, x| ok & x.is_finite())
    }
    pub fn mat6x3<T: Real>(m: &SMatrix<T, 6, 3>) -> bool {
        all(m.as_slice())
    }
    pub fn mat_nb<T: Real, const NB: usize>(m: &SMatrix<T, NB, 3>) -> bool {
        all(m.as_slice())
    }
    pub fn vec3<T: Real>(v: &SMatrix<T, 3, 1>) -> bool {
        all(v.as_slice())
    }
    pub fn scalar<T: Real>(x: &T) -> bool {
        x.is_finite()
    }
}

macro_rules! define_state {
    (est { $($e:ident : $ekind:ident = $edoc:literal),* $(,)? }
     held { $($h:ident : $hkind:ident = $hdoc:literal),* $(,)? }
     count { $($n:ident : $nkind:ident = $ndoc:literal),* $(,)? }) => {
        /// The estimates that the adaptation integrates.
        pub struct Estimates<T, const NB: usize> {
            $( #[doc = $edoc] pub $e: kind_type!($ekind), )*
        }

        plain_data_impls!(Estimates [NB] { $($e),* });

        /// The controller's runtime state: a plain `Copy` value that can be read, stored
        /// and restored (warm start after a reboot; restoring gives a bitwise-equal
        /// continuation).
        pub struct State<T, const NB: usize> {
            /// The adapted estimates ϑ̂_a, ϑ̂_b and the SPM state ŝ.
            pub est: Estimates<T, NB>,
            $( #[doc = $hdoc] pub $h: kind_type!($hkind), )*
            $( #[doc = $ndoc] pub $n: kind_type!($nkind), )*
        }

        plain_data_impls!(State [NB] { est, $($h,)* $($n),* });

        impl<T: crate::scalar::Real, const NB: usize> State<T, NB> {
            /// CRC-32 of every value (as the little-endian bits of its exact `f64` value,
            /// in the table's order, ϑ̂_a, ϑ̂_b, ŝ column-major, then u_prev, q_u_a_prev,
            /// elapsed) and of `steps`: stored beside a snapshot, it detects a state
            /// corrupted in storage, which may well be finite and so pass
            /// [`crate::Controller::restore`]'s validation. The same state gives the same
            /// checksum in f32 and on every target.
            pub fn checksum(&self) -> u32 {
                let mut crc = crate::crc::Crc32::new();
                $( crc_of::$ekind(&mut crc, &self.est.$e); )*
                $( crc_of::$hkind(&mut crc, &self.$h); )*
                $( crc_of::$nkind(&mut crc, &self.$n); )*
                crc.finish()
            }

            /// Every value finite.
            pub(crate) fn is_finite(&self) -> bool {
                true $( & finite::$ekind(&self.est.$e) )* $( & finite::$hkind(&self.$h) )*
            }
        }
    };
}
for_each_state!(define_state);
