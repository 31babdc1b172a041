//! Every wiping method's tunable parameters with the ranges its tuning searches, declared
//! in one place (`cargo xtask tune METHOD`, `studies::tune`). Every method gets the same
//! budget and the same search over the same tuning set; see "Tuning" in docs/methods-and-report.md.

use super::Method;

/// How a parameter's range is searched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Uniform in the value.
    Linear,
    /// Uniform in the logarithm of the value (gains spanning decades).
    Log,
    /// Uniform in the value, rounded to an integer.
    Integer,
    /// A switch (a `bool` field): off or on with equal chance in a uniform round, flipped
    /// with probability `STEP` when a later round perturbs the best.
    Bool,
}

/// One tunable parameter of a method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tunable {
    /// The `[wiping]` field (without the table's name).
    pub field: &'static str,
    /// The range the search starts with: (lowest, highest).
    pub range: (f64, f64),
    /// How the range is searched.
    pub scale: Scale,
    /// The lowest value the search may widen to where the field's own bound (its task's
    /// `BOUNDS`, the one source of every range) cannot be reached: a log-scaled range never
    /// reaches 0, and an open end is never the value. `None`: the bound's low end. How far
    /// a range may widen is otherwise the bound itself (`studies::tune` reads it).
    pub floor: Option<f64>,
}

const fn t(field: &'static str, range: (f64, f64), scale: Scale) -> Tunable {
    Tunable {
        field,
        range,
        scale,
        floor: None,
    }
}

impl Tunable {
    /// This parameter, widened no lower than `floor` (see [`Tunable::floor`]).
    const fn floor(self, floor: f64) -> Tunable {
        Tunable {
            floor: Some(floor),
            ..self
        }
    }
}

/// k_C of eq. 6 (K·m per N per tick): the default 0.002 moves the pressing depth 20 µm per
/// tick per newton at K = 100; the range spans a factor 4 either side.
const K_C: Tunable = t("k_c", (5e-4, 8e-3), Scale::Log).floor(1e-5);
/// d_F of eq. 6 (s): 0 to four times the default 0.05 s.
const D_F: Tunable = t("d_f", (0.0, 0.2), Scale::Linear);
/// LWPR's init_D: receptive fields from 4.5 cm (5) down to 7 mm (200) wide.
const LWPR_INIT_D: Tunable = t("lwpr_init_d", (5.0, 200.0), Scale::Log).floor(0.1);
/// The pad alignment's gain (rad/(s m)): off to four times the default.
const ALIGN_GAIN: Tunable = t("align_gain", (0.0, 20.0), Scale::Linear);
/// LWPR's distance-metric adaptation (the reference library's `update_D`), which the paper
/// does not state: a choice it leaves open, tuned for every LWPR method.
const LWPR_UPDATE_D: Tunable = t("lwpr_update_d", (0.0, 1.0), Scale::Bool);
/// The virtual leader's time constant (s), which the paper leaves open: 20 ms to 0.5 s
/// around the library's 0.1 s, for every method with a virtual leader.
const LEADER_TIME_CONSTANT: Tunable = t("leader_time_constant_s", (0.02, 0.5), Scale::Log);

