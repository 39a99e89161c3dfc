// Produces the dynamics module (with its `controller` module) that the firmware includes from
// OUT_DIR/humanoid38.rs. Shared by the build.rs of every crate under targets/
// (`include!("../common/generate.rs")`): the real tauforge generator, called
// exactly as a user's build.rs would.

/// The scalar type a board runs in.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
#[allow(dead_code)]
enum Scalar {
    F32,
    F64,
}

/// The robot, relative to a crate directory under targets/.
const URDF: &str = "../../examples/robots/humanoid38.urdf";
/// The config (robot + `[controller]`), relative to a crate directory under
/// targets/: its URDF and controller; its scalar and frames are replaced.
const CONFIG: &str = "../../examples/humanoid38.toml";
/// Frames whose placements the module exposes (frame_placement_<name>).
const FRAMES: [&str; 2] = ["l_sole", "r_sole"];

/// The module's Rust source for `scalar`: the real tauforge generator, the
/// same code path as a user's build.rs.
fn generate_module(scalar: Scalar) -> Result<String, Box<dyn std::error::Error>> {
    let scalar = match scalar {
        Scalar::F32 => tauforge::ScalarType::F32,
        Scalar::F64 => tauforge::ScalarType::F64,
    };
    let mut config = tauforge::Config::from_toml_file(std::path::Path::new(CONFIG))?;
    let generated = config.scalar(scalar).frames(FRAMES).generate()?;
    if generated.controller.is_none() {
        return Err(format!("{CONFIG} has no [controller] table").into());
    }
    Ok(generated.source)
}

/// Writes OUT_DIR/humanoid38.rs and tells cargo when to redo it.
fn write_module(scalar: Scalar) -> Result<(), Box<dyn std::error::Error>> {
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR")?).join("humanoid38.rs");
    std::fs::write(&out, generate_module(scalar)?)?;
    println!("cargo:rerun-if-changed={URDF}");
    println!("cargo:rerun-if-changed={CONFIG}");
    println!("cargo:rerun-if-changed=../common/generate.rs");
    Ok(())
}
