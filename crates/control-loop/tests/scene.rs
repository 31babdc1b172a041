//! Tests against the real MuJoCo engine and the project's scene (`models/`).

use std::path::{Path, PathBuf};

use approx::assert_relative_eq;
use control_loop::{Observation, Rates, Scene, SceneError, Simulation};
use controllers::WristCompensation;
use nalgebra::Vector3;

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models")
}

fn scene_file() -> PathBuf {
    models().join("wiping_scene.xml")
}

/// Copies the model folder into a temporary one, with every `from` replaced by `to` in
/// all its files (`file` must contain it).
fn edited_models(file: &str, from: &str, to: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "control-loop-test-{}-{}",
        std::process::id(),
        to.replace(|c: char| !c.is_alphanumeric(), "_")
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for entry in std::fs::read_dir(models()).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "xml") {
            let mut text = std::fs::read_to_string(&p).unwrap();
            if p.file_name().unwrap() == file {
                assert!(text.contains(from), "{file} has no `{from}` to edit");
            }
            text = text.replace(from, to);
            std::fs::write(dir.join(p.file_name().unwrap()), text).unwrap();
        }
    }
    dir
}

#[test]
fn the_shipped_scene_resolves_every_name() {
    let scene = Scene::load(&scene_file(), None).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        scene.ids.tool_mass > 0.1 && scene.ids.tool_mass < 2.0,
        "tool mass {}",
        scene.ids.tool_mass
    );
    assert_eq!(
        scene.ids.torque_limits,
        [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    );
}