const LWPR: &[Tunable] = &[
    K_C,
    D_F,
    LWPR_INIT_D,
    LWPR_UPDATE_D,
    LEADER_TIME_CONSTANT,
    ALIGN_GAIN,
];
/// The ablation: the paper's tunables less the leader, which its fixed frame does not have.
const WORLD_LWPR: &[Tunable] = &[K_C, D_F, LWPR_INIT_D, LWPR_UPDATE_D, ALIGN_GAIN];
const LWPR_DETAIL: &[Tunable] = &[
    K_C,
    D_F,
    LWPR_INIT_D,
    // Its validation asks for at least `lwpr_init_d` (or 0); a candidate below it cannot run
    // and scores the penalty, so the floor is the lowest `lwpr_init_d` can be.
    t("lwpr_detail_d", (200.0, 3000.0), Scale::Log).floor(0.1),
    LWPR_UPDATE_D,
    LEADER_TIME_CONSTANT,
    ALIGN_GAIN,
];
const CCDMP: &[Tunable] = &[K_C, D_F, LEADER_TIME_CONSTANT, ALIGN_GAIN];
const IMPEDANCE_PI: &[Tunable] = &[
    t("impedance_pi_kp_m_per_n", (0.0, 8e-3), Scale::Linear),
    t("impedance_pi_ki_m_per_ns", (0.01, 1.0), Scale::Log).floor(1e-4),
    t("impedance_pi_rate_limit_m_s", (0.02, 0.5), Scale::Log).floor(1e-3),
    t("impedance_pi_normal_blend", (0.0, 1.0), Scale::Linear),
    t("impedance_pi_filter_accel_m_s2", (0.2, 50.0), Scale::Log).floor(0.01),
];
const WORLD_DMP_FORCE: &[Tunable] = &[
    t("world_kp_m_per_n", (0.0, 8e-3), Scale::Linear),
    t("world_ki_m_per_ns", (0.01, 1.0), Scale::Log).floor(1e-4),
    t("world_rate_limit_m_s", (0.02, 0.5), Scale::Log).floor(1e-3),
    ALIGN_GAIN,
];
const PHASE_ILC: &[Tunable] = &[
    K_C,
    t("ilc_gain", (0.2, 1.0), Scale::Linear).floor(0.01),
    t("ilc_smoothing_bins", (0.0, 8.0), Scale::Integer),
    t("ilc_lead_s", (0.0, 0.12), Scale::Linear),
    LEADER_TIME_CONSTANT,
    ALIGN_GAIN,
];
const FIXED_OFFSET: &[Tunable] = &[
    t("fixed_offset_depth_m", (0.002, 0.015), Scale::Linear),
    LEADER_TIME_CONSTANT,
    ALIGN_GAIN,
];

impl Method {
    /// The parameters its tuning searches, with their starting ranges. Parameters it shares
    /// with the other methods (the wrist filter, the impedance, the touch-down speed, the
    /// hover height) are the task's and stay at their defaults for every method.
    pub fn tunables(self) -> &'static [Tunable] {
        match self {
            Method::CcdmpLwpr => LWPR,
            Method::WorldDmpLwpr => WORLD_LWPR,
            Method::CcdmpLwprDetail => LWPR_DETAIL,
            Method::Ccdmp => CCDMP,
            Method::ImpedancePi => IMPEDANCE_PI,
            Method::WorldDmpForce => WORLD_DMP_FORCE,
            Method::PhaseIlc => PHASE_ILC,
            Method::FixedOffset => FIXED_OFFSET,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The choices the paper leaves open are tuned for every method that has them: LWPR's
    /// `update_D` for every LWPR method, the virtual leader's time constant for every
    /// method with a virtual leader, and no method tunes a choice it does not have.
    #[test]
    fn the_papers_open_choices_are_tuned_for_every_method_that_has_them() {
        for m in Method::ALL {
            let has = |f: &str| m.tunables().iter().any(|t| t.field == f);
            assert_eq!(has("lwpr_update_d"), m.learns_lwpr(), "{m}");
            assert_eq!(has("leader_time_constant_s"), m.has_virtual_leader(), "{m}");
        }
    }

    /// Every range is not empty and lies above its floor, which is above 0 (the bounds are
    /// checked against the task's in `studies::tune`);
    /// every method has something to tune and names each field once.
    #[test]
    fn every_range_is_searchable() {
        for m in Method::ALL {
            let ts = m.tunables();
            assert!(!ts.is_empty(), "{m}");
            for (i, t) in ts.iter().enumerate() {
                let (lo, hi) = t.range;
                assert!(lo < hi, "{m} {}", t.field);
                if let Some(floor) = t.floor {
                    assert!(floor > 0.0 && floor <= lo, "{m} {}", t.field);
                }
                assert!(
                    ts[..i].iter().all(|u| u.field != t.field),
                    "{m} {}",
                    t.field
                );
            }
        }
    }
}
