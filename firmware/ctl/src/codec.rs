//! The parameters as plain values: what the C interface's `omrctl_params` holds and what
//! a trace run stores, for every field of the core's table (`omrctl_core::for_each_param!`).
//!
//! One module per kind of the table (as `omrctl-py`'s `kinds`), each with the C type
//! `C`, `to_c` and `from_c` (the latter names the field when a value cannot be one of
//! the kind, e.g. an unknown enum code). Matrices are column-major (`m[i + rows * j]` is
//! element `(i, j)`, nalgebra's storage order). [`Plain`] turns those C values into
//! little-endian words for the trace. The codec of the whole parameter set is generated
//! from the table, so a field added there reaches both (or fails to compile).

use omrctl_core::PaperParams;

/// A field that cannot be converted: `(field, reason)`, as `ParamError` names them.
pub type Bad = (&'static str, &'static str);

/// One kind of parameter field as C and the trace hold it.
pub mod kinds {
    use super::Bad;
    use nalgebra::{SMatrix, Vector3};
    use omrctl_core::{Leak, Realisation};

    /// A real: `float`.
    pub mod scalar {
        use super::*;
        pub type C = f32;
        pub fn to_c(x: &f32) -> C {
            *x
        }
        pub fn from_c(c: &C, _field: &'static str) -> Result<f32, Bad> {
            Ok(*c)
        }
    }

    /// Three reals (per axis or per wheel): `float[3]`.
    pub mod vec3 {
        use super::*;
        pub type C = [f32; 3];
        pub fn to_c(x: &Vector3<f32>) -> C {
            [x[0], x[1], x[2]]
        }
        pub fn from_c(c: &C, _field: &'static str) -> Result<Vector3<f32>, Bad> {
            Ok(Vector3::from(*c))
        }
    }

    /// A switch: `bool`.
    pub mod flag {
        use super::*;
        pub type C = bool;
        pub fn to_c(x: &bool) -> C {
            *x
        }
        pub fn from_c(c: &C, _field: &'static str) -> Result<bool, Bad> {
            Ok(*c)
        }
    }

    /// [`Realisation`] as a `uint32_t` code.
    pub mod realisation {
        use super::*;
        pub type C = u32;
        /// Backward (implicit) Euler, the default.
        pub const IMPLICIT: u32 = 0;
        /// Forward Euler, the literal transcription.
        pub const FORWARD_EULER: u32 = 1;
        pub fn to_c(x: &Realisation) -> C {
            match x {
                Realisation::Implicit => IMPLICIT,
                Realisation::ForwardEuler => FORWARD_EULER,
            }
        }
        pub fn from_c(c: &C, field: &'static str) -> Result<Realisation, Bad> {
            match *c {
                IMPLICIT => Ok(Realisation::Implicit),
                FORWARD_EULER => Ok(Realisation::ForwardEuler),
                _ => Err((field, "must be OMRCTL_REALISATION_IMPLICIT (0) or OMRCTL_REALISATION_FORWARD_EULER (1)")),
            }
        }
    }

    /// [`Leak`] as a `uint32_t` code.
    pub mod leak {
        use super::*;
        pub type C = u32;
        /// Toward zero: the paper's law (37).
        pub const ZERO: u32 = 0;
        /// Toward the prior (D9).
        pub const PRIOR: u32 = 1;
        pub fn to_c(x: &Leak) -> C {
            match x {
                Leak::Zero => ZERO,
                Leak::Prior => PRIOR,
            }
        }
        pub fn from_c(c: &C, field: &'static str) -> Result<Leak, Bad> {
            match *c {
                ZERO => Ok(Leak::Zero),
                PRIOR => Ok(Leak::Prior),
                _ => Err((
                    field,
                    "must be OMRCTL_LEAK_ZERO (0) or OMRCTL_LEAK_PRIOR (1)",
                )),
            }
        }
    }

