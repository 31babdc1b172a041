//! The force-adaptive wiping task (the paper's section V): learn the primitives from the
//! demonstration, build the method `wiping.method`, and run `wiping.executions`
//! executions of an approach, a touch-down period and `wiping.periods` counted periods.

use std::path::Path;

use cc_dmp::Demonstration;
use controllers::field::{self, Bound, FieldError, Interval, Problem};
use controllers::wiping::{
    ccdmp, memory, CcDmpWiping, CouplingMemory, ImpedancePi, LeaderFrame, Method, PhaseTable,
    WipingConfig, WipingPrimitives, WipingSetup, WorldDmpForce,
};
use controllers::Controller;

use super::{Built, Common, TaskFiles, TaskPlan};
use crate::error::{Error, Result};
use crate::task::DemoPeriod;

/// The ranges of the `[wiping]` table's numeric fields (the method's gains where the
/// paper gives none are bounded by what the arm can follow).
pub const BOUNDS: &[Bound<WipingConfig>] = &[
    Bound {
        field: "wiping.force_target_n",
        value: |w| Some(w.force_target_n),
        range: Interval::above(0.0, 50.0, "N"),
        why: "the arm presses at most about 50 N through its joint torque limits",
    },
    Bound {
        field: "wiping.force_limit_n",
        value: |w| w.force_limit_n,
        range: Interval::above(0.0, 200.0, "N"),
        why: "a safety limit the wrist sensor can read",
    },
    Bound {
        field: "wiping.executions",
        value: |w| Some(w.executions as f64),
        range: Interval::closed(1.0, 100.0, ""),
        why: "learning shows within tens of executions",
    },
    Bound {
        field: "wiping.periods",
        value: |w| Some(w.periods as f64),
        range: Interval::closed(3.0, 10_000.0, ""),
        why: "the converged RMSE uses the last three",
    },
    Bound {
        field: "wiping.period_s",
        value: |w| Some(w.period_s),
        range: Interval::closed(0.2, 20.0, "s"),
        why: "a wiping stroke a person or an arm makes",
    },
    Bound {
        field: "wiping.amplitude_m",
        value: |w| Some(w.amplitude_m),
        range: Interval::above(0.0, 0.1, "m"),
        why: "the pattern stays on the plate",
    },
    Bound {
        field: "wiping.path_start_m[0]",
        value: |w| Some(w.path_start_m[0]),
        range: Interval::closed(-0.15, 0.15, "m"),
        why: "on the plate",
    },
    Bound {
        field: "wiping.path_start_m[1]",
        value: |w| Some(w.path_start_m[1]),
        range: Interval::closed(-0.15, 0.15, "m"),
        why: "on the plate",
    },
    Bound {
        field: "wiping.path_end_m[0]",
        value: |w| Some(w.path_end_m[0]),
        range: Interval::closed(-0.15, 0.15, "m"),
        why: "on the plate",
    },
    Bound {
        field: "wiping.path_end_m[1]",
        value: |w| Some(w.path_end_m[1]),
        range: Interval::closed(-0.15, 0.15, "m"),
        why: "on the plate",
    },
    Bound {
        field: "wiping.hover_m",
        value: |w| Some(w.hover_m),
        range: Interval::closed(0.0, 0.1, "m"),
        why: "above the surface, within reach",
    },
    Bound {
        field: "wiping.touchdown_speed_m_s",
        value: |w| Some(w.touchdown_speed_m_s),
        range: Interval::above(0.0, 0.5, "m/s"),
        why: "a touch-down the pad survives",
    },
    Bound {
        field: "wiping.k_c",
        value: |w| Some(w.k_c),
        range: Interval::closed(0.0, 1.0, ""),
        why: "eq. 6's adaptation rate",
    },
    Bound {
        field: "wiping.k_f",
        value: |w| Some(w.k_f),
        range: Interval::closed(0.0, 100.0, "1/N"),
        why: "eq. 6's force gain",
    },
    Bound {
        field: "wiping.d_f",
        value: |w| Some(w.d_f),
        range: Interval::closed(0.0, 10.0, "s/N"),
        why: "eq. 6's force-rate gain",
    },
    Bound {
        field: "wiping.coupling_scale",
        value: |w| Some(w.coupling_scale),
        range: Interval::above(0.0, 100.0, ""),
        why: "eq. 4's scale of the coupling",
    },
    Bound {
        field: "wiping.lwpr_init_d",
        value: |w| Some(w.lwpr_init_d),
        range: Interval::above(0.0, 1e5, "1/m^2"),
        why: "a receptive field's width, down to 3 mm",
    },
    Bound {
        field: "wiping.lwpr_detail_d",
        value: |w| Some(w.lwpr_detail_d),
        range: Interval::closed(0.0, 1e5, "1/m^2"),
        why: "0: no detail model",
    },
    Bound {
        field: "wiping.leader_time_constant_s",
        value: |w| Some(w.leader_time_constant_s),
        range: Interval::closed(0.005, 2.0, "s"),
        why: "from five control ticks to a leader slower than any surface motion",
    },
    Bound {
        field: "wiping.lwpr_input_range_m",
        value: |w| Some(w.lwpr_input_range_m),
        range: Interval::closed(0.001, 1.0, "m"),
        why: "the contact positions' spread",
    },
    Bound {
        field: "wiping.ilc_bins_per_period",
        value: |w| Some(w.ilc_bins_per_period as f64),
        range: Interval::closed(1.0, 10_000.0, ""),
        why: "",
    },
    Bound {
        field: "wiping.ilc_smoothing_bins",
        value: |w| Some(w.ilc_smoothing_bins as f64),
        range: Interval::closed(0.0, 1000.0, ""),
        why: "",
    },
    Bound {
        field: "wiping.world_kp_m_per_n",
        value: |w| Some(w.world_kp_m_per_n),
        range: Interval::closed(0.0, 1.0, "m/N"),
        why: "",
    },
    Bound {
        field: "wiping.world_ki_m_per_ns",
        value: |w| Some(w.world_ki_m_per_ns),
        range: Interval::closed(0.0, 10.0, "m/(N s)"),
        why: "",
    },
    Bound {
        field: "wiping.world_rate_limit_m_s",
        value: |w| Some(w.world_rate_limit_m_s),
        range: Interval::above(0.0, 1.0, "m/s"),
        why: "",
    },
    Bound {
        field: "wiping.impedance_pi_kp_m_per_n",
        value: |w| Some(w.impedance_pi_kp_m_per_n),
        range: Interval::closed(0.0, 1.0, "m/N"),
        why: "",
    },
    Bound {
        field: "wiping.impedance_pi_ki_m_per_ns",
        value: |w| Some(w.impedance_pi_ki_m_per_ns),
        range: Interval::closed(0.0, 10.0, "m/(N s)"),
        why: "",
    },
    Bound {
        field: "wiping.impedance_pi_rate_limit_m_s",
        value: |w| Some(w.impedance_pi_rate_limit_m_s),
        range: Interval::above(0.0, 1.0, "m/s"),
        why: "",
    },
    Bound {
        field: "wiping.impedance_pi_normal_blend",
        value: |w| Some(w.impedance_pi_normal_blend),
        range: Interval::closed(0.0, 1.0, ""),
        why: "a weight",
    },
    Bound {
        field: "wiping.impedance_pi_filter_accel_m_s2",
        value: |w| Some(w.impedance_pi_filter_accel_m_s2),
        range: Interval::above(0.0, 1000.0, "m/s^2"),
        why: "",
    },
    Bound {
        field: "wiping.ilc_lead_s",
        value: |w| Some(w.ilc_lead_s),
        range: Interval::closed(0.0, 1.0, "s"),
        why: "",
    },
    Bound {
        field: "wiping.fixed_offset_depth_m",
        value: |w| Some(w.fixed_offset_depth_m),
        range: Interval::closed(0.0, 0.05, "m"),
        why: "within the pad's travel",
    },
    Bound {
        field: "wiping.align_gain",
        value: |w| Some(w.align_gain),
        range: Interval::closed(0.0, 100.0, ""),
        why: "",
    },
    Bound {
        field: "wiping.align_limit_deg",
        value: |w| Some(w.align_limit_deg),
        range: Interval::closed(0.0, 45.0, "deg"),
        why: "",
    },
    Bound {
        field: "wiping.align_cutoff_hz",
        value: |w| Some(w.align_cutoff_hz),
        range: Interval::closed(0.1, 50.0, "Hz"),
        why: "",
    },
    Bound {
        field: "wiping.ilc_gain",
        value: |w| Some(w.ilc_gain),
        range: Interval::above(0.0, 1.0, ""),
        why: "a learning rate",
    },
    Bound {
        field: "wiping.lwpr_init_lambda",
        value: |w| Some(w.lwpr_init_lambda),
        range: Interval::above(0.0, 1.0, ""),
        why: "a forgetting factor",
    },
    Bound {
        field: "wiping.lwpr_final_lambda",
        value: |w| Some(w.lwpr_final_lambda),
        range: Interval::above(0.0, 1.0, ""),
        why: "a forgetting factor",
    },
    Bound {
        field: "wiping.lwpr_detail_lambda",
        value: |w| Some(w.lwpr_detail_lambda),
        range: Interval::above(0.0, 1.0, ""),
        why: "a forgetting factor",
    },
];

