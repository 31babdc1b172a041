//! Every controller tares the wrist sensor at rest, in free air, over the first
//! `Tare::TICKS` ticks of each execution (docs/sensing.md). That is a property of the
//! world, not of a method: in every execution of every world the pad must start clear of
//! the surface and stay clear while the arm holds still for the tare, or the tare takes a
//! contact force for the sensor's zero and every method presses that much too hard for the
//! whole execution (found in `wipe_translating`, world 7, execution 4: that world's posture
//! offset starts the pad 7.5 mm above the surface's mean, the surface moving +-2.4 cm along
//! its normal met it 0.04 s in, the tare took 0.85 N, and every method's converged error
//! read about 0.85 N there; `wipe_translating_fast` met it with 10 N).
//!
//! Each shipped scenario whose surface moves runs in worlds 1-40 of the standard preset,
//! each moving scene of the tuning set in the worlds the tuning runs it in (each execution
//! meeting the motion at a phase of its own), with the arm held at its start; MuJoCo's
//! contact between pad and surface must be zero through the tare window of every
//! execution.

mod support;

use control_loop::Simulation;
use controllers::{Command, Controller, ControllerError, Observation, Telemetry};
use harness::episode::Probe;
use nalgebra::Point3;

/// Holds the arm where each execution starts, as the lead-in does while it tares.
#[derive(Default)]
struct Hold {
    q: controllers::JointVector,
    telemetry: Telemetry,
}

impl Controller for Hold {
    fn reset(&mut self, _execution: usize, obs: &Observation) -> Result<(), ControllerError> {
        self.q = obs.q;
        Ok(())
    }

    fn tick(&mut self, obs: &Observation, command: &mut Command) {
        command.torques = support::hold_torques(obs, &self.q);
    }

    fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }
}

/// The largest pad-surface contact force of each execution.
#[derive(Default)]
struct Contact {
    most: Vec<f64>,
}

impl Probe for Contact {
    fn execution_started(&mut self, sim: &Simulation) {
        self.most
            .push(sim.contact_truth(Point3::origin()).normal_force.max(0.0));
    }

    fn controls_written(&mut self, sim: &Simulation) {
        let f = sim.contact_truth(Point3::origin()).normal_force;
        if let Some(m) = self.most.last_mut() {
            *m = m.max(f);
        }
    }
}

/// The largest contact force during the tare window of each of 4 executions of `file` in
/// world `seed`.
fn tare_contact(file: &std::path::Path, seed: u64, set: &[&str]) -> Vec<f64> {
    let mut ready = support::in_world(file, seed, set, 4, |_| controllers::Tare::TICKS + 1);
    let mut probe = Contact::default();
    ready
        .run_probed(&mut Hold::default(), None, &mut probe, &mut ())
        .unwrap();
    probe.most
}

#[test]
fn the_pad_is_in_free_air_for_the_tare_in_every_execution_of_every_world() {
    let root = scenario::project_root().join("scenarios");
    let mut files: Vec<(std::path::PathBuf, bool)> = Vec::new();
    for (dir, tuning) in [(root.clone(), false), (root.join("tuning"), true)] {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            let Ok(ls) = scenario::load(&p) else { continue };
            let s = &ls.scenario.surface;
            if ls.scenario.wiping().is_some()
                && (s.shift_amplitude_m > 0.0 || s.tilt_amplitude_deg > 0.0)
            {
                files.push((p, tuning));
            }
        }
    }
    files.sort();
    assert!(files.len() >= 8, "{files:?}");
    let mut touched = Vec::new();
    for (file, tuning) in &files {
        // The worlds each runs in: a tuning scene its protocol's; a shipped scenario the
        // report's and the gate's (1 to 10 by default, 1 to 8) and more.
        // (A tuning world at a corner of the preset has those ranges pinned.)
        let worlds: Vec<(u64, Vec<String>)> = if *tuning {
            studies::tune::TaskClass::OneArm
                .worlds()
                .iter()
                .map(|w| {
                    let set = w.corner.map_or_else(Vec::new, |c| {
                        c.overrides()
                            .iter()
                            .map(|(k, v)| format!("{k}={v}"))
                            .collect()
                    });
                    (w.seed, set)
                })
                .collect()
        } else {
            (1..=40).map(|k| (k, Vec::new())).collect()
        };
        for (seed, set) in worlds {
            let set: Vec<&str> = set.iter().map(String::as_str).collect();
            for (e, f) in tare_contact(file, seed, &set).iter().enumerate() {
                if *f > 0.0 {
                    let name = file.file_stem().unwrap().to_string_lossy();
                    touched.push(format!("{name} world {seed} execution {}: {f:.2} N", e + 1));
                }
            }
        }
    }
    assert!(touched.is_empty(), "the tare met the surface: {touched:#?}");
}
