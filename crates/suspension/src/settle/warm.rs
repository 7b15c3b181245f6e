//! The warm start a settled configuration carries for the next settle seeded with it, and the
//! first-order prediction made from it.

use super::{MAX_UNKNOWNS, Settler};
use crate::active_set::ActiveSet;
use crate::contact::RimStart;
use crate::contact::wrap_angle;
use crate::suspension::Suspension;
use crate::{Configuration, MAX_WHEELS, PlanarPose};

/// The private part of a [`Configuration`](crate::Configuration) that a settle seeded with it starts from, kept apart
/// from the configuration's public data: the rim searches' secant slopes and the `(sin, cos)`
/// of their contact angles, and how the settled unknowns move with the pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WarmStart {
    /// Secant slopes of the rim searches (disc model; 0 when unknown): the next settle's
    /// searches start with them.
    pub slopes: [f64; MAX_WHEELS],
    /// `(sin, cos)` of each contact angle (disc model): the next settle's searches start from
    /// them without an atan2.
    pub sin_cos: [(f64, f64); MAX_WHEELS],
    /// `d(z, roll, pitch, coordinates…)/d(x, y, yaw)` at the configuration, when known: the
    /// implicit function theorem on its contact system, `−(∂e/∂u)⁻¹ ∂e/∂pose`, with the
    /// settle's last LU factors. A settle seeded with the configuration at another pose starts
    /// from the first-order prediction `u + (du/dpose)·Δpose` instead of `u` (see
    /// [`Settler::settle`]).
    pub pose_rates: Option<[[f64; 3]; MAX_UNKNOWNS]>,
}

impl WarmStart {
    /// Nothing known (a hand-made configuration).
    pub const NONE: WarmStart = WarmStart {
        slopes: [0.0; MAX_WHEELS],
        sin_cos: [(0.0, 1.0); MAX_WHEELS],
        pose_rates: None,
    };
}

/// Where wheel `i`'s rim search starts when seeded with `configuration` (settled with the same
/// contact model): its contact's rim angle (with its sin and cos), the terrain normal found
/// there (seen in the wheel's new frame), the search's secant slope and the contact point. The
/// pose may have moved: the configuration's tangent planes are not reused.
pub(super) fn rim_start(configuration: &Configuration, i: usize) -> RimStart {
    let c = &configuration.contacts[i];
    RimStart {
        angle: configuration.contact_angles[i],
        normal: Some(c.normal),
        slope: configuration.warm.slopes[i],
        angle_sin_cos: Some(configuration.warm.sin_cos[i]),
        point_xy: Some((c.point.x, c.point.y)),
        plane: None,
    }
}

impl<S: Suspension> Settler<S> {
    /// `du/d(x, y, yaw)` at the last solve's solution (see [`WarmStart::pose_rates`]), from the
    /// LU factors of its last Newton step; `None` off the plain system (every wheel touching,
    /// no lock) or when the solve took no step (no factors).
    pub(super) fn pose_rates(
        &self,
        set: &ActiveSet,
        cols: usize,
    ) -> Option<[[f64; 3]; MAX_UNKNOWNS]> {
        let rows = self.work.rows;
        if rows != cols || *set != ActiveSet::all_contacts(rows) || !self.lu.is_factored() {
            return None;
        }
        let mut b = [[0.0; MAX_UNKNOWNS]; 3];
        for i in 0..rows {
            let d_pose = self.work.pose_gradient(i);
            for (column, d) in b.iter_mut().zip(d_pose) {
                column[i] = d;
            }
        }
        if !self.lu.solve_many(&mut b) {
            return None;
        }
        let mut rates = [[0.0; 3]; MAX_UNKNOWNS];
        for (c, column) in b.iter().enumerate() {
            for (rate, v) in rates.iter_mut().zip(column.iter()).take(cols) {
                rate[c] = -v;
            }
        }
        rates
            .iter()
            .take(cols)
            .all(|r| r.iter().all(|v| v.is_finite()))
            .then_some(rates)
    }
}

/// Moves the unknowns `u` (z, roll, pitch, coordinates…) of a configuration settled at `from`
/// to their first-order prediction at `to`, `u + (du/dpose)·Δpose` (the yaw's change wrapped).
/// A prediction that moves z by more than 0.25 m or an angle by more than 0.5 rad (the settle's
/// trust limits per Newton step) is scaled down to them: far from the seed it is no better
/// than the seed itself.
pub(super) fn predict(
    u: &mut [f64; MAX_UNKNOWNS],
    rates: &[[f64; 3]; MAX_UNKNOWNS],
    from: &PlanarPose,
    to: &PlanarPose,
    cols: usize,
) {
    let d = [to.x - from.x, to.y - from.y, wrap_angle(to.yaw - from.yaw)];
    let mut du = [0.0; MAX_UNKNOWNS];
    let mut scale = 1.0_f64;
    for (j, (out, r)) in du.iter_mut().zip(rates).enumerate().take(cols) {
        *out = r[0] * d[0] + r[1] * d[1] + r[2] * d[2];
        let limit = if j == 0 { 0.25 } else { 0.5 };
        if out.abs() > limit {
            scale = scale.min(limit / out.abs());
        }
    }
    if !du.iter().all(|v| v.is_finite()) {
        return;
    }
    for (v, d) in u.iter_mut().zip(du).take(cols) {
        *v += scale * d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settle::SettleOptions;
    use crate::{ContactModel, RockerBogie};

    /// The first-order rates a settle keeps for its warm starts are the implicit function
    /// theorem's derivatives: they agree with [`Settler::sensitivity`], which finds the
    /// contacts again (to 1e-9 m) and solves its own system at the solution.
    #[test]
    fn the_kept_pose_rates_are_the_sensitivity() {
        let terrain = roughtraj_testkit::oracle_waves().expect("valid waves");
        let mut settler = Settler::new(
            RockerBogie::rocky7(),
            ContactModel::Disc,
            SettleOptions::default(),
        )
        .unwrap();
        let mut seed = None;
        for k in 0..8 {
            let pose = PlanarPose {
                x: -0.6 + 0.1 * f64::from(k),
                y: 0.2 - 0.05 * f64::from(k),
                yaw: 0.4 + 0.02 * f64::from(k),
            };
            let c = settler
                .settle(&terrain, pose, seed.as_ref(), &[])
                .expect("settles");
            let rates = c.warm.pose_rates.expect("the settle took a Newton step");
            let s = settler.sensitivity(&terrain, &c, &[]).expect("derivatives");
            for (axis, d) in [&s.x, &s.y, &s.yaw].into_iter().enumerate() {
                let expected = [d.z, d.roll, d.pitch]
                    .into_iter()
                    .chain(d.coordinates().iter().copied());
                for (j, e) in expected.enumerate() {
                    let got = rates[j][axis];
                    assert!(
                        (got - e).abs() <= 1e-5 * (1.0 + e.abs()),
                        "pose {k}, unknown {j}, axis {axis}: kept {got}, sensitivity {e}"
                    );
                }
            }
            seed = Some(c);
        }
    }
}
