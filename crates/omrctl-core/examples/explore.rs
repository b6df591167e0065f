//! Prints closed-loop figures for both paper cases at several rates (exploration aid).
#[path = "../tests/common/mod.rs"]
mod common;
use omrctl_core::{PaperCase, PaperParams, Realisation};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let fe = args.iter().any(|a| a == "fe");
    for case in [PaperCase::Case1, PaperCase::Case2] {
        for rate in [200.0, 1000.0, 10000.0] {
            let mut p = PaperParams::<f64>::paper(case);
            if fe {
                p.realisation = Realisation::ForwardEuler;
            }
            let r = common::run_loop(p, rate, 20.0);
            println!("{case:?} {rate:>6} Hz: {r:?}");
        }
    }
}
