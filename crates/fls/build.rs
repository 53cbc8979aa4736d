//! Links the `fls` binary as a position-dependent executable (`-no-pie`).
//!
//! Why: a position-independent `fls` carries ~38,000 relative relocations (its clap, serde and
//! nalgebra tables, every `&'static` in them), which the dynamic loader applies at every start,
//! touching ~95 pages; without them a short command (`fls plan`, `fls letters`) starts ≈ 0.5 ms
//! sooner (docs/benchmarks.md, "Motion planner"), a tenth of the 5 ms the 26 capitals may take as a
//! whole process (issue 29). The cost: the kernel cannot place the binary's own code at a random
//! address (ASLR still moves the stack, the heap and the shared libraries). Only the binary is
//! linked so; the libraries and tests are unchanged.

fn main() {
    let target = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if target == "linux" {
        println!("cargo:rustc-link-arg-bins=-no-pie");
    }
}
