//! What the simulated robot's sensors and fieldbus do to the truth before the controller
//! sees it, and to the command before the motors apply it.
//!
//! `control_loop::Simulation::observe` reads MuJoCo exactly; a real robot
//! does not. [`Sensors`] turns that exact observation into a measured one, seeded and
//! reproducible:
//!
//! - **wrist force/torque** ([`WristSensorModel`]): sampled at its own rate and held,
//!   delivered `latency_ms` late, with a per-run bias (an untared sensor; controllers tare
//!   it in free air before contact), a random-walk drift, Gaussian noise and quantisation;
//! - **perceived surface pose** ([`PerceptionModel`]): a tracker at `rate_hz`, `latency_ms`
//!   late, with position and orientation noise, a calibration bias fixed per run and
//!   occlusions (dropouts) during which it holds its last pose; its velocity is a finite
//!   difference over the last `velocity_window` samples, as a tracker's driver computes it;
//! - **joint encoders** ([`EncoderModel`]): positions quantised to the resolution, the
//!   tool pose moved to first order by the Jacobian times the quantisation error (the
//!   forward kinematics of the measured angles);
//! - **the command** ([`CommandDelay`]): applied `command_delay_ticks` control ticks late,
//!   as over a real fieldbus.
//!
//! Latencies are counted in control ticks (rounded to the nearest). [`SensingConfig::ideal`]
//! is the exact observation; [`SensingConfig::realistic`] is the default of every scenario,
//! its numbers stated field by field.

use controllers::field::{self, Bound, FieldError, Interval, Problem};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use controllers::{JointVector, Observation, SurfaceEstimate, ARM_DOF};

/// The wrist force/torque sensor. The realistic numbers are those of an ATI Mini45
/// (calibration SI-145-5) read through ATI's Net F/T box: its specification table gives a
/// resolution of 1/16 N in force and 1/752 N m in torque, and the Net F/T streams at up to
/// 7000 Hz over UDP. Bias and drift are not datasheet figures: they are stated assumptions
/// (an untared sensor is off by about a newton after mounting; thermal drift of the order
/// of 0.1 N per minute).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WristSensorModel {
    /// Gaussian white noise per force axis (N, standard deviation). Realistic: 1/16 N, the
    /// datasheet's resolution taken as its noise level.
    pub noise_force_n: f64,
    /// Gaussian white noise per torque axis (N m, standard deviation). Realistic: 1/752.
    pub noise_torque_nm: f64,
    /// Per-axis force offset drawn once per run (N, standard deviation): the sensor's zero
    /// before taring. Realistic: 1 N.
    pub bias_force_n: f64,
    /// Per-axis torque offset drawn once per run (N m, standard deviation). Realistic: 0.02.
    pub bias_torque_nm: f64,
    /// Random-walk drift of the force zero per axis (N per square-root second). Realistic:
    /// 0.01 (0.08 N standard deviation after a minute).
    pub drift_force_n_per_sqrt_s: f64,
    /// Random-walk drift of the torque zero per axis (N m per square-root second).
    /// Realistic: 2e-4.
    pub drift_torque_nm_per_sqrt_s: f64,
    /// Quantisation step of the force reading (N; 0 = none). Realistic: 1/16.
    pub resolution_force_n: f64,
    /// Quantisation step of the torque reading (N m; 0 = none). Realistic: 1/752.
    pub resolution_torque_nm: f64,
    /// Sample rate (Hz): a new reading every `1 / rate_hz`, held in between. At or above the
    /// control rate every tick gets a fresh one. Realistic: 7000.
    pub rate_hz: f64,
    /// Age of a reading when the controller gets it (ms). Realistic: 1 (UDP transport and
    /// buffering of the Net F/T: one 1 kHz control tick).
    pub latency_ms: f64,
}

/// The perception of the surface pose. The realistic numbers are those of a marker-based
/// motion-capture system (OptiTrack Prime 13 class: sub-millimetre marker accuracy, so a
/// rigid body of markers a few centimetres apart is good to about 0.3 mm and 0.2 degrees)
/// streamed at 100 Hz with 10 ms end-to-end latency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerceptionModel {
    /// Gaussian position noise per axis (mm, standard deviation). Realistic: 0.3.
    pub noise_mm: f64,
    /// Gaussian orientation noise per axis (degrees, standard deviation). Realistic: 0.2.
    pub noise_deg: f64,
    /// Update rate of the tracker (Hz); the last pose is held in between. Realistic: 100.
    pub rate_hz: f64,
    /// Age of a pose when the controller gets it (ms). Realistic: 10.
    pub latency_ms: f64,
    /// Samples spanned by the finite difference that estimates the surface's velocity
    /// (at least 1). Realistic: 10 (100 ms at 100 Hz: the 0.3 mm noise differenced over
    /// 100 ms is 4 mm/s; over one 10 ms sample it would be 42 mm/s).
    pub velocity_window: usize,
    /// Calibration error of the tracker against the robot's base, fixed per run: a
    /// translation of this length (mm) in a direction drawn from the seed. Default 0 (both
    /// presets); `[randomize] tracker_bias_mm` draws it per world (a hand-eye calibration
    /// is good to about 1-2 mm).
    #[serde(default)]
    pub bias_mm: f64,
    /// The rotation of that calibration error (degrees, about an axis drawn from the seed).
    /// Default 0; `[randomize] tracker_bias_deg` draws it (about 1 degree).
    #[serde(default)]
    pub bias_deg: f64,
    /// Occlusions: mean number per second (a Poisson process; 0 = none, the presets'). While
    /// occluded the tracker sends nothing and the controller keeps its last pose.
    #[serde(default)]
    pub dropout_rate_hz: f64,
    /// Shortest occlusion (ms). Default 100 (a hand or the arm crossing a marker).
    #[serde(default = "default_dropout_min_ms")]
    pub dropout_min_ms: f64,
    /// Longest occlusion (ms); each lasts a uniform draw between the two. Default 300.
    #[serde(default = "default_dropout_max_ms")]
    pub dropout_max_ms: f64,
}

