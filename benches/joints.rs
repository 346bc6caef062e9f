//! What a blocked step costs for 4, 6 and 7 joints, with capsule and with
//! mesh collision geometry (docs/benchmarks.md):
//!
//!     cargo bench --bench joints
//!
//! Arms: the HOAP-3 (4 joints, capsules), pybullet_data's xArm 6 (6) and
//! KUKA iiwa (7), each with its meshes and with a 6 cm capsule a link.
//! Each moves with the unmodulated dynamical system from rest toward a goal
//! through a box placed on its hand's straight path, with `slide` contact;
//! a blocked step's cost is the rollout's extra time over the same rollout
//! with nothing in the way, divided by the blocked steps. The pybullet_data
//! folder is found with `python3 -c "import pybullet_data"`; without it only
//! the HOAP-3 is measured.

use std::hint::black_box;
use std::process::Command;
use std::time::Instant;

use nalgebra::Vector3;
use reachrl::collision::{Arm, Body, Scene};
use reachrl::ds::{
    Contact, DsParams, DynamicalSystem, JointLimits, Mode, Reach, Trajectory, Workspace,
};
use reachrl::kinematics::{Chain, ChainSpec, Primitive, HOAP3_URDF};

fn pybullet_data() -> Option<String> {
    let out = Command::new("python3")
        .args([
            "-c",
            "import pybullet_data; print(pybullet_data.getDataPath())",
        ])
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// Seconds a rollout takes (best of 5 batches of `reps`).
fn time(reps: usize, mut f: impl FnMut()) -> f64 {
    let reps = std::env::var("JOINTS_REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(reps);
    (0..5)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..reps {
                f();
            }
            t.elapsed().as_secs_f64() / reps as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// Prints the rollouts of `arm` and returns a blocked step's cost, µs.
fn measure(name: &str, arm: &Arm, goal_fraction: f64) -> Option<f64> {
    let limits = JointLimits::new(arm.chain.lower.clone(), arm.chain.upper.clone()).unwrap();
    let s = arm.dof();
    let ds = DynamicalSystem::new(DsParams::default(), limits.clone(), Contact::Slide).unwrap();
    let mid = |d: usize| {
        let (lo, hi) = (limits.lower[d].max(-3.0), limits.upper[d].min(3.0));
        0.5 * (lo + hi)
    };
    let start: Vec<f64> = (0..s).map(|d| mid(d) - 0.3 * goal_fraction).collect();
    let goal: Vec<f64> = (0..s).map(|d| mid(d) + 0.3 * goal_fraction).collect();
    let hand = |q: &[f64]| arm.chain.fk(q).unwrap().translation.vector;
    let centre: Vector3<f64> = 0.5 * (hand(&start) + hand(&goal));
    let wall = Body::new(
        "wall",
        Primitive::Box {
            half_extents: Vector3::new(0.03, 0.03, 0.03),
        },
        centre.into(),
        [0.0; 3],
    )
    .unwrap();
    let blocked_scene = Scene::new(&[wall], &[]).unwrap();
    let empty = Scene::empty();
    let zero = vec![0.0; ds.n_samples() * s];
    let reach = Reach {
        start: &start,
        goal: &goal,
        modulation: &zero,
        mode: Mode::Ds,
    };
    let (mut ws, mut traj) = (Workspace::new(s), Trajectory::new(ds.n_samples(), s));
    let mut run = |scene: &Scene| {
        let mut check = arm.checker(scene);
        time(200, || {
            ds.rollout_into(reach, &mut check, &mut ws, &mut traj);
            black_box(traj.last()[0]);
        })
    };
    if arm.in_collision(&start, &blocked_scene).unwrap() {
        println!("{name:38} start touches the box; not measured");
        return None;
    }
    let free = run(&empty);
    let blocked = run(&blocked_scene);
    let mut check = arm.checker(&blocked_scene);
    ds.rollout_into(reach, &mut check, &mut ws, &mut traj);
    let n_blocked = traj.blocked_steps();
    let per_blocked = if n_blocked > 0 {
        (blocked - free) / n_blocked as f64 * 1e6
    } else {
        f64::NAN
    };
    println!(
        "{name:38} {s} joints  free rollout {:7.1} us  blocked rollout {:7.1} us  ({n_blocked:3} of {} steps blocked)  {per_blocked:6.2} us a blocked step",
        free * 1e6,
        blocked * 1e6,
        ds.n_samples() - 1
    );
    per_blocked.is_finite().then_some(per_blocked)
}

/// The reaches of the 6- and 7-joint arms: start and goal `0.3 fraction`
/// rad either side of each joint's mid-range.
const GOAL_FRACTIONS: [f64; 5] = [0.9, 0.95, 1.0, 1.05, 1.1];

/// `cargo bench --bench joints [-- NAME]` measures the arms whose name
/// contains NAME (all without); `JOINTS_REPS` sets the rollouts a batch
/// (200), e.g. fewer under callgrind.
fn main() {
    let only = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .unwrap_or_default()
        .to_lowercase();
    let wanted = |name: &str| name.to_lowercase().contains(&only);
    let spec = ChainSpec::default();
    let mut ratios = Vec::new();
    if wanted("HOAP-3 (capsules)") {
        let hoap3 = Arm::new(Chain::from_urdf_str(HOAP3_URDF, &spec).unwrap()).unwrap();
        let _ = measure("HOAP-3 (capsules)", &hoap3, 1.0);
    }
    let Some(data) = pybullet_data() else {
        println!("pybullet_data not found: the 6- and 7-joint arms are not measured");
        return;
    };
    for (name, file) in [
        ("xArm 6", "xarm/xarm6_robot.urdf"),
        ("KUKA iiwa", "kuka_iiwa/model.urdf"),
    ] {
        let text = std::fs::read_to_string(format!("{data}/{file}")).unwrap();
        let meshes = format!("{name} (meshes)");
        let capsules = format!("{name} (6 cm capsules)");
        if !(wanted(&meshes) || wanted(&capsules)) {
            continue;
        }
        let mesh_arm =
            Arm::new(Chain::from_urdf_file(&format!("{data}/{file}"), &spec).unwrap()).unwrap();
        let capsule_arm =
            Arm::new(Chain::from_urdf_str(&with_capsules(&text), &spec).unwrap()).unwrap();
        // A sliding path's cost depends on where it meets the box: several
        // reaches, each from a start and goal moved with the fraction.
        let (mut m_sum, mut c_sum) = (0.0, 0.0);
        for fraction in GOAL_FRACTIONS {
            let m = measure(&format!("{meshes}, reach {fraction}"), &mesh_arm, fraction);
            let c = measure(
                &format!("{capsules}, reach {fraction}"),
                &capsule_arm,
                fraction,
            );
            if let (Some(m), Some(c)) = (m, c) {
                (m_sum, c_sum) = (m_sum + m, c_sum + c);
            }
        }
        if c_sum > 0.0 {
            ratios.push(format!(
                "{name}: a blocked step with meshes {:.2}x the capsules' over the {} reaches (target at most 3x)",
                m_sum / c_sum,
                GOAL_FRACTIONS.len()
            ));
        }
    }
    ratios.iter().for_each(|r| println!("{r}"));
}

/// An arm's collision meshes replaced by a 6 cm capsule along each link.
fn with_capsules(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    let mut in_collision = false;
    while let Some(i) = rest.find('<') {
        out.push_str(&rest[..i]);
        let end = rest[i..].find('>').map_or(rest.len(), |e| i + e + 1);
        let tag = &rest[i..end];
        if tag.starts_with("<collision") {
            in_collision = true;
        } else if tag.starts_with("</collision") {
            in_collision = false;
        }
        if in_collision && tag.starts_with("<mesh") {
            out.push_str(r#"<capsule radius="0.06" length="0.12"/>"#);
        } else {
            out.push_str(tag);
        }
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}