/// What a wiping run's length is made of (for messages).
pub const RUN_LENGTH: &str =
    "wiping.executions x (scene.approach_time_s + (wiping.periods + 1) x wiping.period_s)";

/// Checks the `[wiping]` table: every range, then the fields that must fit together. A
/// wiping run's length follows from its table, so `duration_s` is refused.
pub fn validate(w: &WipingConfig, duration_s: Option<f64>) -> Result<(), FieldError> {
    if duration_s.is_some() {
        return Err(FieldError::new(
            "duration_s",
            Problem::NotUsed(
                "a wiping run lasts wiping.executions x (scene.approach_time_s + (wiping.periods + 1) x wiping.period_s); remove it",
            ),
        ));
    }
    field::check(w, BOUNDS)?;
    if let Some(l) = w.force_limit_n {
        if l <= w.force_target_n {
            return Err(FieldError::new(
                "wiping.force_limit_n",
                Problem::Conflict(format!(
                    "must exceed the target force `wiping.force_target_n` ({}) (got {l})",
                    w.force_target_n
                )),
            ));
        }
    }
    if w.lwpr_detail_d > 0.0 && w.lwpr_detail_d < w.lwpr_init_d {
        return Err(FieldError::new(
            "wiping.lwpr_detail_d",
            Problem::Conflict(format!(
                "must be 0 (no detail model) or at least `wiping.lwpr_init_d` ({}): the \
                 detail's fields are the narrower (got {})",
                w.lwpr_init_d, w.lwpr_detail_d
            )),
        ));
    }
    Ok(())
}

