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
    /// How the rates changed over the last move of at least [`BEND_MIN_MOVE_M`]: `(A − A₀,
    /// pose − pose₀)`, A₀ the rates of the configuration that seeded it (shorter moves keep
    /// their seed's). A settle seeded with this configuration adds the second-order term
    /// along that move's direction to its prediction (see [`predict`]).
    pub bend: Option<Bend>,
}

/// The rates' change over a move and the move: `(ΔA, Δpose)` (see [`WarmStart::bend`]).
pub(crate) type Bend = ([[f64; 3]; MAX_UNKNOWNS], [f64; 3]);

/// Moves shorter than this (m, horizontally) keep their seed's [`WarmStart::bend`]: over a
/// millimetre step (RK4's fourth stage to the step's end) the rates' difference is mostly the
/// kept rates' own ~1e-6 error, which a division by the move would amplify.
pub(crate) const BEND_MIN_MOVE_M: f64 = 0.01;

impl WarmStart {
    /// Nothing known (a hand-made configuration).
    pub const NONE: WarmStart = WarmStart {
        slopes: [0.0; MAX_WHEELS],
        sin_cos: [(0.0, 1.0); MAX_WHEELS],
        pose_rates: None,
        bend: None,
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

/// The [`WarmStart::bend`] of a configuration settled at `pose` with fresh rates `rates`,
/// seeded (on the same active set) by one at `seed` = (pose₀, A₀) whose own bend was
/// `seed_bend`.
pub(super) fn bend(
    rates: &[[f64; 3]; MAX_UNKNOWNS],
    seed: Option<&(PlanarPose, [[f64; 3]; MAX_UNKNOWNS])>,
    seed_bend: Option<Bend>,
    pose: &PlanarPose,
    cols: usize,
) -> Option<Bend> {
    let (a, (from, a0)) = (rates, seed?);
    let dp = [
        pose.x - from.x,
        pose.y - from.y,
        wrap_angle(pose.yaw - from.yaw),
    ];
    if dp[0] * dp[0] + dp[1] * dp[1] < BEND_MIN_MOVE_M * BEND_MIN_MOVE_M {
        return seed_bend;
    }
    let mut da = [[0.0; 3]; MAX_UNKNOWNS];
    for ((d, r), r0) in da.iter_mut().zip(a).zip(a0).take(cols) {
        for c in 0..3 {
            d[c] = r[c] - r0[c];
        }
    }
    Some((da, dp))
}

/// Moves the unknowns `u` (z, roll, pitch, coordinates…) of a configuration settled at `from`
/// to their prediction at `to`: first order, `u + (du/dpose)·Δpose` (the yaw's change
/// wrapped), plus — with a [`WarmStart::bend`] `(ΔA, δ)` — the second-order term along the
/// bend's move, `½ (Δpose·δ)/|δ|² · ΔA·Δpose` (the rates' change per unit move along δ, `ΔA/|δ|`,
/// is the second derivative along δ; a path's consecutive moves are nearly parallel, so the
/// part of Δpose along δ carries most of the term). Only a start: the settle's Newton
/// iteration is the judge, and a poor bend costs iterations, not accuracy. On the §6.1 crater
/// it saves one of the three evaluations in ~60% of the forward simulator's half-step settles
/// (docs/performance.md).
/// A prediction that moves z by more than 0.25 m or an angle by more than 0.5 rad (the settle's
/// trust limits per Newton step) is scaled down to them: far from the seed it is no better
/// than the seed itself.
pub(super) fn predict(
    u: &mut [f64; MAX_UNKNOWNS],
    rates: &[[f64; 3]; MAX_UNKNOWNS],
    bend: Option<&Bend>,
    from: &PlanarPose,
    to: &PlanarPose,
    cols: usize,
) {
    let d = [to.x - from.x, to.y - from.y, wrap_angle(to.yaw - from.yaw)];
    let mut du = [0.0; MAX_UNKNOWNS];
    let mut scale = 1.0_f64;
    let along = bend.and_then(|(_, dp)| {
        let n2 = dp[0] * dp[0] + dp[1] * dp[1];
        (n2 > 0.0).then(|| 0.5 * (d[0] * dp[0] + d[1] * dp[1]) / n2)
    });
    for (j, (out, r)) in du.iter_mut().zip(rates).enumerate().take(cols) {
        *out = r[0] * d[0] + r[1] * d[1] + r[2] * d[2];
        if let (Some(w), Some((da, _))) = (along, bend) {
            let q = &da[j];
            *out += w * (q[0] * d[0] + q[1] * d[1] + q[2] * d[2]);
        }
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

    fn rocky7_disc() -> Settler<RockerBogie> {
        Settler::new(
            RockerBogie::rocky7(),
            ContactModel::Disc,
            SettleOptions::default(),
        )
        .unwrap()
    }

    /// The second-order term along the path saves evaluations on 10 cm moves (the forward
    /// simulator's half steps) without changing the answer: the same poses settled from the same
    /// seeds with their bends removed take more evaluations and end within 1e-8 of them.
    #[test]
    fn the_bend_saves_evaluations_on_half_step_moves() {
        let terrain = roughtraj_testkit::oracle_waves().expect("valid waves");
        let mut settler = rocky7_disc();
        let mut flat = rocky7_disc();
        let mut pose = PlanarPose {
            x: -0.9,
            y: -0.3,
            yaw: 0.3,
        };
        let mut seed = settler.settle(&terrain, pose, None, &[]).unwrap();
        let (mut with, mut without, mut bent) = (0, 0, 0);
        for _ in 0..14 {
            pose.x += 0.1 * pose.yaw.cos();
            pose.y += 0.1 * pose.yaw.sin();
            pose.yaw += 0.03;
            let mut plain_seed = seed;
            plain_seed.warm.bend = None;
            bent += usize::from(seed.warm.bend.is_some());
            let c = settler.settle(&terrain, pose, Some(&seed), &[]).unwrap();
            with += settler.last_evaluations();
            let d = flat.settle(&terrain, pose, Some(&plain_seed), &[]).unwrap();
            without += flat.last_evaluations();
            for (a, b) in [(c.z, d.z), (c.roll, d.roll), (c.pitch, d.pitch)]
                .into_iter()
                .chain(c.joints().iter().copied().zip(d.joints().iter().copied()))
            {
                assert!((a - b).abs() < 1e-8, "{a} vs {b}");
            }
            seed = c;
        }
        assert!(
            bent >= 13,
            "every seed after the first carries a bend ({bent})"
        );
        // Measured: 35 against 42 (three each without: the bend saves the third in half the
        // settles).
        assert!(
            with + 5 <= without,
            "{with} evaluations with the bend, {without} without"
        );
    }

    /// The first-order rates a settle keeps for its warm starts are the implicit function
    /// theorem's derivatives: they agree with [`Settler::sensitivity`], which finds the
    /// contacts again (to 1e-9 m) and solves its own system at the solution.
    #[test]
    fn the_kept_pose_rates_are_the_sensitivity() {
        let terrain = roughtraj_testkit::oracle_waves().expect("valid waves");
        let mut settler = rocky7_disc();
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
