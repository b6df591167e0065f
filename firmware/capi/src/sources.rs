//! The generated sources of the C interface, from the core's tables: `params.rs`
//! (`omrctl_params`), `state.rs` (`omrctl_state`) and `estimator_gen.rs`. This file uses
//! the core only, so that it compiles when those sources are stale: the capi test
//! `generated_sources_are_up_to_date` includes it as a module, and the main workspace's
//! `crates/omrctl-testbed/tests/c_sources.rs` includes it by path, which is how
//! `scripts/codegen` writes them before this crate is compiled against them.

use std::path::Path;

/// The C-only fields of `omrctl_params` (not in the core's table): `(name, Rust type,
/// doc)`. `params.rs` is generated from the table and this list.
pub const C_ONLY_PARAMS: &[(&str, &str, &str)] = &[(
    "tick_period_s",
    "f32",
    "Seconds per tick of `omrctl_input.ticks` (e.g. 1e-6 for a 1 MHz timer), > 0 and <= dt_max. \
     Not a paper parameter: `omrctl_params_paper` and `omrctl_params_recommended` leave it 0, \
     which `omrctl_init_params` rejects until it is set.",
)];

macro_rules! param_table {
    (groups { $($group:ident : $gty:ident { $($field:ident : $kind:ident = $doc:literal),* $(,)? }),* $(,)? }
     fls { $($fname:ident => $f0:ident . $f1:ident : $fkind:ident = $fdoc:literal),* $(,)? }) => {
        /// `(name, kind, doc)` of every field of the core's parameter table, in its order.
        const PARAM_TABLE: &[(&str, &str, &str)] = &[
            $($((stringify!($field), stringify!($kind), $doc),)*)*
            $((stringify!($fname), stringify!($fkind), $fdoc),)*
        ];
    };
}
omrctl_core::for_each_param!(param_table);

/// The Rust type and the C-specific note of each kind of the table.
pub fn c_kind(kind: &str) -> (&'static str, &'static str) {
    match kind {
        "scalar" => ("f32", ""),
        "vec3" => ("[f32; 3]", ""),
        "flag" => ("bool", ""),
        "realisation" => (
            "u32",
            " C: `OMRCTL_REALISATION_IMPLICIT` or `OMRCTL_REALISATION_FORWARD_EULER`.",
        ),
        "leak" => ("u32", " C: `OMRCTL_LEAK_ZERO` or `OMRCTL_LEAK_PRIOR`."),
        "mat6x3" => (
            "[f32; OMRCTL_THETA_A_LEN]",
            " Column-major: element (i, j) is `[i + 6 * j]`.",
        ),
        "mat_nb" => (
            "[f32; OMRCTL_THETA_B_LEN]",
            " Column-major: element (i, j) is `[i + 45 * j]`.",
        ),
        "arr5" => ("[f32; 5]", ""),
        "arr3" => ("[f32; 3]", ""),
        k => panic!(
            "kind `{k}` of the core's table has no C form: add it here and to ctl's codec::kinds"
        ),
    }
}

/// `params.rs` as the table and `C_ONLY_PARAMS` make it.
pub fn params_rs() -> String {
    let mut s = String::from(
        "//! `omrctl_params`, generated from the core's parameter table (`omrctl_core::for_each_param!`)\n\
         //! and `C_ONLY_PARAMS` by `sources.rs`: `scripts/codegen` rewrites this file and then\n\
         //! include/omrctl.h. Do not edit.\n\
         \n\
         use super::{OMRCTL_THETA_A_LEN, OMRCTL_THETA_B_LEN};\n\
         \n\
         /// Every parameter of the controller, named as in Rust and Python (the fields of the\n\
         /// core's `Params`, its groups flattened), and the C-only `tick_period_s`. Fill it with\n\
         /// `omrctl_params_paper` or `omrctl_params_recommended`, change what you need, set\n\
         /// `tick_period_s`, then call `omrctl_init_params`, which validates every field.\n\
         #[repr(C)]\n\
         #[derive(Clone, Copy, Debug, PartialEq)]\n\
         pub struct omrctl_params {\n",
    );
    for (name, kind, doc) in PARAM_TABLE {
        let (ty, note) = c_kind(kind);
        s += &format!("    /// {doc}{note}\n    pub {name}: {ty},\n");
    }
    for (name, ty, doc) in C_ONLY_PARAMS {
        s += &format!("    /// {doc}\n    pub {name}: {ty},\n");
    }
    s + "}\n"
}

