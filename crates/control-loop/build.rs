//! Embeds MuJoCo's library folder as an rpath so this crate's tests and examples find
//! `libmujoco.so` at run time without `LD_LIBRARY_PATH` (see xtask/src/mujoco.rs).
fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