    macro_rules! matrix_kind {
        ($module:ident, $rows:expr, $what:literal) => {
            #[doc = $what]
            pub mod $module {
                use super::*;
                pub type C = [f32; $rows * 3];
                pub fn to_c(x: &SMatrix<f32, { $rows }, 3>) -> C {
                    let mut c = [0.0; $rows * 3];
                    c.copy_from_slice(x.as_slice());
                    c
                }
                pub fn from_c(
                    c: &C,
                    _field: &'static str,
                ) -> Result<SMatrix<f32, { $rows }, 3>, Bad> {
                    Ok(SMatrix::from_column_slice(c))
                }
            }
        };
    }
    matrix_kind!(mat6x3, 6, "A 6×3 matrix, column-major: `float[18]`.");
    matrix_kind!(
        mat_nb,
        crate::NB,
        "An NB×3 matrix (NB = 45 rules), column-major: `float[135]`."
    );

    macro_rules! array_kind {
        ($module:ident, $n:expr, $what:literal) => {
            #[doc = $what]
            pub mod $module {
                use super::*;
                pub type C = [f32; $n];
                pub fn to_c(x: &[f32; $n]) -> C {
                    *x
                }
                pub fn from_c(c: &C, _field: &'static str) -> Result<[f32; $n], Bad> {
                    Ok(*c)
                }
            }
        };
    }
    array_kind!(arr5, 5, "The five pose memberships: `float[5]`.");
    array_kind!(arr3, 3, "The three velocity memberships: `float[3]`.");
}

/// A C value as little-endian words of a trace.
pub trait Plain: Sized {
    /// Words it takes.
    const WORDS: usize;
    /// Writes `Self::WORDS` words to the front of `w`.
    fn put(&self, w: &mut [u32]);
    /// Reads it back from the front of `w`; `None` if the words are no such value.
    fn take(w: &[u32]) -> Option<Self>;
}

impl Plain for f32 {
    const WORDS: usize = 1;
    fn put(&self, w: &mut [u32]) {
        w[0] = self.to_bits();
    }
    fn take(w: &[u32]) -> Option<Self> {
        Some(f32::from_bits(*w.first()?))
    }
}

impl Plain for u32 {
    const WORDS: usize = 1;
    fn put(&self, w: &mut [u32]) {
        w[0] = *self;
    }
    fn take(w: &[u32]) -> Option<Self> {
        w.first().copied()
    }
}

impl Plain for bool {
    const WORDS: usize = 1;
    fn put(&self, w: &mut [u32]) {
        w[0] = *self as u32;
    }
    fn take(w: &[u32]) -> Option<Self> {
        match *w.first()? {
            0 => Some(false),
            1 => Some(true),
            _ => None,
        }
    }
}

impl<const N: usize> Plain for [f32; N] {
    const WORDS: usize = N;
    fn put(&self, w: &mut [u32]) {
        for (o, x) in w[..N].iter_mut().zip(self) {
            *o = x.to_bits();
        }
    }
    fn take(w: &[u32]) -> Option<Self> {
        let w = w.get(..N)?;
        let mut a = [0.0; N];
        for (x, b) in a.iter_mut().zip(w) {
            *x = f32::from_bits(*b);
        }
        Some(a)
    }
}

