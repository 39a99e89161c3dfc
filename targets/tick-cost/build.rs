//! Copies the two generated modules the script names (TICK_MODULE: the
//! robot's config with `[[reduced]]` k2 and k5; TICK_MODULE_MOMENTUM: the
//! same config with `kind = "lqr-momentum"`) into OUT_DIR, and puts the
//! board's memory.x (TICK_MEMORY) on the linker's search path.

use std::path::PathBuf;

fn var(name: &str) -> Result<String, Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-env-changed={name}");
    std::env::var(name).map_err(|_| format!("{name} is not set: build through targets/tick-cost.sh").into())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    for (name, file) in [
        ("TICK_MODULE", "module.rs"),
        ("TICK_MODULE_MOMENTUM", "momentum.rs"),
        ("TICK_MEMORY", "memory.x"),
    ] {
        let src = var(name)?;
        std::fs::copy(&src, out.join(file)).map_err(|e| format!("{name}={src}: {e}"))?;
        println!("cargo:rerun-if-changed={src}");
    }
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=build.rs");
    Ok(())
}