macro_rules! state_table {
    (est { $($e:ident : $ekind:ident = $edoc:literal),* $(,)? }
     held { $($h:ident : $hkind:ident = $hdoc:literal),* $(,)? }
     count { $($n:ident : $nkind:ident = $ndoc:literal),* $(,)? }) => {
        const STATE_TABLE: &[(&str, &str, &str)] = &[
            $((stringify!($e), stringify!($ekind), $edoc),)*
            $((stringify!($h), stringify!($hkind), $hdoc),)*
            $((stringify!($n), stringify!($nkind), $ndoc),)*
        ];
    };
}
omrctl_core::for_each_state!(state_table);

/// `state.rs` as the core's state table makes it.
pub fn state_rs() -> String {
    let mut s = String::from(
        "//! `omrctl_state`, generated from the core's state table (`omrctl_core::for_each_state!`)\n\
         //! by `sources.rs`: `scripts/codegen` rewrites this file and then include/omrctl.h.\n\
         //! Do not edit.\n\
         \n\
         use super::{OMRCTL_THETA_A_LEN, OMRCTL_THETA_B_LEN};\n\
         \n\
         /// A controller's whole runtime state, as plain data: store it (e.g. in flash before a\n\
         /// reboot) and hand it to `omrctl_restore` for a bitwise-equal continuation. Matrices are\n\
         /// column-major: `theta_a_hat[i + 6 * j]` is ϑ̂_a(i, j), `theta_b_hat[i + 45 * j]` is\n\
         /// ϑ̂_b(i, j). Only meaningful for a controller with the same parameters. The tick\n\
         /// counter's reference is not part of it (after a reboot the counter restarts):\n\
         /// `omrctl_restore` takes the counter's value now.\n\
         #[repr(C)]\n\
         #[derive(Clone, Copy, Debug, PartialEq)]\n\
         pub struct omrctl_state {\n",
    );
    for (name, kind, doc) in STATE_TABLE {
        let (ty, note) = match *kind {
            "count" => ("u64", ""),
            k => c_kind(k),
        };
        s += &format!("    /// {doc}{note}\n    pub {name}: {ty},\n");
    }
    s + "}\n"
}

macro_rules! est_param_table {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        const EST_TABLE: &[(&str, &str, &str)] = &[$((stringify!($field), stringify!($kind), $doc)),*];
    };
}
omrctl_core::for_each_estimator_param!(est_param_table);

macro_rules! est_output_table {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        const EST_OUT_TABLE: &[(&str, &str, &str)] = &[$((stringify!($field), stringify!($kind), $doc)),*];
    };
}
omrctl_core::for_each_estimator_output!(est_output_table);

fn est_c_kind(kind: &str) -> &'static str {
    match kind {
        "scalar" => "f32",
        "vec3" => "[f32; 3]",
        "flag" => "bool",
        "flag3" => "[bool; 3]",
        k => panic!("estimator kind {k} has no C type"),
    }
}

/// `estimator_gen.rs` as the estimator's tables make it.
pub fn estimator_gen_rs() -> String {
    let mut s = String::from(
        "//! `omrctl_estimator_params` and `omrctl_estimator_output`, generated from the core's\n\
         //! tables (`for_each_estimator_param!`, `for_each_estimator_output!`) by `sources.rs`\n\
         //! (`scripts/codegen`). Do not edit.\n\
         \n\
         /// Every parameter of the estimator, named as in Rust and Python. Fill it with\n\
         /// `omrctl_estimator_params_default`, change what you need, then call\n\
         /// `omrctl_estimator_init`, which validates every field.\n\
         #[repr(C)]\n\
         #[derive(Clone, Copy, Debug, PartialEq)]\n\
         pub struct omrctl_estimator_params {\n",
    );
    for (name, kind, doc) in EST_TABLE {
        s += &format!("    /// {doc}\n    pub {name}: {},\n", est_c_kind(kind));
    }
    s += "}\n\n/// What one `omrctl_estimator_update` estimated.\n#[repr(C)]\n#[derive(Clone, Copy, Debug, PartialEq)]\npub struct omrctl_estimator_output {\n";
    for (name, kind, doc) in EST_OUT_TABLE {
        s += &format!("    /// {doc}\n    pub {name}: {},\n", est_c_kind(kind));
    }
    s + "}\n"
}

/// Writes (`bless`) or checks the three sources under `dir` (firmware/capi); the error
/// names each stale one.
pub fn write_or_check(dir: &Path, bless: bool) -> Result<(), String> {
    let mut stale = Vec::new();
    for (name, text) in [
        ("params.rs", params_rs()),
        ("state.rs", state_rs()),
        ("estimator_gen.rs", estimator_gen_rs()),
    ] {
        let path = dir.join("src").join(name);
        if bless {
            std::fs::write(&path, &text).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        if std::fs::read_to_string(&path).unwrap_or_default() != text {
            stale.push(format!("firmware/capi/src/{name}"));
        }
    }
    if stale.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{} out of date with the core's tables: regenerate with scripts/codegen",
            stale.join(", ")
        ))
    }
}
