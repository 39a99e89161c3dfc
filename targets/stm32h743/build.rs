//! Writes the generated dynamics module to OUT_DIR/humanoid38.rs (scalar
//! f64, with its `controller` module) with the real tauforge generator, as a
//! user's build.rs would, and puts memory.x on the linker's search path for
//! cortex-m-rt.

include!("../common/generate.rs");

fn main() -> Result<(), Box<dyn std::error::Error>> {
    write_module(Scalar::F64)?;

    let out = std::path::PathBuf::from(std::env::var("OUT_DIR")?);
    std::fs::copy("memory.x", out.join("memory.x"))?;
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    Ok(())
}
