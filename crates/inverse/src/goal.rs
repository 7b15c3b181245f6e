//! Goals, constraints, tolerances and terminal errors.

use roughtraj_forward::{VehicleState, wrap_angle};
use roughtraj_suspension::PlanarPose;

/// A terminal component that can be constrained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Component {
    /// x in the start's frame (along the start heading), m.
    X,
    /// y in the start's frame (to the start's left), m.
    Y,
    /// Yaw relative to the start yaw, rad (errors wrapped).
    Yaw,
    /// Achieved terminal yaw rate, rad/s.
    Omega,
    /// Achieved terminal speed, m/s.
    V,
}

impl Component {
    /// All components, in residual order.
    pub const ALL: [Component; 5] = [
        Component::X,
        Component::Y,
        Component::Yaw,
        Component::Omega,
        Component::V,
    ];

    /// Short name (`x`, `y`, `yaw`, `omega`, `v`).
    pub fn name(self) -> &'static str {
        match self {
            Component::X => "x",
            Component::Y => "y",
            Component::Yaw => "yaw",
            Component::Omega => "omega",
            Component::V => "v",
        }
    }

    /// Unit of the component.
    pub fn unit(self) -> &'static str {
        match self {
            Component::X | Component::Y => "m",
            Component::Yaw => "rad",
            Component::Omega => "rad/s",
            Component::V => "m/s",
        }
    }
}

/// The goal posture relative to the start: x along the start heading, y to its left (m), yaw
/// relative to the start yaw (rad), and the terminal speed (m/s) and yaw rate (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// Forward distance in the start frame, m.
    pub x: f64,
    /// Leftward distance in the start frame, m.
    pub y: f64,
    /// Heading change, rad.
    #[serde(default)]
    pub yaw: f64,
    /// Terminal speed, m/s (also the commanded terminal speed of the ideal-actuator profile).
    pub v: f64,
    /// Terminal yaw rate, rad/s.
    #[serde(default)]
    pub omega: f64,
}

impl Goal {
    /// The goal in world coordinates, for a start at `start`: start ⊕ goal.
    pub fn to_world(&self, start: PlanarPose) -> PlanarPose {
        let (s, c) = start.yaw.sin_cos();
        PlanarPose {
            x: start.x + c * self.x - s * self.y,
            y: start.y + s * self.x + c * self.y,
            yaw: wrap_angle(start.yaw + self.yaw),
        }
    }

    /// Straight-line distance from the start, m.
    pub fn distance(&self) -> f64 {
        self.x.hypot(self.y)
    }
}

/// Which terminal components are constrained (any subset).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Constraints {
    /// Constrain x.
    pub x: bool,
    /// Constrain y.
    pub y: bool,
    /// Constrain yaw.
    pub yaw: bool,
    /// Constrain the terminal yaw rate.
    pub omega: bool,
    /// Constrain the achieved terminal speed.
    pub v: bool,
}

impl Default for Constraints {
    /// The paper's set: x, y, yaw and ω.
    fn default() -> Self {
        Self {
            x: true,
            y: true,
            yaw: true,
            omega: true,
            v: false,
        }
    }
}

impl Constraints {
    /// Whether `c` is constrained.
    pub fn contains(&self, c: Component) -> bool {
        match c {
            Component::X => self.x,
            Component::Y => self.y,
            Component::Yaw => self.yaw,
            Component::Omega => self.omega,
            Component::V => self.v,
        }
    }

    /// The constrained components, in residual order.
    pub fn components(&self) -> impl Iterator<Item = Component> + '_ {
        Component::ALL.into_iter().filter(|c| self.contains(*c))
    }

    /// Number of constrained components.
    pub fn count(&self) -> usize {
        self.components().count()
    }
}

/// Convergence tolerances per component (defaults: the paper's 1 mm, 1 mm, 0.01 rad,
/// 0.01 rad/s, and 0.01 m/s).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tolerances {
    /// |Δx| tolerance, m.
    pub x_m: f64,
    /// |Δy| tolerance, m.
    pub y_m: f64,
    /// |Δyaw| tolerance, rad.
    pub yaw_rad: f64,
    /// |Δω| tolerance, rad/s.
    pub omega_rad_s: f64,
    /// |Δv| tolerance, m/s.
    pub v_m_s: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            x_m: 1e-3,
            y_m: 1e-3,
            yaw_rad: 0.01,
            omega_rad_s: 0.01,
            v_m_s: 0.01,
        }
    }
}

impl Tolerances {
    /// Tolerance of component `c`.
    pub fn of(&self, c: Component) -> f64 {
        match c {
            Component::X => self.x_m,
            Component::Y => self.y_m,
            Component::Yaw => self.yaw_rad,
            Component::Omega => self.omega_rad_s,
            Component::V => self.v_m_s,
        }
    }
}

/// Terminal error (achieved − goal) per component, in the start's frame; yaw wrapped.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct TerminalError {
    /// x error in the start frame, m.
    pub x: f64,
    /// y error in the start frame, m.
    pub y: f64,
    /// Wrapped yaw error, rad.
    pub yaw: f64,
    /// Yaw-rate error, rad/s.
    pub omega: f64,
    /// Speed error, m/s.
    pub v: f64,
}

impl TerminalError {
    /// The error of a terminal state against a goal, for a start at `start`.
    pub fn between(state: &VehicleState, start: PlanarPose, goal: &Goal) -> Self {
        let (s, c) = start.yaw.sin_cos();
        let (dx, dy) = (state.x - start.x, state.y - start.y);
        let (x_rel, y_rel) = (c * dx + s * dy, -s * dx + c * dy);
        Self {
            x: x_rel - goal.x,
            y: y_rel - goal.y,
            yaw: wrap_angle(state.yaw_unwrapped - start.yaw - goal.yaw),
            omega: state.omega - goal.omega,
            v: state.v - goal.v,
        }
    }

    /// Component `c` of the error.
    pub fn of(&self, c: Component) -> f64 {
        match c {
            Component::X => self.x,
            Component::Y => self.y,
            Component::Yaw => self.yaw,
            Component::Omega => self.omega,
            Component::V => self.v,
        }
    }

    /// Position miss √(Δx² + Δy²), m.
    pub fn distance(&self) -> f64 {
        self.x.hypot(self.y)
    }

    /// Whether every constrained component is within its tolerance.
    pub fn within(&self, constraints: &Constraints, tolerances: &Tolerances) -> bool {
        constraints
            .components()
            .all(|c| self.of(c).abs() <= tolerances.of(c))
    }
}