macro_rules! words_codec {
    (groups { $($group:ident : $gty:ident { $($field:ident : $kind:ident = $doc:literal),* $(,)? }),* $(,)? }
     fls { $($fname:ident => $f0:ident . $f1:ident : $fkind:ident = $fdoc:literal),* $(,)? }) => {
        /// Words of a whole parameter set in a trace: every field of the table, in its order.
        pub const PARAM_WORDS: usize =
            0 $($(+ <kinds::$kind::C as Plain>::WORDS)*)* $(+ <kinds::$fkind::C as Plain>::WORDS)*;

        /// The parameters as trace words, field by field in the table's order.
        pub fn params_to_words(p: &PaperParams<f32>) -> [u32; PARAM_WORDS] {
            let mut w = [0u32; PARAM_WORDS];
            let mut o = 0;
            $($(
                kinds::$kind::to_c(&p.$group.$field).put(&mut w[o..]);
                o += <kinds::$kind::C as Plain>::WORDS;
            )*)*
            $(
                kinds::$fkind::to_c(&p.fls.$f0.$f1).put(&mut w[o..]);
                o += <kinds::$fkind::C as Plain>::WORDS;
            )*
            debug_assert_eq!(o, PARAM_WORDS);
            w
        }

        /// The inverse of [`params_to_words`] (not validated: `Controller::new` does that).
        pub fn params_from_words(w: &[u32; PARAM_WORDS]) -> Result<PaperParams<f32>, Bad> {
            let mut o = 0;
            $($(
                let c = <kinds::$kind::C as Plain>::take(&w[o..]).ok_or((stringify!($field), "is not a valid encoding"))?;
                o += <kinds::$kind::C as Plain>::WORDS;
                let $field = kinds::$kind::from_c(&c, stringify!($field))?;
            )*)*
            // Every field of the basis is overwritten from the table below.
            let mut fls = omrctl_core::PerAxisFls::paper();
            $(
                let c = <kinds::$fkind::C as Plain>::take(&w[o..]).ok_or((stringify!($fname), "is not a valid encoding"))?;
                o += <kinds::$fkind::C as Plain>::WORDS;
                fls.$f0.$f1 = kinds::$fkind::from_c(&c, stringify!($fname))?;
            )*
            debug_assert_eq!(o, PARAM_WORDS);
            Ok(omrctl_core::Params {
                $($group: omrctl_core::$gty { $($field,)* },)*
                fls,
            })
        }
    };
}
omrctl_core::for_each_param!(words_codec);

// The enum codes are what the kinds write (a mismatch here would be a silent remapping).
const _: () = assert!(kinds::realisation::IMPLICIT != kinds::realisation::FORWARD_EULER);
const _: () = assert!(kinds::leak::ZERO != kinds::leak::PRIOR);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{params, Preset};
    use omrctl_core::{Leak, PaperCase, Realisation};

    #[test]
    fn both_presets_round_trip_through_words_bit_for_bit() {
        for preset in [Preset::Paper, Preset::Recommended] {
            let p = params(preset, PaperCase::Case2);
            let w = params_to_words(&p);
            let q = params_from_words(&w).unwrap();
            assert_eq!(params_to_words(&q), w);
            assert_eq!(q, p);
        }
        // 11 funnel + 16 law + 6 adapt + 3 guard + 60 prior + 153 init + 16 fls words.
        assert_eq!(PARAM_WORDS, 265);
    }

    #[test]
    fn every_word_lands_in_a_distinct_field() {
        // Each word changed alone changes the decoded parameters: no field is skipped,
        // none overlaps another (a field left out of the codec would keep its default).
        let p = params(Preset::Recommended, PaperCase::Case1);
        let w = params_to_words(&p);
        for k in 0..PARAM_WORDS {
            let mut v = w;
            v[k] ^= 1; // a float's last bit, or a flag/enum flipped between its two values
            let q = params_from_words(&v).unwrap();
            assert_ne!(q, p, "word {k} changes nothing");
            assert_eq!(params_to_words(&q), v, "word {k} does not round-trip");
        }
    }

    #[test]
    fn bad_codes_name_the_field() {
        let p = params(Preset::Paper, PaperCase::Case1);
        let mut w = params_to_words(&p);
        // realisation is the 32nd word: 11 funnel, 16 law, gamma_1..beta (4).
        assert_eq!(w[31], kinds::realisation::IMPLICIT);
        w[31] = 7;
        assert_eq!(params_from_words(&w).unwrap_err().0, "realisation");
        w[31] = 0;
        w[10] = 2; // prescribed_performance
        assert_eq!(
            params_from_words(&w).unwrap_err().0,
            "prescribed_performance"
        );
        let r = params(Preset::Recommended, PaperCase::Case1);
        assert_eq!(r.adapt.leak, Leak::Prior);
        assert_eq!(params_to_words(&r)[32], kinds::leak::PRIOR);
        assert_eq!(
            kinds::realisation::to_c(&Realisation::ForwardEuler),
            kinds::realisation::FORWARD_EULER
        );
    }
}