fn default_dropout_min_ms() -> f64 {
    100.0
}

fn default_dropout_max_ms() -> f64 {
    300.0
}

impl PerceptionModel {
    /// A tracker with no calibration error and no occlusions: the rest as given.
    const fn unbiased(
        noise_mm: f64,
        noise_deg: f64,
        rate_hz: f64,
        latency_ms: f64,
        velocity_window: usize,
    ) -> Self {
        PerceptionModel {
            noise_mm,
            noise_deg,
            rate_hz,
            latency_ms,
            velocity_window,
            bias_mm: 0.0,
            bias_deg: 0.0,
            dropout_rate_hz: 0.0,
            dropout_min_ms: 100.0,
            dropout_max_ms: 300.0,
        }
    }
}

/// The joint encoders.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderModel {
    /// Quantisation step of the joint angles (rad; 0 = exact). Realistic: 2 pi / 2^19, a
    /// 19-bit absolute encoder on the joint.
    pub resolution_rad: f64,
}

/// Every sensor model of the simulated robot, and the fieldbus delay of the command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensingConfig {
    /// Seed of every random draw (bias, drift, noise); the same seed gives the same run.
    pub seed: u64,
    /// The wrist force/torque sensor.
    pub wrist: WristSensorModel,
    /// The perception of the surface pose.
    pub perception: PerceptionModel,
    /// The joint encoders.
    pub encoders: EncoderModel,
    /// Control ticks between computing a torque command and the motors applying it.
    /// Realistic: 1, as over a real fieldbus (a Franka's FCI applies a command in the next
    /// 1 kHz cycle; the scenarios' default control rate is that 1 kHz).
    pub command_delay_ticks: usize,
}

impl SensingConfig {
    /// The exact observation, applied at once: what the simulator knows.
    pub fn ideal() -> SensingConfig {
        SensingConfig {
            seed: 1,
            wrist: WristSensorModel {
                noise_force_n: 0.0,
                noise_torque_nm: 0.0,
                bias_force_n: 0.0,
                bias_torque_nm: 0.0,
                drift_force_n_per_sqrt_s: 0.0,
                drift_torque_nm_per_sqrt_s: 0.0,
                resolution_force_n: 0.0,
                resolution_torque_nm: 0.0,
                rate_hz: f64::INFINITY,
                latency_ms: 0.0,
            },
            perception: PerceptionModel::unbiased(0.0, 0.0, f64::INFINITY, 0.0, 1),
            encoders: EncoderModel {
                resolution_rad: 0.0,
            },
            command_delay_ticks: 0,
        }
    }

    /// The realistic default (see each model's documentation for where the numbers come
    /// from).
    pub fn realistic() -> SensingConfig {
        SensingConfig {
            seed: 1,
            wrist: WristSensorModel {
                noise_force_n: 1.0 / 16.0,
                noise_torque_nm: 1.0 / 752.0,
                bias_force_n: 1.0,
                bias_torque_nm: 0.02,
                drift_force_n_per_sqrt_s: 0.01,
                drift_torque_nm_per_sqrt_s: 2e-4,
                resolution_force_n: 1.0 / 16.0,
                resolution_torque_nm: 1.0 / 752.0,
                rate_hz: 7000.0,
                latency_ms: 1.0,
            },
            perception: PerceptionModel::unbiased(0.3, 0.2, 100.0, 10.0, 10),
            encoders: EncoderModel {
                resolution_rad: std::f64::consts::TAU / f64::from(1u32 << 19),
            },
            command_delay_ticks: 1,
        }
    }

    /// Checks every field against [`SENSING_BOUNDS`]; the error names it
    /// (`sensing.wrist.noise_force_n`).
    pub fn validate(&self) -> Result<(), FieldError> {
        field::check(self, SENSING_BOUNDS)?;
        let p = &self.perception;
        if p.dropout_max_ms < p.dropout_min_ms {
            return Err(FieldError::new(
                "sensing.perception.dropout_max_ms",
                Problem::Conflict(format!(
                    "must be at least `sensing.perception.dropout_min_ms` ({}) (got {})",
                    p.dropout_min_ms, p.dropout_max_ms
                )),
            ));
        }
        Ok(())
    }
}

