//! Short entry points: a cold settle, a settle from a seed, and the settles of a path of poses,
//! each warm-started from the previous success when it is close.

use roughtraj_terrain::Terrain;

use super::Settler;
use crate::contact::wrap_angle;
use crate::error::SettleError;
use crate::suspension::Suspension;
use crate::{Configuration, PlanarPose};

/// Along a path ([`Settler::settle_path`], [`Settler::settle_next`]), a pose at most this far
/// (horizontally) from the previous settled pose is warm-started from its configuration, m.
pub const PATH_WARM_START_DISTANCE_M: f64 = 0.25;

/// Along a path, a pose whose heading differs by at most this from the previous settled pose's
/// is warm-started from its configuration, rad.
pub const PATH_WARM_START_YAW_RAD: f64 = 0.35;

impl<S: Suspension> Settler<S> {
    /// Settles at `pose` from the terrain's best-fit plane, no wheel steered:
    /// `settle(terrain, pose, None, &[])`.
    ///
    /// # Errors
    /// As [`settle`](Self::settle).
    pub fn settle_cold<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        pose: PlanarPose,
    ) -> Result<Configuration, SettleError> {
        self.settle(terrain, pose, None, &[])
    }

    /// Settles at `pose` warm-started from `seed`, no wheel steered:
    /// `settle(terrain, pose, Some(seed), &[])`.
    ///
    /// # Errors
    /// As [`settle`](Self::settle).
    pub fn settle_from<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        pose: PlanarPose,
        seed: &Configuration,
    ) -> Result<Configuration, SettleError> {
        self.settle(terrain, pose, Some(seed), &[])
    }

    /// Settles `pose` as the next pose of a path whose last success is `previous`: warm-started
    /// from it when `pose` is within [`PATH_WARM_START_DISTANCE_M`] and
    /// [`PATH_WARM_START_YAW_RAD`] of its pose, else cold; a warm start that fails is retried
    /// cold. On success `previous` becomes the new configuration; a failure leaves it as it
    /// was, so one bad pose does not change how the next ones start.
    /// [`last_evaluations`](Self::last_evaluations) counts both attempts' evaluations.
    ///
    /// # Errors
    /// As [`settle`](Self::settle) (the cold attempt's error when a warm one was retried).
    pub fn settle_next<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        pose: PlanarPose,
        previous: &mut Option<Configuration>,
        steering_rad: &[f64],
    ) -> Result<Configuration, SettleError> {
        let seed = previous.as_ref().filter(|c| {
            let q = c.pose();
            (q.x - pose.x).hypot(q.y - pose.y) <= PATH_WARM_START_DISTANCE_M
                && wrap_angle(q.yaw - pose.yaw).abs() <= PATH_WARM_START_YAW_RAD
        });
        let mut result = self.settle(terrain, pose, seed, steering_rad);
        if result.is_err() && seed.is_some() {
            let warm_evaluations = self.last_evaluations;
            result = self.settle(terrain, pose, None, steering_rad);
            self.last_evaluations += warm_evaluations;
        }
        if let Ok(c) = &result {
            *previous = Some(*c);
        }
        result
    }

    /// Settles each of `poses` in turn, with the same steering angles (one per wheel, or empty
    /// for none), each as [`settle_next`](Self::settle_next) after the previous successes:
    /// warm-started from the last success when close, cold otherwise or when the warm start
    /// fails. Lazy: each item is settled when the iterator reaches it (`collect` it for a
    /// `Vec`); the path's first pose settles cold.
    ///
    /// # Errors
    /// Each item is its pose's result; a failed pose does not stop the path.
    pub fn settle_path<'a, T, I>(
        &'a mut self,
        terrain: &'a T,
        poses: I,
        steering_rad: &'a [f64],
    ) -> impl Iterator<Item = Result<Configuration, SettleError>> + 'a
    where
        T: Terrain + ?Sized,
        I: IntoIterator<Item = PlanarPose>,
        I::IntoIter: 'a,
    {
        let mut previous = None;
        poses
            .into_iter()
            .map(move |pose| self.settle_next(terrain, pose, &mut previous, steering_rad))
    }
}
