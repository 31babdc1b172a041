//! Builds the controller a scenario asks for: the press controller, or the wiping method
//! of `wiping.method` with the primitives learned from the scenario's demonstration and,
//! when given, the learned state of an earlier run (`wiping.coupling_model_in`).

use std::path::Path;

use cc_dmp::Demonstration;
use controllers::wiping::{
    ccdmp, memory, CcDmpWiping, CouplingMemory, ImpedancePi, LeaderFrame, Method, PhaseTable,
    WipingConfig, WipingPrimitives, WipingSetup, WorldDmpForce,
};
use controllers::{Controller, PressConfig, PressController, RobotInfo};

use crate::error::{Error, Result};
use crate::record::DemoPeriod;
use crate::scenario::LoadedScenario;

/// The press task's controller.
pub fn press(ls: &LoadedScenario, p: &PressConfig, robot: RobotInfo) -> PressController {
    let sc = &ls.scenario;
    PressController::new(
        p.clone(),
        sc.impedance.gains(),
        sc.scene.approach_time_s,
        sc.wrist.lowpass_hz,
        robot,
    )
}

/// A wiping method's controller and the periods found in the demonstration.
pub struct WipingController {
    /// The controller.
    pub controller: Box<dyn Controller + Send>,
    /// What the demonstration held (for `demonstration.csv`).
    pub demonstration: Vec<DemoPeriod>,
    /// Control ticks per execution (approach, touch-down period, counted periods).
    pub ticks_per_execution: usize,
}

/// The wiping method `w.method` for the scenario.
pub fn wiping(ls: &LoadedScenario, w: &WipingConfig, robot: RobotInfo) -> Result<WipingController> {
    let sc = &ls.scenario;
    let primitives = learn_primitives(ls, w)?;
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
        impedance: sc.impedance.gains(),
        approach_time_s: sc.scene.approach_time_s,
        lowpass_hz: sc.wrist.lowpass_hz,
        robot,
        primitives,
    };
    let ticks_per_execution = setup.approach_ticks() + setup.wiping_ticks();
    let learned = ls
        .coupling_model_in
        .as_deref()
        .map(|f| read_learned(ls, f))
        .transpose()?;
    let model_error = |path: &Path, e: controllers::ControllerError| Error::Input {
        scenario: ls.file.clone(),
        field: "wiping.coupling_model_in",
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    if let (Some((path, _)), false) = (&learned, w.method.learns()) {
        return Err(Error::Input {
            scenario: ls.file.clone(),
            field: "wiping.coupling_model_in",
            path: path.to_path_buf(),
            message: format!(
                "method `{}` learns no coupling, so this file would be ignored; remove the field, \
                 or choose `ccdmp_lwpr`, `ccdmp_lwpr_detail` or `world_dmp_lwpr` (an LWPR \
                 model) or `phase_ilc` (a phase table)",
                w.method
            ),
        });
    }
    let controller: Box<dyn Controller + Send> = match w.method {
        Method::CcdmpLwpr | Method::CcdmpLwprDetail | Method::WorldDmpLwpr => {
            let detail = w.method == Method::CcdmpLwprDetail;
            let memory = match &learned {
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
            let table = match &learned {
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
    };
    Ok(WipingController {
        controller,
        demonstration,
        ticks_per_execution,
    })
}

fn read_learned<'a>(ls: &LoadedScenario, file: &'a Path) -> Result<(&'a Path, String)> {
    std::fs::read_to_string(file)
        .map(|text| (file, text))
        .map_err(|e| Error::Input {
            scenario: ls.file.clone(),
            field: "wiping.coupling_model_in",
            path: file.to_path_buf(),
            message: e.to_string(),
        })
}

fn learn_primitives(ls: &LoadedScenario, w: &WipingConfig) -> Result<WipingPrimitives> {
    let file = ls
        .demonstration
        .as_ref()
        .expect("wiping scenarios resolve a demonstration");
    let here = |message: String| Error::Input {
        scenario: ls.file.clone(),
        field: "wiping.demonstration",
        path: file.clone(),
        message,
    };
    let demo = Demonstration::from_csv_path(file).map_err(|e| here(e.to_string()))?;
    WipingPrimitives::learn(&demo, w.period_s, w.amplitude_m).map_err(|e| here(e.to_string()))
}
