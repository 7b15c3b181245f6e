use roughtraj_actuator::{Actuation, BodyVelocity, Rocky7Actuation};
use roughtraj_forward::{SimOptions, StartState};
use roughtraj_inverse::{Generator, GeneratorOptions};
use roughtraj_suspension::{ContactModel, PlanarPose, RockerBogie, SettleOptions, Settler};

pub fn rocky7(actuation: Actuation) -> Generator<RockerBogie, Actuation> {
    let settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    Generator::new(
        settler,
        actuation,
        SimOptions::default(),
        GeneratorOptions::default(),
    )
    .unwrap()
}

pub fn ideal() -> Generator<RockerBogie, Actuation> {
    rocky7(Actuation::rocky7_ideal())
}

pub fn lag_and_slip() -> Generator<RockerBogie, Actuation> {
    let settings = Rocky7Actuation {
        drive_tau_s: 0.1,
        steer_tau_s: 0.2,
        slip: roughtraj_actuator::SlipSpec::Constant { fraction: 0.05 },
        ..Rocky7Actuation::default()
    };
    rocky7(Actuation::rocky7(&settings).unwrap())
}

pub fn origin(v: f64) -> StartState {
    StartState::new(PlanarPose::default(), BodyVelocity::new(v, 0.0))
}

/// The paper's §6.1 crater, from `examples/crater.toml`: radius 4.5 m centred 1.0 m ahead and
/// 0.5 m left of the start, depth 1.5 m, rim height 0.4 m, rim width 1.0 m.
pub fn crater() -> roughtraj_terrain::Crater {
    roughtraj_testkit::crater_example().unwrap().terrain
}

/// The §6.1 goal relative to the start, from `examples/crater.toml`.
pub static CRATER_GOAL: std::sync::LazyLock<roughtraj_inverse::Goal> =
    std::sync::LazyLock::new(|| {
        let g = roughtraj_testkit::crater_example().unwrap().goal;
        roughtraj_inverse::Goal {
            x: g.x,
            y: g.y,
            yaw: g.yaw,
            v: g.v,
            omega: g.omega,
        }
    });

/// `e` and its chain of sources, `: `-separated (what roughtraj's `error_report` prints).
pub fn report(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut next = e.source();
    while let Some(cause) = next {
        text.push_str(": ");
        text.push_str(&cause.to_string());
        next = cause.source();
    }
    text
}