/// The ranges of the `[sensing]` table's fields.
pub const SENSING_BOUNDS: &[Bound<SensingConfig>] = &[
    Bound {
        field: "sensing.wrist.noise_force_n",
        value: |s| Some(s.wrist.noise_force_n),
        range: Interval::at_least(0.0, "N"),
        why: "",
    },
    Bound {
        field: "sensing.wrist.noise_torque_nm",
        value: |s| Some(s.wrist.noise_torque_nm),
        range: Interval::at_least(0.0, "N m"),
        why: "",
    },
    Bound {
        field: "sensing.wrist.bias_force_n",
        value: |s| Some(s.wrist.bias_force_n),
        range: Interval::at_least(0.0, "N"),
        why: "",
    },
    Bound {
        field: "sensing.wrist.bias_torque_nm",
        value: |s| Some(s.wrist.bias_torque_nm),
        range: Interval::at_least(0.0, "N m"),
        why: "",
    },
    Bound {
        field: "sensing.wrist.drift_force_n_per_sqrt_s",
        value: |s| Some(s.wrist.drift_force_n_per_sqrt_s),
        range: Interval::at_least(0.0, "N/sqrt(s)"),
        why: "",
    },
    Bound {
        field: "sensing.wrist.drift_torque_nm_per_sqrt_s",
        value: |s| Some(s.wrist.drift_torque_nm_per_sqrt_s),
        range: Interval::at_least(0.0, "N m/sqrt(s)"),
        why: "",
    },
    Bound {
        field: "sensing.wrist.resolution_force_n",
        value: |s| Some(s.wrist.resolution_force_n),
        range: Interval::at_least(0.0, "N"),
        why: "",
    },
    Bound {
        field: "sensing.wrist.resolution_torque_nm",
        value: |s| Some(s.wrist.resolution_torque_nm),
        range: Interval::at_least(0.0, "N m"),
        why: "",
    },
    Bound {
        field: "sensing.wrist.rate_hz",
        value: |s| Some(s.wrist.rate_hz),
        range: Interval::above(0.0, f64::INFINITY, "Hz"),
        why: "inf: a sample every tick",
    },
    Bound {
        field: "sensing.wrist.latency_ms",
        value: |s| Some(s.wrist.latency_ms),
        range: Interval::closed(0.0, 1000.0, "ms"),
        why: "a latency above 1000 ms is not a sensor",
    },
    Bound {
        field: "sensing.perception.noise_mm",
        value: |s| Some(s.perception.noise_mm),
        range: Interval::at_least(0.0, "mm"),
        why: "",
    },
    Bound {
        field: "sensing.perception.noise_deg",
        value: |s| Some(s.perception.noise_deg),
        range: Interval::at_least(0.0, "deg"),
        why: "",
    },
    Bound {
        field: "sensing.perception.rate_hz",
        value: |s| Some(s.perception.rate_hz),
        range: Interval::above(0.0, f64::INFINITY, "Hz"),
        why: "inf: a sample every tick",
    },
    Bound {
        field: "sensing.perception.latency_ms",
        value: |s| Some(s.perception.latency_ms),
        range: Interval::closed(0.0, 1000.0, "ms"),
        why: "a latency above 1000 ms is not a sensor",
    },
    Bound {
        field: "sensing.perception.velocity_window",
        value: |s| Some(s.perception.velocity_window as f64),
        range: Interval::closed(1.0, 1000.0, "samples"),
        why: "",
    },
    Bound {
        field: "sensing.perception.bias_mm",
        value: |s| Some(s.perception.bias_mm),
        range: Interval::closed(0.0, 50.0, "mm"),
        why: "a calibration, not a mistake",
    },
    Bound {
        field: "sensing.perception.bias_deg",
        value: |s| Some(s.perception.bias_deg),
        range: Interval::closed(0.0, 10.0, "deg"),
        why: "a calibration, not a mistake",
    },
    Bound {
        field: "sensing.perception.dropout_rate_hz",
        value: |s| Some(s.perception.dropout_rate_hz),
        range: Interval::closed(0.0, 10.0, "Hz"),
        why: "",
    },
    Bound {
        field: "sensing.perception.dropout_min_ms",
        value: |s| Some(s.perception.dropout_min_ms),
        range: Interval::at_least(0.0, "ms"),
        why: "",
    },
    Bound {
        field: "sensing.perception.dropout_max_ms",
        value: |s| Some(s.perception.dropout_max_ms),
        range: Interval::closed(0.0, 10_000.0, "ms"),
        why: "",
    },
    Bound {
        field: "sensing.encoders.resolution_rad",
        value: |s| Some(s.encoders.resolution_rad),
        range: Interval::at_least(0.0, "rad"),
        why: "",
    },
    Bound {
        field: "sensing.command_delay_ticks",
        value: |s| Some(s.command_delay_ticks as f64),
        range: Interval::closed(0.0, 100.0, "ticks"),
        why: "",
    },
];

/// A fixed-capacity history of the last values, newest last; never allocates after
/// construction.
#[derive(Debug, Clone)]
struct History<T: Copy> {
    values: Vec<T>,
    next: usize,
}

impl<T: Copy> History<T> {
    fn new(capacity: usize, fill: T) -> History<T> {
        History {
            values: vec![fill; capacity.max(1)],
            next: 0,
        }
    }

    fn fill(&mut self, value: T) {
        self.values.fill(value);
    }

    fn push(&mut self, value: T) {
        self.values[self.next] = value;
        self.next = (self.next + 1) % self.values.len();
    }

    /// The value pushed `age` pushes ago (0 = the newest); clamps to the oldest kept.
    fn ago(&self, age: usize) -> T {
        let n = self.values.len();
        let age = age.min(n - 1);
        self.values[(self.next + n - 1 - age) % n]
    }
}

fn quantise(x: f64, step: f64) -> f64 {
    if step > 0.0 {
        (x / step).round() * step
    } else {
        x
    }
}

fn ticks(latency_ms: f64, dt: f64) -> usize {
    (latency_ms * 1e-3 / dt).round() as usize
}

/// One wrist reading: force and torque in the sensor frame, and when it was taken.
#[derive(Debug, Clone, Copy, PartialEq)]
struct WristSample {
    time: f64,
    force: Vector3<f64>,
    torque: Vector3<f64>,
}

/// One tracker sample of the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PoseSample {
    time: f64,
    pose: Isometry3<f64>,
}

/// The sensor chain's state: seeded random source, bias and drift, the histories that
/// carry the latencies, the held samples. Built once per run; [`Sensors::start_execution`]
/// flushes the histories when the world is reset.
#[derive(Debug, Clone)]
pub struct Sensors {
    config: SensingConfig,
    dt: f64,
    rng: ChaCha8Rng,
    force_bias: Vector3<f64>,
    torque_bias: Vector3<f64>,
    force_drift: Vector3<f64>,
    torque_drift: Vector3<f64>,
    wrist_truth: History<WristSample>,
    wrist_held: WristSample,
    wrist_next_sample: f64,
    wrist_latency: usize,
    pose_truth: History<PoseSample>,
    pose_samples: History<PoseSample>,
    pose_next_sample: f64,
    pose_latency: usize,
    perceived: SurfaceEstimate,
    /// The draws that are not per-tick noise (calibration bias, occlusions, the one look
    /// at an unknown surface), on a stream of their own, so that turning them on leaves
    /// every other draw of the run as it was.
    events: ChaCha8Rng,
    /// The tracker's calibration error, applied to every pose it reports.
    calibration: Isometry3<f64>,
    /// The one-off look at the surface the controller believes in (noise of one sample).
    glance: Isometry3<f64>,
    /// The end of the present occlusion (s; `-inf` when none).
    occluded_until: f64,
    /// The start of the present (or last) occlusion (s; `-inf` when none).
    occluded_since: f64,
}

