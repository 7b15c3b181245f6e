//! The settle solver: Newton on the contact residuals of an active set of touching wheels and
//! locked joints.
//!
//! One concept per module:
//! - [`options`]: [`SettleOptions`] and their validation;
//! - [`results`]: the public result types ([`SuspensionState`], [`Evaluation`],
//!   [`StateDerivative`], [`Sensitivity`]);
//! - [`workspace`]: one evaluation of every wheel's contact, its Jacobian rows and pose
//!   derivatives;
//! - [`problem`]: the contact problem handed to a Newton engine, and which engine solves a set;
//! - [`cold`]: the cold start (the terrain's best-fit plane under the wheels);
//! - [`active`]: the active-set steps (the violated inequality, the reactions, which equation
//!   leaves);
//! - [`path`]: the short entry points (a cold settle, a settle from a seed, a path of poses);
//! - [`warm`]: the warm start a configuration carries (rim-search starts, first-order pose
//!   rates) and the prediction made from it;
//! - [`dense`]: a small dense solve for the sensitivity and active-set systems;
//! - [`settler`]: the [`Settler`] itself.

mod active;
mod cold;
mod dense;
mod options;
mod path;
mod problem;
mod results;
mod settler;
mod warm;
mod workspace;

pub use options::SettleOptions;
pub use path::{PATH_WARM_START_DISTANCE_M, PATH_WARM_START_YAW_RAD};
pub use results::{Evaluation, Sensitivity, StateDerivative, SuspensionState};
pub use settler::Settler;
pub(crate) use warm::WarmStart;

use crate::MAX_JOINTS;

/// Most unknowns the solver can carry: z, roll, pitch and [`MAX_JOINTS`] coordinates.
pub const MAX_UNKNOWNS: usize = 3 + MAX_JOINTS;

/// Most changes of the active set (a wheel lifting or touching down, a joint locking or
/// unlocking) one settle may make before it fails with [`SettleError::ActiveSetNotSettled`](crate::SettleError::ActiveSetNotSettled).
/// Each change costs one Newton solve of the new set; a real rover needs one per joint that
/// reaches its limit (a rigid chassis: one or two to find its three supporting wheels).
pub const MAX_ACTIVE_SET_CHANGES: usize = 16;
