//! Generates the module this template crate is tested on, the way a user's
//! build.rs would (see examples/build-rs/).
fn main() {
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/lower_body16.toml");
    let mut c = match tauforge::Config::from_toml_file(std::path::Path::new(config)) {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    };
    if let Err(e) = c.name("robot").compile() {
        panic!("{e}");
    }
}