/// Stream offset of [`Sensors`]'s event draws from its seed.
const EVENT_STREAM: u64 = 0x7e1e_0b5e_55ed_0001;

impl Sensors {
    /// The sensors of a robot controlled every `control_dt` seconds.
    pub fn new(config: SensingConfig, control_dt: f64) -> Sensors {
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let w = &config.wrist;
        let force_bias = gaussian3(&mut rng) * w.bias_force_n;
        let torque_bias = gaussian3(&mut rng) * w.bias_torque_nm;
        let wrist_latency = ticks(w.latency_ms, control_dt);
        let pose_latency = ticks(config.perception.latency_ms, control_dt);
        let blank_wrist = WristSample {
            time: f64::NEG_INFINITY,
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
        };
        let blank_pose = PoseSample {
            time: f64::NEG_INFINITY,
            pose: Isometry3::identity(),
        };
        Sensors {
            dt: control_dt,
            rng,
            force_bias,
            torque_bias,
            force_drift: Vector3::zeros(),
            torque_drift: Vector3::zeros(),
            wrist_truth: History::new(wrist_latency + 1, blank_wrist),
            wrist_held: blank_wrist,
            wrist_next_sample: f64::NEG_INFINITY,
            wrist_latency,
            pose_truth: History::new(pose_latency + 1, blank_pose),
            pose_samples: History::new(config.perception.velocity_window + 1, blank_pose),
            pose_next_sample: f64::NEG_INFINITY,
            pose_latency,
            perceived: SurfaceEstimate::at_rest(Isometry3::identity(), 0.0),
            events: ChaCha8Rng::seed_from_u64(config.seed ^ EVENT_STREAM),
            calibration: Isometry3::identity(),
            glance: Isometry3::identity(),
            occluded_until: f64::NEG_INFINITY,
            occluded_since: f64::NEG_INFINITY,
            config,
        }
        .with_event_draws()
    }

    fn with_event_draws(mut self) -> Sensors {
        let p = self.config.perception;
        let dir = unit3(&mut self.events);
        let axis = unit3(&mut self.events);
        self.calibration = Isometry3::from_parts(
            Translation3::from(dir * (p.bias_mm * 1e-3)),
            UnitQuaternion::from_scaled_axis(axis * p.bias_deg.to_radians()),
        );
        let dp = gaussian3(&mut self.events) * (p.noise_mm * 1e-3);
        let dr = gaussian3(&mut self.events) * p.noise_deg.to_radians();
        self.glance =
            Isometry3::from_parts(Translation3::from(dp), UnitQuaternion::from_scaled_axis(dr));
        self
    }

    /// What one look through the tracker makes of `truth`: the calibration error and one
    /// sample's noise, the same for the whole run (the believed pose of a surface the
    /// controller does not perceive while it wipes, seen once before).
    pub fn glance(&self, truth: &Isometry3<f64>) -> Isometry3<f64> {
        let seen = self.calibration * truth;
        Isometry3::from_parts(
            Translation3::from(seen.translation.vector + self.glance.translation.vector),
            self.glance.rotation * seen.rotation,
        )
    }

    /// The configuration.
    pub fn config(&self) -> &SensingConfig {
        &self.config
    }

    /// After the world was reset: the sensors see the new state as if it had always been
    /// there (no stale readings of the previous execution), and no occlusion of the last
    /// execution outlives it (the simulation's clock starts again at 0). Bias, drift, the
    /// calibration error and the random streams carry on: they are the run's.
    pub fn start_execution(&mut self, truth: &Observation) {
        self.occluded_until = f64::NEG_INFINITY;
        self.occluded_since = f64::NEG_INFINITY;
        let w = WristSample {
            time: truth.time,
            force: truth.wrist_force,
            torque: truth.wrist_torque,
        };
        self.wrist_truth.fill(w);
        self.wrist_next_sample = f64::NEG_INFINITY;
        let p = PoseSample {
            time: truth.time,
            pose: truth.surface.pose,
        };
        self.pose_truth.fill(p);
        // The samples the velocity is differenced over, as the tracker would have seen the
        // surface at rest before the execution: through its calibration (the truth here
        // put the calibration error into the first window's velocity, 1.4 m/s at 1
        // degree), and a whole window back (at the execution's own instant, the first
        // samples' noise was differenced over 10 ms instead of the window's 100 ms).
        let model = self.config.perception;
        let window_s = if model.rate_hz.is_finite() {
            model.velocity_window as f64 / model.rate_hz
        } else {
            0.0
        };
        self.pose_samples.fill(PoseSample {
            time: truth.time - window_s,
            pose: self.calibration * truth.surface.pose,
        });
        self.pose_next_sample = f64::NEG_INFINITY;
        self.perceived = truth.surface;
        self.measure_wrist(w);
        self.sample_pose(p);
    }