#[test]
fn a_missing_sensor_is_reported_at_load_time() {
    let dir = edited_models(
        "scene_contact.xml",
        "name=\"wrist_force\"",
        "name=\"wrist_forc\"",
    );
    let err = Scene::load(&dir.join("wiping_scene.xml"), None)
        .err()
        .expect("load must fail");
    match &err {
        SceneError::MissingName { kind, name, file } => {
            assert_eq!(*kind, "sensor");
            assert_eq!(name, "wrist_force");
            assert!(file.ends_with("wiping_scene.xml"));
        }
        other => panic!("expected MissingName, got {other:?}"),
    }
    assert!(err.to_string().contains("wrist_force"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_missing_site_is_reported_at_load_time() {
    // Renamed everywhere (the tcp_pos sensor refers to it too), so MuJoCo accepts the
    // model and only our contract is broken.
    let dir = edited_models("wiping_tool.xml", "\"tcp\"", "\"tool_tip\"");
    let err = Scene::load(&dir.join("wiping_scene.xml"), None)
        .err()
        .expect("load must fail");
    assert!(
        matches!(&err, SceneError::MissingName { kind: "site", name, .. } if name == "tcp"),
        "{err:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_missing_motor_is_reported_at_load_time() {
    let dir = edited_models("panda_arm.xml", "name=\"motor5\"", "name=\"motor_5\"");
    let err = Scene::load(&dir.join("wiping_scene.xml"), None)
        .err()
        .expect("load must fail");
    assert!(
        matches!(&err, SceneError::MissingName { kind: "actuator", name, .. } if name == "motor5"),
        "{err:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn control_rate_must_divide_physics_rate() {
    let rates = Rates {
        physics_hz: 1000.0,
        control_hz: 300.0,
    };
    assert!(Simulation::load(&scene_file(), rates).is_err());
}

/// The sign convention of `controllers::wrist::SENSOR_SIGN`: with the arm held still
/// in its home posture and the pad free, the wrist reading rotated into the world is the
/// weight of everything below the sensor, and the compensated external force vanishes.
#[test]
fn wrist_reading_at_rest_is_tool_weight() {
    let rates = Rates::default();
    let mut sim = Simulation::load(&scene_file(), rates).unwrap();
    // The wrist turned 0.6 rad off the home posture, so the tool's weight has a moment.
    let mut obs = Observation::default();
    sim.observe(&mut obs);
    let mut q = obs.q;
    q[5] += 0.6;
    sim.set_arm_posture(&q);
    // Hold the arm by gravity compensation until the pad spring settles.
    for _ in 0..500 {
        sim.observe(&mut obs);
        let tau = obs.bias - obs.dq * 5.0;
        sim.apply_torques(&tau);
        sim.advance().unwrap();
    }
    sim.observe(&mut obs);
    let truth = sim.contact_truth(nalgebra::Point3::origin());
    assert!(
        !truth.in_contact,
        "the pad must be free in the home posture"
    );
    let m = sim.ids().tool_mass;
    let g = Vector3::new(0.0, 0.0, -9.81);
    let reading_world = obs.wrist_frame * obs.wrist_force;
    // Tolerance 2 mN: the arm drifts slowly under pure gravity compensation, and the
    // tool's acceleration (m a) enters the reading; 2 mN bounds a = 7 mm/s^2 at 0.3 kg.
    assert_relative_eq!(
        reading_world,
        controllers::wrist::SENSOR_SIGN * m * g,
        epsilon = 2e-3
    );
    let (tool_com, tcp_offset) = sim.tool_geometry();
    let comp = WristCompensation {
        tool_mass: m,
        gravity: g,
        bias: Vector3::zeros(),
        tool_com,
        tcp_offset,
        torque_bias: Vector3::zeros(),
    };
    assert!(
        comp.external_force(&obs.wrist_force, &obs.wrist_frame)
            .norm()
            < 2e-3
    );
    // The torque channels: the weight's moment about the sensor, from the tool's centre of
    // mass, leaves no moment about the tcp. Tolerance 0.2 mN m: the 2 mN above times the
    // 9 cm to the tcp, plus the pad's sag moving its centre of mass by a fraction of a mm.
    let moment = comp.external_torque_at_tcp(&obs.wrist_force, &obs.wrist_torque, &obs.wrist_frame);
    assert!(
        moment.norm() < 2e-4,
        "free-air moment about the tcp {moment:?} N m"
    );
    assert!(
        obs.wrist_torque.norm() > 5e-3,
        "the weight's moment must be in the reading (else the test proves nothing): {:?}",
        obs.wrist_torque
    );
}

/// The ground truth is MuJoCo's own: the normal force summed from `mj_contactForce`
/// (what [`Simulation::contact_truth`] reports) equals the scene's `contact` sensor
/// (`reduce="netforce"`) projected on the surface normal, while the arm presses the pad
/// onto the surface with a plain impedance target 1 cm below it.
/// Presses the pad 1 cm into the surface under a Cartesian impedance law for `ticks`
/// control ticks.
fn press(sim: &mut Simulation, ticks: usize) {
    press_with(sim, ticks, |sim| sim.advance().unwrap());
}

/// [`press`], with `advance` stepping each control period's physics.
fn press_with(sim: &mut Simulation, ticks: usize, mut advance: impl FnMut(&mut Simulation)) {
    use controllers::{CartesianImpedance, ImpedanceGains, PoseTarget};
    use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

    let mut obs = Observation::default();
    sim.observe(&mut obs);
    let controller = CartesianImpedance::new(ImpedanceGains::default(), obs.q);
    let down = UnitQuaternion::rotation_between(
        &(obs.tcp.rotation * Vector3::z()),
        &-obs.surface.normal(),
    )
    .unwrap()
        * obs.tcp.rotation;
    let below = obs.surface.pose * Point3::new(0.0, 0.0, -0.01);
    let target = PoseTarget::at_rest(Isometry3::from_parts(
        Translation3::from(below.coords),
        down,
    ));
    let mut tau = control_loop::JointVector::zeros();
    for _ in 0..ticks {
        sim.observe(&mut obs);
        controller.torques_into(&obs, &target, &mut tau);
        sim.apply_torques(&tau);
        advance(sim);
    }
}

#[test]
fn contact_truth_matches_the_contact_sensor() {
    use mujoco_rs::prelude::*;
    use nalgebra::Point3;

    let mut sim = Simulation::load(&scene_file(), Rates::default()).unwrap();
    let sensor = sim
        .scene()
        .model()
        .name_to_id(MjtObjBase::mjOBJ_SENSOR, "contact_force")
        .expect("the scene has a contact_force sensor");
    let adr = sim.scene().model().sensor_adr()[sensor] as usize;
    press(&mut sim, 1500);
    let truth = sim.contact_truth(Point3::origin());
    assert!(
        truth.in_contact && truth.normal_force > 1.0,
        "pressing: {truth:?}"
    );
    let s = sim.scene().data.sensordata();
    let sensor_force = Vector3::new(s[adr], s[adr + 1], s[adr + 2]);
    let normal = truth.surface_pose.rotation * Vector3::z();
    // The sensor reports the force from geom1 (pad) on geom2 (surface), so its normal
    // component is minus ours. Both are computed from the same solver result, so they
    // must agree to rounding (1e-9 N).
    assert_relative_eq!(
        -sensor_force.dot(&normal),
        truth.normal_force,
        epsilon = 1e-9
    );
}

/// The arm loads alone (as a Menagerie robot file does), and its geoms come in two
/// classes: drawn ones that never touch anything (contype 0, group 2) and collision ones of
/// the same shapes, hidden (group 3), that meet only the surface (contype 2); every link
/// body has one of each.
#[test]
fn the_arm_loads_alone_with_separate_visual_and_collision_geoms() {
    use mujoco_rs::prelude::*;
    let arm = MjModel::from_xml(models().join("panda_arm.xml")).unwrap_or_else(|e| panic!("{e}"));
    let (contype, group, body) = (arm.geom_contype(), arm.geom_group(), arm.geom_bodyid());
    let name = |b: i32| {
        arm.id_to_name(MjtObjBase::mjOBJ_BODY, b as usize)
            .unwrap_or("")
            .to_string()
    };
    let mut visual = std::collections::BTreeSet::new();
    let mut collision = std::collections::BTreeSet::new();
    for g in 0..contype.len() {
        match (contype[g], group[g]) {
            (0, 2) => visual.insert(name(body[g])),
            (2, 3) => collision.insert(name(body[g])),
            // The pad: its contact is the scene's explicit pair.
            (0, 1) => false,
            other => panic!("geom {g} of {}: contype and group {other:?}", name(body[g])),
        };
    }
    let links: std::collections::BTreeSet<String> = (0..8)
        .map(|i| format!("link{i}"))
        .chain(["tool".to_string()])
        .collect();
    assert_eq!(visual, links, "a drawn geom on every link");
    assert_eq!(collision, links, "a collision geom on every link");
    // Joint ranges in radians: the arm's own <compiler angle="radian"> holds alone.
    assert!((arm.jnt_range()[3][1] - (-0.0698)).abs() < 1e-9);
}

/// The simulated model leaves out the drawn-only geoms (contype and conaffinity 0: the
/// `visual` class), and they change nothing: a scene and its drawing
/// ([`Scene::drawing`], every geom of the file, what `scene.mjb` holds), pressed by the same
/// controller, reach the same state to the bit, and the contact forces with it. The
/// drawing holds every geom the file compiles to; the simulated model none of the
/// drawn-only ones.
#[test]
fn the_drawn_geoms_change_no_state() {
    use mujoco_rs::prelude::*;
    for file in [
        "wiping_scene.xml",
        "wiping_scene_dome.xml",
        "wiping_scene_cylinder.xml",
    ] {
        let path = models().join(file);
        let mut sim = Simulation::load(&path, Rates::default()).unwrap();
        let drawing = sim.scene().drawing().unwrap_or_else(|e| panic!("{e}"));
        let mut drawn = Simulation::new(drawing, Rates::default()).unwrap();
        let full = MjModel::from_xml(&path).unwrap();
        let geoms = |m: &MjModel| m.geom_contype().len();
        assert_eq!(geoms(drawn.scene().model()), geoms(&full), "{file}");
        let drawn_only = |m: &MjModel| {
            (0..geoms(m))
                .filter(|&g| m.geom_contype()[g] == 0 && m.geom_conaffinity()[g] == 0)
                .filter(|&g| m.geom_group()[g] == 2)
                .count()
        };
        assert!(drawn_only(&full) >= 9, "{file}: a drawn geom on every link");
        assert_eq!(drawn_only(sim.scene().model()), 0, "{file}");
        press(&mut sim, 800);
        press(&mut drawn, 800);
        let (a, b) = (&sim.scene().data, &drawn.scene().data);
        assert!(a.ncon() > 0, "{file}: pressing");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(a.qpos()), bits(b.qpos()), "{file}: qpos");
        assert_eq!(bits(a.qvel()), bits(b.qvel()), "{file}: qvel");
        assert_eq!(
            bits(a.sensordata()),
            bits(b.sensordata()),
            "{file}: sensors"
        );
    }
}

/// `Simulation::advance` computes the sensors at a control period's last physics step only:
/// at 10 kHz physics under a 1 kHz controller, a scene pressed through it and the same scene
/// pressed through plain `mj_step`s (every step's sensors computed) reach the same state to
/// the bit at every tick, and read the same sensors, the wrist's and the contact's among
/// them. The model's own flags are left as they were.
#[test]
fn sensors_between_ticks_change_no_state() {
    let rates = Rates {
        physics_hz: 10_000.0,
        control_hz: 1000.0,
    };
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for file in ["wiping_scene.xml", "wiping_scene_dome.xml"] {
        let path = models().join(file);
        let mut plain = Simulation::load(&path, rates).unwrap();
        let mut sim = Simulation::load(&path, rates).unwrap();
        assert_eq!(sim.substeps(), 10);
        let flags = sim.scene().data.model_opt().disableflags;
        let mut states = Vec::new();
        press_with(&mut plain, 600, |s| {
            s.step_bare();
            let d = &s.scene().data;
            states.push([bits(d.qpos()), bits(d.qvel()), bits(d.sensordata())]);
        });
        let mut tick = 0;
        press_with(&mut sim, 600, |s| {
            s.advance().unwrap();
            let d = &s.scene().data;
            let state = [bits(d.qpos()), bits(d.qvel()), bits(d.sensordata())];
            assert_eq!(state, states[tick], "{file}: tick {tick}");
            tick += 1;
        });
        assert_eq!(tick, 600);
        assert!(sim.scene().data.ncon() > 0, "{file}: pressing");
        assert_eq!(sim.scene().data.model_opt().disableflags, flags, "{file}");
    }
}
