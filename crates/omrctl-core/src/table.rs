//! What the tables' generators share: the Rust type of each kind of field, and the
//! impls `derive` would write for a struct generated from a table (`derive` cannot see
//! through a type written by a macro).

/// The Rust type of a table field of `kind` (in scalar `T`, with `NB` rows of ϑ̂_b).
macro_rules! kind_type {
    (scalar) => { T };
    (vec3) => { nalgebra::Vector3<T> };
    (flag) => { bool };
    (count) => { u64 };
    (realisation) => { $crate::adapt::Realisation };
    (leak) => { $crate::params::Leak };
    (mat6x3) => { nalgebra::SMatrix<T, 6, 3> };
    (mat_nb) => { nalgebra::SMatrix<T, NB, 3> };
}

/// `Clone`, `Copy`, `Debug` and `PartialEq` for `$ty<T[, const NB: usize]>`, field by
/// field, as `derive` writes them.
macro_rules! plain_data_impls {
    ($ty:ident [$($nb:ident)?] { $($field:ident),* $(,)? }) => {
        impl<T: Clone $(, const $nb: usize)?> Clone for $ty<T $(, $nb)?> {
            fn clone(&self) -> Self {
                Self { $( $field: self.$field.clone(), )* }
            }
        }

        impl<T: Copy $(, const $nb: usize)?> Copy for $ty<T $(, $nb)?> {}

        impl<T: core::fmt::Debug $(, const $nb: usize)?> core::fmt::Debug for $ty<T $(, $nb)?> {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.debug_struct(stringify!($ty))
                    $( .field(stringify!($field), &self.$field) )*
                    .finish()
            }
        }

        impl<T: PartialEq $(, const $nb: usize)?> PartialEq for $ty<T $(, $nb)?> {
            fn eq(&self, other: &Self) -> bool {
                true $( && self.$field == other.$field )*
            }
        }
    };
}

/// A field of `kind` rounded to the scalar `U` (the closure `$s` rounds one scalar).
macro_rules! param_cast {
    (scalar, $s:ident, $x:expr) => {
        $s($x)
    };
    (flag, $s:ident, $x:expr) => {
        $x
    };
    (realisation, $s:ident, $x:expr) => {
        $x
    };
    (leak, $s:ident, $x:expr) => {
        $x
    };
    ($matrix:ident, $s:ident, $x:expr) => {
        $x.cast()
    };
}