    /// Turns the exact observation `obs` into what the sensors report this tick. Call once
    /// per control tick, after `control_loop::Simulation::observe`.
    /// Allocates nothing.
    pub fn measure(&mut self, obs: &mut Observation) {
        self.drift();
        self.wrist_truth.push(WristSample {
            time: obs.time,
            force: obs.wrist_force,
            torque: obs.wrist_torque,
        });
        let arrived = self.wrist_truth.ago(self.wrist_latency);
        if arrived.time >= self.wrist_next_sample - 1e-9 {
            self.measure_wrist(arrived);
        }
        obs.wrist_force = self.wrist_held.force;
        obs.wrist_torque = self.wrist_held.torque;

        self.pose_truth.push(PoseSample {
            time: obs.time,
            pose: obs.surface.pose,
        });
        let arrived = self.pose_truth.ago(self.pose_latency);
        if arrived.time >= self.pose_next_sample - 1e-9 && !self.occluded(arrived.time) {
            self.sample_pose(arrived);
        }
        if self.is_perception_exact() {
            self.perceived = obs.surface;
        }
        obs.surface = self.perceived;

        let r = self.config.encoders.resolution_rad;
        if r > 0.0 {
            let mut dq = JointVector::zeros();
            for i in 0..ARM_DOF {
                let measured = quantise(obs.q[i], r);
                dq[i] = measured - obs.q[i];
                obs.q[i] = measured;
            }
            // Forward kinematics of the measured angles, to first order (the error is at
            // most r/2 per joint, so the neglected term is of order r^2).
            let twist = obs.jacobian * dq;
            let dp = Vector3::new(twist[0], twist[1], twist[2]);
            let dr = Vector3::new(twist[3], twist[4], twist[5]);
            obs.tcp = Isometry3::from_parts(
                Translation3::from(obs.tcp.translation.vector + dp),
                UnitQuaternion::from_scaled_axis(dr) * obs.tcp.rotation,
            );
        }
    }

    fn is_perception_exact(&self) -> bool {
        let p = &self.config.perception;
        self.pose_latency == 0
            && p.noise_mm == 0.0
            && p.noise_deg == 0.0
            && p.rate_hz.is_infinite()
            && p.bias_mm == 0.0
            && p.bias_deg == 0.0
            && p.dropout_rate_hz == 0.0
    }

    /// Whether the tracker is occluded at `time` (a sample due then is not sent). Each due
    /// sample outside an occlusion starts one with probability `rate / sample rate` (a
    /// Poisson process at `dropout_rate_hz` seen at the samples).
    fn occluded(&mut self, time: f64) -> bool {
        let p = self.config.perception;
        if p.dropout_rate_hz <= 0.0 {
            return false;
        }
        if time < self.occluded_until {
            return true;
        }
        let per_sample = if p.rate_hz.is_finite() {
            1.0 / p.rate_hz
        } else {
            self.dt
        };
        let u: f64 = rand::distr::StandardUniform.sample(&mut self.events);
        if u < (p.dropout_rate_hz * per_sample).min(1.0) {
            let v: f64 = rand::distr::StandardUniform.sample(&mut self.events);
            let ms = p.dropout_min_ms + v * (p.dropout_max_ms - p.dropout_min_ms);
            self.occluded_since = time;
            self.occluded_until = time + ms * 1e-3;
            return true;
        }
        false
    }

    fn drift(&mut self) {
        let w = self.config.wrist;
        let s = self.dt.sqrt();
        if w.drift_force_n_per_sqrt_s > 0.0 {
            self.force_drift += gaussian3(&mut self.rng) * (w.drift_force_n_per_sqrt_s * s);
        }
        if w.drift_torque_nm_per_sqrt_s > 0.0 {
            self.torque_drift += gaussian3(&mut self.rng) * (w.drift_torque_nm_per_sqrt_s * s);
        }
    }

    fn measure_wrist(&mut self, truth: WristSample) {
        let w = self.config.wrist;
        let noise_f = gaussian3(&mut self.rng) * w.noise_force_n;
        let noise_t = gaussian3(&mut self.rng) * w.noise_torque_nm;
        let f = truth.force + self.force_bias + self.force_drift + noise_f;
        let t = truth.torque + self.torque_bias + self.torque_drift + noise_t;
        self.wrist_held = WristSample {
            time: truth.time,
            force: f.map(|x| quantise(x, w.resolution_force_n)),
            torque: t.map(|x| quantise(x, w.resolution_torque_nm)),
        };
        self.wrist_next_sample = next_sample(truth.time, w.rate_hz);
    }

    fn sample_pose(&mut self, truth: PoseSample) {
        let p = self.config.perception;
        let dp = gaussian3(&mut self.rng) * (p.noise_mm * 1e-3);
        let dr = gaussian3(&mut self.rng) * p.noise_deg.to_radians();
        let seen = self.calibration * truth.pose;
        let pose = Isometry3::from_parts(
            Translation3::from(seen.translation.vector + dp),
            UnitQuaternion::from_scaled_axis(dr) * seen.rotation,
        );
        self.pose_samples.push(PoseSample {
            time: truth.time,
            pose,
        });
        let oldest = self.pose_samples.ago(p.velocity_window);
        let span = truth.time - oldest.time;
        let (linvel, angvel) = if span > 1e-9 && span.is_finite() {
            let dv = (pose.translation.vector - oldest.pose.translation.vector) / span;
            let dw = (pose.rotation * oldest.pose.rotation.inverse()).scaled_axis() / span;
            (dv, dw)
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        self.perceived = SurfaceEstimate {
            pose,
            linvel,
            angvel,
            stamp: truth.time,
        };
        self.pose_next_sample = next_sample(truth.time, p.rate_hz);
    }
}

fn next_sample(time: f64, rate_hz: f64) -> f64 {
    if rate_hz.is_infinite() {
        f64::NEG_INFINITY
    } else {
        time + 1.0 / rate_hz
    }
}

/// A direction drawn uniformly on the unit sphere.
fn unit3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let g = gaussian3(rng);
    let n = g.norm();
    if n > 1e-12 {
        g / n
    } else {
        Vector3::z()
    }
}

fn gaussian3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let mut g = || -> f64 { StandardNormal.sample(rng) };
    Vector3::new(g(), g(), g())
}

/// The fieldbus: a torque command reaches the motors `command_delay_ticks` control ticks
/// after the controller computed it (the motors hold the last applied one; zero torque
/// before the first command arrives). Allocates nothing after construction.
#[derive(Debug, Clone)]
pub struct CommandDelay {
    queue: History<JointVector>,
    delay: usize,
}

