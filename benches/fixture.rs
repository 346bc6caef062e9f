//! The box task for the Rust benchmarks (benches/box_task.txt, written by
//! benches/export_box_task.py), shared by `core` (criterion) and `trials`.
#![allow(dead_code)]

use std::sync::Arc;

use nalgebra::Vector3;
use reachrl::collision::{Arm, Body, Scene};
use reachrl::ds::{Contact, DsParams, DynamicalSystem, JointLimits};
use reachrl::kinematics::{Chain, ChainSpec, Primitive, HOAP3_URDF};
use reachrl::nac::{ModulationBasis, Reward, Task};
use reachrl::options::RewardKind;

/// The box task's numbers.
pub struct Fixture {
    pub params: DsParams,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    pub boxes: Vec<Body>,
    /// GMM over [t, velocities]: (prior, mean (1+s), covariance (1+s)^2).
    pub components: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

pub fn fixture() -> Fixture {
    let text = include_str!("box_task.txt");
    let mut f = Fixture {
        params: DsParams::default(),
        start: vec![],
        goal: vec![],
        boxes: vec![],
        components: vec![],
    };
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let mut it = line.split_whitespace();
        let key = it.next().unwrap();
        let name = if key == "box" {
            it.next().unwrap().to_string()
        } else {
            String::new()
        };
        let v: Vec<f64> = it.map(|x| x.parse().unwrap()).collect();
        match key {
            "ds" => {
                f.params = DsParams {
                    alpha: v[0],
                    beta: v[1],
                    dt: v[2],
                    duration: v[3],
                    ..DsParams::default()
                }
            }
            "start" => f.start = v,
            "goal" => f.goal = v,
            "box" => f.boxes.push(
                Body::new(
                    name,
                    Primitive::Box {
                        half_extents: Vector3::new(v[3], v[4], v[5]) * 0.5,
                    },
                    [v[0], v[1], v[2]],
                    [v[6], v[7], v[8]],
                )
                .unwrap(),
            ),
            "component" => {
                let d = ((v.len() - 1) as f64).sqrt() as usize; // 1 + d + d*d values
                let d = (1..=d).find(|d| 1 + d + d * d == v.len()).unwrap();
                f.components
                    .push((v[0], v[1..1 + d].to_vec(), v[1 + d..].to_vec()));
            }
            _ => panic!("unknown line {key}"),
        }
    }
    f
}

/// GMR of the fixture's GMM at the rollout's time samples (eq 5-7), the
/// tables the learner runs on.
pub fn basis(f: &Fixture) -> ModulationBasis {
    let n = f.params.n_samples();
    let k = f.components.len();
    let d = f.components[0].1.len();
    let s = d - 1;
    let (mut h, mut c, mut sigma) = (vec![0.0; n * k], vec![0.0; n * k * s], vec![0.0; n * s * s]);
    let mut cond = vec![0.0; k * s * s];
    for (j, (_, _, cov)) in f.components.iter().enumerate() {
        for a in 0..s {
            for b in 0..s {
                cond[j * s * s + a * s + b] =
                    cov[(1 + a) * d + 1 + b] - cov[(1 + a) * d] * cov[1 + b] / cov[0];
            }
        }
    }
    for t in 0..n {
        let time = t as f64 * f.params.dt;
        let logs: Vec<f64> = f
            .components
            .iter()
            .map(|(p, m, cov)| {
                libm::log(*p)
                    - 0.5
                        * (libm::log(2.0 * std::f64::consts::PI * cov[0])
                            + (time - m[0]).powi(2) / cov[0])
            })
            .collect();
        let max = logs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let total: f64 = logs.iter().map(|l| libm::exp(l - max)).sum();
        for (j, (_, m, cov)) in f.components.iter().enumerate() {
            let hj = libm::exp(logs[j] - max) / total;
            h[t * k + j] = hj;
            for a in 0..s {
                c[(t * k + j) * s + a] = cov[(1 + a) * d] / cov[0] * (time - m[0]);
                for b in 0..s {
                    sigma[t * s * s + a * s + b] += hj * hj * cond[j * s * s + a * s + b];
                }
            }
        }
    }
    let mu = f
        .components
        .iter()
        .flat_map(|(_, m, _)| m[1..].to_vec())
        .collect();
    ModulationBasis {
        n,
        k,
        s,
        h,
        c,
        sigma,
        mu,
        component_cov: cond,
    }
}

pub fn arm() -> Arc<Arm> {
    Arc::new(Arm::new(Chain::from_urdf_str(HOAP3_URDF, &ChainSpec::default()).unwrap()).unwrap())
}

pub fn system(arm: &Arm, params: DsParams) -> DynamicalSystem {
    let limits = JointLimits::new(arm.chain.lower.clone(), arm.chain.upper.clone()).unwrap();
    DynamicalSystem::new(params, limits, Contact::Slide).unwrap()
}

/// The box task's scene without the plate: the demonstrated path is free.
pub fn scene_without_plate(f: &Fixture) -> Vec<Body> {
    f.boxes
        .iter()
        .filter(|b| b.name != "plate")
        .cloned()
        .collect()
}

/// Spheres far from the arm (2 m away), to measure the bounding-box pruning.
pub fn far_spheres(n: usize) -> Vec<Body> {
    (0..n)
        .map(|i| {
            Body::new(
                format!("far{i}"),
                Primitive::Sphere { radius: 0.05 },
                [2.0, i as f64 * 0.2, 0.0],
                [0.0; 3],
            )
            .unwrap()
        })
        .collect()
}

/// The box task's movement sampled with `steps` steps (dt = T / steps).
pub fn resampled(f: &Fixture, steps: usize) -> DsParams {
    DsParams {
        dt: f.params.duration / steps as f64,
        ..f.params
    }
}

/// The whole box task: arm, table, torso, box and plate.
pub fn box_task(f: &Fixture) -> Task {
    let arm = arm();
    Task {
        ds: system(&arm, f.params),
        scene: Arc::new(Scene::new(&f.boxes, &[]).unwrap()),
        arm: Some(arm),
        basis: Arc::new(basis(f)),
        start: f.start.clone(),
        goal: f.goal.clone(),
        reward: Reward::default_for(RewardKind::Reach),
        contact_weight: 0.0,
    }
}

/// The demonstrated modulation (N x s) of a basis: `m[n] = sum_k h (mu + c)`.
pub fn demonstrated_modulation(b: &ModulationBasis) -> Vec<f64> {
    let mut u = vec![0.0; b.n * b.s];
    b.modulation_into(&b.mu, &mut u);
    u
}
