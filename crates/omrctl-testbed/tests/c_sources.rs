//! The C interface's generated sources (`firmware/capi/src/params.rs`, `state.rs`,
//! `estimator_gen.rs`) from the core's tables, checked (or, under `OMRCTL_BLESS=1`,
//! written) from this workspace: the generator uses the core only, so it runs when those
//! sources are stale and the C interface would not compile against them. `scripts/codegen`
//! runs this once, then the C interface's test writes the header from the new sources.

#![allow(missing_docs, dead_code)]

#[path = "../../../firmware/capi/src/sources.rs"]
mod sources;

#[test]
fn c_sources_are_what_the_tables_make() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../firmware/capi");
    let bless = std::env::var_os("OMRCTL_BLESS").is_some();
    if let Err(stale) = sources::write_or_check(&dir, bless) {
        panic!("{stale}");
    }
}
