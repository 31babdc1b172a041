//! The extension module finds MuJoCo's library in the `mujoco==3.17.0` wheel installed
//! beside it (`site-packages/mujoco/libmujoco.so.3.17.0`, from
//! `site-packages/ccdmp_bench/_native.abi3.so`): a relative RPATH (not RUNPATH, so it
//! wins over `LD_LIBRARY_PATH`). The package also preloads that library from Python
//! before importing the module, the fallback where a loader ignores the path.
fn main() {
    println!("cargo::rustc-link-arg-cdylib=-Wl,--disable-new-dtags");
    println!("cargo::rustc-link-arg-cdylib=-Wl,-rpath,$ORIGIN/../mujoco");
}