/// Simulated seconds of one execution: the approach, the touch-down period and the
/// counted periods.
pub fn seconds_per_execution(w: &WipingConfig, approach_time_s: f64) -> f64 {
    approach_time_s + (w.periods + 1) as f64 * w.period_s
}

/// Control ticks of one execution at `control_dt` s per tick: the approach and the
/// oscillations, as the controller counts them ([`controllers::wiping::run_ticks`]).
pub fn ticks_per_execution(w: &WipingConfig, approach_time_s: f64, control_dt: f64) -> usize {
    let (approach, oscillations) = controllers::wiping::run_ticks(w, approach_time_s, control_dt);
    approach + oscillations
}

/// The wiping method `w.method` with the primitives learned from the demonstration (and
/// the learned state of an earlier run where `wiping.coupling_model_in` names one), and
/// its plan.
pub fn build(w: &WipingConfig, c: Common, files: TaskFiles<'_>) -> Result<Built> {
    let primitives = learn_primitives(w, files)?;
    let demonstration = primitives
        .demonstration
        .iter()
        .enumerate()
        .map(|(i, d)| DemoPeriod {
            period: i as u32 + 1,
            start_s: d.start_s,
            end_s: d.end_s,
            duration_s: d.end_s - d.start_s,
            amplitude_m: d.amplitude_m,
        })
        .collect();
    let setup = WipingSetup {
        config: w.clone(),
        impedance: c.impedance,
        approach_time_s: c.approach_time_s,
        lowpass_hz: c.lowpass_hz,
        robot: c.robot,
        primitives,
        leader: c.leader,
    };
    let learned = files
        .coupling_model_in
        .map(|f| read_learned(files.scenario, f))
        .transpose()?;
    Ok(Built {
        controller: controller(w, setup, learned.as_ref(), files.scenario)?,
        plan: plan(w, c.approach_time_s, c.robot.control_dt),
        demonstration,
    })
}

