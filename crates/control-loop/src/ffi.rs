//! Every `unsafe` block of the project lives in this module.
//!
//! mujoco-rs wraps most of what we need safely; the one exception is an
//! allocation-free site Jacobian (`MjData::jac_site` returns two fresh `Vec`s per call,
//! which the control loop must not do at 500 Hz).

// The one place of the product where `unsafe` is allowed (`unsafe_code` is denied
// workspace-wide in Cargo.toml).
#![allow(unsafe_code)]

use mujoco_rs::mujoco_c;
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;

/// Fills `jacp` and `jacr` (each `3 x nv`, row-major, MuJoCo's layout) with the
/// translational and rotational Jacobian of site `site_id`, without allocating.
///
/// # Panics
/// If a buffer is shorter than `3 * nv` or `site_id` is out of range.
pub fn jac_site_into<M: ModelType>(
    data: &MjData<M>,
    site_id: usize,
    jacp: &mut [f64],
    jacr: &mut [f64],
) {
    let model = data.model();
    let nv = model.ffi().nv as usize;
    assert!(
        jacp.len() >= 3 * nv && jacr.len() >= 3 * nv,
        "Jacobian buffers too short"
    );
    assert!(
        site_id < model.ffi().nsite as usize,
        "site id {site_id} out of range"
    );
    // SAFETY: `model` and `data` are the live, matching pair owned by `data` (MjData keeps
    // its model); both buffers hold at least 3*nv doubles, which is all mj_jacSite writes;
    // `site_id` was checked against nsite above, so the C code indexes in bounds.
    unsafe {
        mujoco_c::mj_jacSite(
            model.ffi(),
            data.ffi(),
            jacp.as_mut_ptr(),
            jacr.as_mut_ptr(),
            site_id as i32,
        );
    }
}