impl CommandDelay {
    /// A fieldbus with `delay_ticks` ticks of delay.
    pub fn new(delay_ticks: usize) -> CommandDelay {
        CommandDelay {
            queue: History::new(delay_ticks + 1, JointVector::zeros()),
            delay: delay_ticks,
        }
    }

    /// Forgets the commands in flight (the world was reset): the motors start from
    /// `holding`.
    pub fn start_execution(&mut self, holding: &JointVector) {
        self.queue.fill(*holding);
    }

    /// What the motors apply this tick, before this tick's command is known: what
    /// [`send`](CommandDelay::send) will return. `None` without delay (the command applied is
    /// the one being computed).
    pub fn applied_next(&self) -> Option<JointVector> {
        (self.delay >= 1).then(|| self.queue.ago(self.delay - 1))
    }

    /// Sends `command`; returns what the motors apply this tick.
    pub fn send(&mut self, command: &JointVector) -> JointVector {
        self.queue.push(*command);
        self.queue.ago(self.delay)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn obs_at(time: f64, fz: f64) -> Observation {
        Observation {
            time,
            wrist_force: Vector3::new(0.0, 0.0, fz),
            ..Observation::default()
        }
    }

    #[test]
    fn ideal_sensing_is_the_identity() {
        let mut s = Sensors::new(SensingConfig::ideal(), 0.002);
        let mut o = obs_at(0.0, 3.0);
        s.start_execution(&o);
        for k in 1..50 {
            o = obs_at(k as f64 * 0.002, 3.0 + k as f64);
            o.q[2] = 0.123456789;
            let before = o.clone();
            s.measure(&mut o);
            assert_eq!(o.wrist_force, before.wrist_force);
            assert_eq!(o.q, before.q);
            assert_eq!(o.surface, before.surface);
        }
    }

    #[test]
    fn latency_delays_by_whole_ticks_and_rate_holds_samples() {
        let mut cfg = SensingConfig::ideal();
        cfg.wrist.latency_ms = 6.0; // 3 ticks at 500 Hz
        let mut s = Sensors::new(cfg, 0.002);
        s.start_execution(&obs_at(0.0, 0.0));
        let mut seen = Vec::new();
        for k in 1..=10 {
            let mut o = obs_at(k as f64 * 0.002, k as f64);
            s.measure(&mut o);
            seen.push(o.wrist_force.z);
        }
        assert_eq!(seen, vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);

        let mut cfg = SensingConfig::ideal();
        cfg.wrist.rate_hz = 125.0; // a new sample every 4 ticks
        let mut s = Sensors::new(cfg, 0.002);
        s.start_execution(&obs_at(0.0, 0.0));
        let seen: Vec<f64> = (1..=9)
            .map(|k| {
                let mut o = obs_at(k as f64 * 0.002, k as f64);
                s.measure(&mut o);
                o.wrist_force.z
            })
            .collect();
        assert_eq!(seen, vec![0.0, 0.0, 0.0, 4.0, 4.0, 4.0, 4.0, 8.0, 8.0]);
    }

    /// A new execution flushes what belongs to the last one (a reading still in the
    /// latency's pipe, the held sample, the next sample's time) and keeps what belongs to
    /// the run: the bias and the drift's random walk, which go on where they were.
    #[test]
    fn a_new_execution_flushes_the_pipe_and_keeps_the_bias_and_drift() {
        let mut cfg = SensingConfig::ideal();
        cfg.seed = 3;
        cfg.wrist.latency_ms = 20.0; // 10 ticks at 500 Hz
        cfg.wrist.rate_hz = 100.0;
        cfg.wrist.bias_force_n = 0.5;
        cfg.wrist.drift_force_n_per_sqrt_s = 0.05;
        let dt = 0.002;
        let mut s = Sensors::new(cfg, dt);
        s.start_execution(&obs_at(0.0, 0.0));
        let mut last = Vector3::zeros();
        for k in 1..=1000 {
            // A force that ends high: the last execution's readings in the pipe are 9 N.
            let mut o = obs_at(k as f64 * dt, if k > 900 { 9.0 } else { 0.0 });
            s.measure(&mut o);
            last = o.wrist_force;
        }
        let walked = s.force_bias + s.force_drift;
        assert!(s.force_bias.norm() > 0.0, "the bias is drawn");
        assert!(s.force_drift.norm() > 0.0, "the drift walked");
        assert!(last.z > 8.0, "the last execution ended pressing: {last}");
        // The next execution at rest: every reading is the unloaded sensor plus the run's
        // bias and drift, none of the last execution's 9 N.
        s.start_execution(&obs_at(0.0, 0.0));
        let mut o = obs_at(dt, 0.0);
        s.measure(&mut o);
        assert!(
            (o.wrist_force - walked).norm() < 1e-12,
            "{} against the carried bias and drift {walked}",
            o.wrist_force
        );
        assert_eq!(
            s.wrist_held.time, 0.0,
            "the held sample is this execution's"
        );
    }

    #[test]
    fn noise_has_its_standard_deviation_and_the_seed_reproduces_it() {
        let mut cfg = SensingConfig::ideal();
        cfg.wrist.noise_force_n = 0.5;
        let run = |seed: u64| {
            let mut c = cfg;
            c.seed = seed;
            let mut s = Sensors::new(c, 0.002);
            s.start_execution(&obs_at(0.0, 0.0));
            (1..=20_000)
                .map(|k| {
                    let mut o = obs_at(k as f64 * 0.002, 2.0);
                    s.measure(&mut o);
                    o.wrist_force.z
                })
                .collect::<Vec<f64>>()
        };
        let a = run(7);
        assert_eq!(a, run(7), "the same seed gives the same readings");
        assert_ne!(a, run(8));
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        let sd = (a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        // 20 000 samples: the standard error of the mean is 0.0035 N, of the sd 0.0025 N;
        // 5 standard errors.
        assert!((mean - 2.0).abs() < 0.018, "mean {mean}");
        assert!((sd - 0.5).abs() < 0.0125, "sd {sd}");
    }

    #[test]
    fn resolution_quantises_and_the_fieldbus_delays() {
        let mut cfg = SensingConfig::ideal();
        cfg.wrist.resolution_force_n = 0.25;
        let mut s = Sensors::new(cfg, 0.002);
        s.start_execution(&obs_at(0.0, 0.0));
        let mut o = obs_at(0.002, 1.13);
        s.measure(&mut o);
        assert_relative_eq!(o.wrist_force.z, 1.25, epsilon = 1e-12);

        let mut bus = CommandDelay::new(1);
        bus.start_execution(&JointVector::zeros());
        let a = JointVector::repeat(1.0);
        let b = JointVector::repeat(2.0);
        assert_eq!(bus.send(&a), JointVector::zeros());
        assert_eq!(bus.send(&b), a);
        assert_eq!(CommandDelay::new(0).send(&b), b);
    }

    #[test]
    fn presets_validate_and_bad_fields_are_named() {
        SensingConfig::ideal().validate().unwrap();
        SensingConfig::realistic().validate().unwrap();
        let mut c = SensingConfig::realistic();
        c.perception.rate_hz = 0.0;
        assert!(c
            .validate()
            .unwrap_err()
            .field
            .contains("perception.rate_hz"));
        let mut c = SensingConfig::realistic();
        c.wrist.noise_force_n = -1.0;
        assert!(c
            .validate()
            .unwrap_err()
            .field
            .contains("wrist.noise_force_n"));
    }

    #[test]
    fn the_tracker_calibration_error_moves_every_pose_by_its_size() {
        let mut cfg = SensingConfig::ideal();
        cfg.perception.bias_mm = 2.0;
        cfg.perception.bias_deg = 1.0;
        let mut s = Sensors::new(cfg, 0.001);
        let mut o = obs_at(0.0, 0.0);
        s.start_execution(&o);
        for k in 1..20 {
            o = obs_at(k as f64 * 0.001, 0.0);
            let truth = Isometry3::translation(0.5, 0.1 * k as f64, 0.4);
            o.surface = SurfaceEstimate::at_rest(truth, o.time);
            s.measure(&mut o);
            let seen = o.surface.pose;
            // The same rigid error for every pose: 1 degree, and 2 mm at the origin.
            let error = seen * truth.inverse();
            assert_relative_eq!(error.rotation.angle().to_degrees(), 1.0, epsilon = 1e-9);
            let at_origin = seen.translation.vector - error.rotation * truth.translation.vector;
            assert_relative_eq!(at_origin.norm() * 1e3, 2.0, epsilon = 1e-9);
        }
        // One look: the same error, no noise in the ideal preset.
        let truth = Isometry3::translation(0.55, 0.0, 0.55);
        let glance = s.glance(&truth);
        let error = glance * truth.inverse();
        assert_relative_eq!(error.rotation.angle().to_degrees(), 1.0, epsilon = 1e-9);
    }

    #[test]
    fn a_still_surface_is_still_from_every_executions_first_sample() {
        // The realistic tracker (100 Hz, a velocity over 10 samples) with its calibration
        // error at the standard world's top (2 mm, 1 degree: 14 mm at the surface 0.8 m
        // from the base): the velocity of a surface at rest is the noise's alone from the
        // first sample of every execution, never the calibration error over the window
        // (the defect of issue 35: the window started with the uncalibrated truth, 1.4 m/s
        // at the first sample).
        let mut cfg = SensingConfig::realistic();
        cfg.perception.bias_mm = 2.0;
        cfg.perception.bias_deg = 1.0;
        cfg.perception.dropout_rate_hz = 0.0;
        let dt = 0.001;
        let mut s = Sensors::new(cfg, dt);
        let truth = Isometry3::translation(0.55, 0.0, 0.55);
        // Noise 0.3 mm and 0.2 degrees a sample, differenced over the whole window (100 ms)
        // from the first sample on: 5 standard deviations of the difference of two
        // samples over the window, as in the steady state.
        let p = cfg.perception;
        let window_s = p.velocity_window as f64 / p.rate_hz;
        let bound_v = 5.0 * 2f64.sqrt() * p.noise_mm * 1e-3 / window_s;
        let bound_w = 5.0 * 3f64.sqrt() * 2f64.sqrt() * p.noise_deg.to_radians() / window_s;
        for execution in 0..3 {
            let mut o = obs_at(0.0, 0.0);
            o.surface = SurfaceEstimate::at_rest(truth, 0.0);
            s.start_execution(&o);
            for k in 0..300 {
                let mut o = obs_at(k as f64 * dt, 0.0);
                o.surface = SurfaceEstimate::at_rest(truth, o.time);
                s.measure(&mut o);
                let (v, w) = (o.surface.linvel.norm(), o.surface.angvel.norm());
                assert!(v < bound_v, "execution {execution}, tick {k}: {v} m/s");
                assert!(w < bound_w, "execution {execution}, tick {k}: {w} rad/s");
            }
        }
    }

    #[test]
    fn occlusions_hold_the_last_pose_for_their_drawn_length() {
        let mut cfg = SensingConfig::ideal();
        cfg.perception.rate_hz = 100.0;
        cfg.perception.dropout_rate_hz = 2.0;
        let dt = 0.001;
        let mut s = Sensors::new(cfg, dt);
        s.start_execution(&obs_at(0.0, 0.0));
        let mut stamps = Vec::new();
        let ticks = 200_000; // 200 s
        for k in 1..=ticks {
            let mut o = obs_at(k as f64 * dt, 0.0);
            o.surface = SurfaceEstimate::at_rest(Isometry3::identity(), o.time);
            s.measure(&mut o);
            stamps.push(o.surface.stamp);
        }
        // Gaps between new samples: 10 ms normally; an occlusion lasts 100-300 ms, and the
        // first sample due after it arrives within one period (10 ms) of its end, unless it
        // starts the next occlusion at once (probability 2 Hz x 10 ms = 2 %).
        let mut gaps = Vec::new();
        for w in stamps.windows(2) {
            if w[1] != w[0] {
                gaps.push(w[1] - w[0]);
            }
        }
        let long: Vec<f64> = gaps.iter().copied().filter(|&g| g > 0.0105).collect();
        assert!(long.iter().all(|&g| g >= 0.1), "{long:?}");
        let doubled = long.iter().filter(|&&g| g > 0.3105).count();
        assert!(
            doubled * 100 <= 5 * long.len(),
            "{doubled} of {}",
            long.len()
        );
        // 2 occlusions a second, tried at each of the samples outside one: in 200 s about
        // 400 x (the time not occluded) start; with a mean length of 0.2 s, 1/(1 + 2 x 0.2)
        // of the time is free, so about 286 (binomial sd about 17).
        assert!(
            (230..=340).contains(&long.len()),
            "{} occlusions",
            long.len()
        );
    }

    /// The tracker's state over every execution of many runs: the simulation's clock starts
    /// at 0 in each execution, and an occlusion drawn in one must not outlive it. Realistic
    /// tracker (100 Hz, 10 ms late) with occlusions at the top of the `[randomize]` range
    /// (0.2 Hz, the sensing stress stage's) and at ten times that; 40 seeds, 4 executions of
    /// 8 s each, every execution checked.
    /// - The first tick of every execution reports a pose taken at its start.
    /// - Every occlusion in force began in this execution and lasts within its stated range
    ///   (`dropout_min_ms` to `dropout_max_ms`).
    /// - A blackout is made of occlusions only: at every tick the reported pose is at most
    ///   `latency + 1 / rate + n (dropout_max + dt)` old, `n` the occlusions drawn since the
    ///   last sample (a sample falls due one period after the last, the first due tick after
    ///   an occlusion sends one unless it draws the next occlusion).
    #[test]
    fn no_occlusion_outlives_its_execution() {
        for rate_hz in [0.2, 2.0] {
            let mut cfg = SensingConfig::realistic();
            cfg.perception.dropout_rate_hz = rate_hz;
            let p = cfg.perception;
            let dt = 0.001;
            let period = 1.0 / p.rate_hz;
            let latency = p.latency_ms * 1e-3;
            let mut occlusions = 0;
            for seed in 1..=40 {
                cfg.seed = seed;
                let mut s = Sensors::new(cfg, dt);
                for execution in 0..4 {
                    s.start_execution(&obs_at(0.0, 0.0));
                    let (mut last_until, mut last_stamp, mut since_sample) =
                        (f64::NEG_INFINITY, 0.0, 0);
                    for k in 1..=8000 {
                        let mut o = obs_at(k as f64 * dt, 0.0);
                        o.surface = SurfaceEstimate::at_rest(Isometry3::identity(), o.time);
                        s.measure(&mut o);
                        let what = format!(
                            "rate {rate_hz} Hz, seed {seed}, execution {execution}, t {:.3} s",
                            o.time
                        );
                        if k == 1 {
                            assert!(
                                o.surface.stamp.abs() < 1e-12,
                                "{what}: the first pose is from {} s",
                                o.surface.stamp
                            );
                        }
                        if o.surface.stamp != last_stamp {
                            (last_stamp, since_sample) = (o.surface.stamp, 0);
                        }
                        // Occlusions are drawn on the samples' own times, `latency` behind.
                        let sampled = (o.time - latency).max(0.0);
                        if sampled < s.occluded_until {
                            let (from, until) = (s.occluded_since, s.occluded_until);
                            assert!(
                                from >= 0.0 && from <= sampled + 1e-9,
                                "{what}: occluded since {from:.3} s"
                            );
                            let ms = (until - from) * 1e3;
                            assert!(
                                ms >= p.dropout_min_ms - 1e-6 && ms <= p.dropout_max_ms + 1e-6,
                                "{what}: {ms} ms"
                            );
                            if until != last_until {
                                occlusions += 1;
                                since_sample += 1;
                                last_until = until;
                            }
                        }
                        let n = f64::from(since_sample);
                        let most = latency + period + n * (p.dropout_max_ms * 1e-3 + dt) + 1e-9;
                        let age = o.time - o.surface.stamp;
                        assert!(
                            age <= most,
                            "{what}: the pose is {age:.3} s old after {since_sample} occlusions (at most {most:.3})"
                        );
                    }
                }
            }
            // 40 x 4 x 8 s at the rate, less the time occluded: many occlusions checked.
            let expected = 1280.0 * rate_hz / (1.0 + rate_hz * 0.2);
            assert!(
                occlusions as f64 > 0.7 * expected,
                "{occlusions} occlusions at {rate_hz} Hz"
            );
        }
    }

    #[test]
    fn the_event_draws_leave_the_noise_stream_alone() {
        // The calibration and the occlusions draw from a stream of their own: the wrist's
        // noise is the same draw for draw with them on.
        let run = |cfg: SensingConfig| {
            let mut s = Sensors::new(cfg, 0.001);
            s.start_execution(&obs_at(0.0, 0.0));
            (1..200)
                .map(|k| {
                    let mut o = obs_at(k as f64 * 0.001, 1.0);
                    s.measure(&mut o);
                    o.wrist_force.z
                })
                .collect::<Vec<_>>()
        };
        let plain = SensingConfig::realistic();
        let mut with = plain;
        with.perception.bias_mm = 2.0;
        with.perception.dropout_rate_hz = 0.5;
        assert_eq!(run(plain), run(with));
    }
}