/// The wiping task's plan: its executions of the approach and the pattern, its force
/// limit, periods reported.
pub fn plan(w: &WipingConfig, approach_time_s: f64, control_dt: f64) -> TaskPlan {
    TaskPlan {
        executions: w.executions,
        ticks_per_execution: ticks_per_execution(w, approach_time_s, control_dt),
        force_target_n: w.force_target_n,
        force_limit_n: Some(w.force_limit()),
        periodic: true,
    }
}

/// The method's controller: the one place a new method is added.
fn controller(
    w: &WipingConfig,
    setup: WipingSetup,
    learned: Option<&(&Path, String)>,
    scenario: &Path,
) -> Result<Box<dyn Controller + Send>> {
    let model_error = |path: &Path, e: controllers::ControllerError| Error::Input {
        scenario: scenario.to_path_buf(),
        field: "wiping.coupling_model_in",
        path: path.to_path_buf(),
        source: e.into(),
    };
    if let (Some((path, _)), false) = (learned, w.method.learns()) {
        return Err(Error::Input {
            scenario: scenario.to_path_buf(),
            field: "wiping.coupling_model_in",
            path: path.to_path_buf(),
            source: format!(
                "method `{}` learns no coupling, so this file would be ignored; remove the field, \
                 or choose `ccdmp_lwpr`, `ccdmp_lwpr_detail` or `world_dmp_lwpr` (an LWPR \
                 model) or `phase_ilc` (a phase table)",
                w.method
            )
            .into(),
        });
    }
    Ok(match w.method {
        Method::CcdmpLwpr | Method::CcdmpLwprDetail | Method::WorldDmpLwpr => {
            let detail = w.method == Method::CcdmpLwprDetail;
            let memory = match learned {
                Some((path, text)) => CouplingMemory::Lwpr {
                    model: ccdmp::coupling_model_from_json(text)
                        .map_err(|e| model_error(path, e))?,
                    learn: w.learn,
                },
                None if w.learn => CouplingMemory::Lwpr {
                    model: ccdmp::new_coupling_model(&setup, detail),
                    learn: true,
                },
                None => CouplingMemory::Cold,
            };
            let frame = if w.method == Method::WorldDmpLwpr {
                LeaderFrame::FixedAtStart
            } else {
                LeaderFrame::Tracked
            };
            Box::new(CcDmpWiping::new(setup, memory).with_frame(frame))
        }
        Method::Ccdmp => Box::new(CcDmpWiping::new(setup, CouplingMemory::Cold)),
        Method::PhaseIlc => {
            let table = match learned {
                Some((path, text)) => {
                    memory::phase_table_from_json(text).map_err(|e| model_error(path, e))?
                }
                None => PhaseTable::new(
                    w.ilc_bins_per_period,
                    w.ilc_gain,
                    w.ilc_smoothing_bins,
                    setup.oscillations(),
                )
                .with_lead(
                    (w.ilc_lead_s * w.ilc_bins_per_period as f64 / w.period_s).round() as usize,
                ),
            };
            let memory = CouplingMemory::Phase {
                table,
                learn: w.learn,
            };
            Box::new(CcDmpWiping::new(setup, memory))
        }
        Method::FixedOffset => {
            let coupling = w.fixed_offset_depth_m / setup.metres_per_coupling();
            Box::new(CcDmpWiping::new(setup, CouplingMemory::Fixed { coupling }))
        }
        Method::WorldDmpForce => Box::new(WorldDmpForce::new(setup)),
        Method::ImpedancePi => Box::new(ImpedancePi::new(setup)),
    })
}

fn read_learned<'a>(scenario: &Path, file: &'a Path) -> Result<(&'a Path, String)> {
    std::fs::read_to_string(file)
        .map(|text| (file, text))
        .map_err(|e| Error::Input {
            scenario: scenario.to_path_buf(),
            field: "wiping.coupling_model_in",
            path: file.to_path_buf(),
            source: e.into(),
        })
}

fn learn_primitives(w: &WipingConfig, files: TaskFiles<'_>) -> Result<WipingPrimitives> {
    let file = files
        .demonstration
        .expect("wiping scenarios resolve a demonstration");
    let here = |source: Box<dyn std::error::Error + Send + Sync>| Error::Input {
        scenario: files.scenario.to_path_buf(),
        field: "wiping.demonstration",
        path: file.clone(),
        source,
    };
    let demo = Demonstration::from_csv_path(file).map_err(|e| here(e.into()))?;
    WipingPrimitives::learn(&demo, w.period_s, w.amplitude_m).map_err(|e| here(e.into()))
}
