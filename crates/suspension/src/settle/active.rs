//! The active-set steps of a settle: the set it starts from, the most violated inequality,
//! the reactions of the set's constraints and which equation leaves for an entering one.

use super::dense::{SENSITIVITY_INPUTS, solve_in_place};
use super::{MAX_UNKNOWNS, Settler};
use crate::active_set::{ActiveSet, Constraint};
use crate::suspension::{Suspension, WheelFrame};
use crate::{Configuration, MAX_JOINTS, MAX_WHEELS};

/// A free joint beyond its limit by more than this (rad) makes the active set lock it.
const JOINT_LIMIT_SLACK_RAD: f64 = 1e-12;

impl<S: Suspension> Settler<S> {
    /// The set a settle starts from without a seed's: every wheel touching when there are as
    /// many wheels as unknowns; for a rigid chassis with more wheels, the three whose triangle
    /// (seen from above, at zero coordinates) best contains the load point — largest
    /// smallest barycentric coordinate; otherwise the first `unknowns` wheels.
    pub(super) fn default_set(&self, steering: &[f64; MAX_WHEELS]) -> ActiveSet {
        let (rows, cols) = (
            self.suspension.wheel_count().min(MAX_WHEELS),
            3 + self.suspension.coordinate_count(),
        );
        if rows <= cols {
            return ActiveSet::all_contacts(rows);
        }
        if cols != 3 {
            return ActiveSet::all_contacts(cols);
        }
        let mut frames = [WheelFrame::ZERO; MAX_WHEELS];
        self.suspension
            .wheel_frames(&[0.0; MAX_JOINTS], steering, &mut frames);
        let load = self.load_point_m();
        let xy: [(f64, f64); MAX_WHEELS] =
            std::array::from_fn(|i| (frames[i].centre_m.x - load.x, frames[i].centre_m.y - load.y));
        let cross = |a: (f64, f64), b: (f64, f64)| a.0 * b.1 - a.1 * b.0;
        let mut best = (f64::NEG_INFINITY, ActiveSet::all_contacts(3));
        for i in 0..rows {
            for j in i + 1..rows {
                for k in j + 1..rows {
                    let (a, b, c) = (xy[i], xy[j], xy[k]);
                    let d = cross((b.0 - a.0, b.1 - a.1), (c.0 - a.0, c.1 - a.1));
                    if d.abs() <= 1e-12 {
                        continue;
                    }
                    // Barycentric coordinates of the load point.
                    let score = (cross(b, c) / d).min(cross(c, a) / d).min(cross(a, b) / d);
                    if score > best.0 {
                        best = (
                            score,
                            ActiveSet {
                                contacts: (1 << i) | (1 << j) | (1 << k),
                                at_min: 0,
                                at_max: 0,
                            },
                        );
                    }
                }
            }
        }
        best.1
    }

    /// The most violated inequality outside `set` at `state` (whose contacts are the
    /// workspace's): a free joint beyond its limit by more than [`JOINT_LIMIT_SLACK_RAD`]
    /// (when limits are checked), else a free wheel more than the tolerance below the terrain.
    pub(super) fn violation(
        &self,
        configuration: &Configuration,
        set: &ActiveSet,
    ) -> Option<Constraint> {
        // The configuration flags every joint at or beyond a limit: only those are looked at.
        let locked = set.at_min | set.at_max;
        if self.options.check_joint_limits && configuration.joints_at_limit & !locked != 0 {
            let mut worst = (JOINT_LIMIT_SLACK_RAD, None);
            for (k, (limit, angle)) in self
                .suspension
                .joint_limits()
                .iter()
                .zip(configuration.joints())
                .enumerate()
            {
                if set.lock(k).is_some() {
                    continue;
                }
                for (excess, upper) in [
                    (angle - limit.max_rad, true),
                    (limit.min_rad - angle, false),
                ] {
                    if excess > worst.0 {
                        worst = (excess, Some(Constraint::Lock { joint: k, upper }));
                    }
                }
            }
            if worst.1.is_some() {
                return worst.1;
            }
        }
        let rows = self.work.rows;
        if set.contacts == ActiveSet::all_contacts(rows).contacts {
            return None;
        }
        let mut worst = (self.options.tolerance_m, None);
        for (i, w) in self.work.wheels.iter().enumerate().take(rows) {
            if !set.touches(i) && -w.contact.residual > worst.0 {
                worst = (-w.contact.residual, Some(Constraint::Contact(i)));
            }
        }
        worst.1
    }

    /// The quasi-static reactions of `set`'s constraints at the workspace's last evaluation:
    /// the multipliers λ of `∇z_load = Σ λ_c ∇margin_c` (the weight, acting at the load point,
    /// balanced by the contacts' normal forces and the stops' torques; λ ≥ 0 pushes). The plain
    /// system reuses the LU factors of its last Newton step (a Jacobian a micrometre from the
    /// solution: the multipliers are good to ~1e-6 relative, plenty for their signs); other
    /// sets form the gradients. `None` for a set that is not square or singular.
    pub(super) fn reactions(
        &self,
        set: &ActiveSet,
        cols: usize,
    ) -> Option<([Constraint; MAX_UNKNOWNS], [f64; MAX_UNKNOWNS])> {
        let mut active = [Constraint::Contact(0); MAX_UNKNOWNS];
        let mut count = 0;
        for c in set.constraints() {
            *active.get_mut(count)? = c;
            count += 1;
        }
        if count != cols {
            return None;
        }
        let arm = self.work.rotation * self.load_point_m();
        let mut load = [0.0; MAX_UNKNOWNS];
        load[0] = 1.0;
        load[1] = self.work.roll_axis.cross(&arm).z;
        load[2] = self.work.pitch_axis.cross(&arm).z;
        let plain = active
            .iter()
            .take(count)
            .enumerate()
            .all(|(i, c)| *c == Constraint::Contact(i));
        if plain && self.lu.solve_transposed(&mut load) {
            return Some((active, load));
        }
        // Gᵀ λ = ∇z_load, G's rows the constraints' margin gradients.
        let mut a = [[0.0; MAX_UNKNOWNS]; MAX_UNKNOWNS];
        let mut b = [[0.0; SENSITIVITY_INPUTS]; MAX_UNKNOWNS];
        for (c, con) in active.iter().enumerate().take(count) {
            let g = self.margin_gradient(*con);
            for (r, v) in g.iter().enumerate().take(cols) {
                a[r][c] = *v;
            }
        }
        for (row, v) in b.iter_mut().zip(&load).take(cols) {
            row[0] = *v;
        }
        if !solve_in_place(&mut a, &mut b, cols, 1) {
            return None;
        }
        let mut lambda = [0.0; MAX_UNKNOWNS];
        for (l, row) in lambda.iter_mut().zip(&b).take(cols) {
            *l = row[0];
        }
        Some((active, lambda))
    }

    /// The dual step of the active set: the constraint of `set` with the most negative
    /// reaction (below −1e-6 of the largest), and the inactive one that the motion releasing it
    /// (its margin opening, every other active margin held) closes first — a lifted wheel
    /// coming down, a free joint reaching a stop. `None` when every reaction pushes, or when the
    /// released motion closes no margin (no other equilibrium nearby: the vehicle would tip
    /// over; the set is kept, and the hazards' stability margin reports it).
    pub(super) fn pulling(
        &self,
        set: &ActiveSet,
        configuration: &Configuration,
        cols: usize,
    ) -> Option<(Constraint, Constraint)> {
        if self.lu.is_factored() && *set == ActiveSet::all_contacts(self.work.rows) {
            // The plain system (its set has no inactive constraint but the joint limits): a
            // cheap first look at the reactions' signs, with the last step's factors.
            let arm = self.work.rotation * self.load_point_m();
            let mut load = [0.0; MAX_UNKNOWNS];
            load[0] = 1.0;
            load[1] = self.work.roll_axis.cross(&arm).z;
            load[2] = self.work.pitch_axis.cross(&arm).z;
            if self.lu.solve_transposed(&mut load) {
                let largest = load.iter().fold(0.0_f64, |m, l| m.max(l.abs()));
                if load.iter().all(|l| *l >= -1e-6 * largest) {
                    return None;
                }
            }
        }
        let (active, lambda) = self.reactions(set, cols)?;
        let largest = lambda
            .iter()
            .take(cols)
            .fold(0.0_f64, |m, l| m.max(l.abs()));
        let (mut worst, mut leaving) = (-1e-6 * largest, None);
        for (k, l) in lambda.iter().enumerate().take(cols) {
            if *l < worst {
                worst = *l;
                leaving = Some(k);
            }
        }
        let leaving = leaving?;
        // The released motion d: G d = e_leaving.
        let mut a = [[0.0; MAX_UNKNOWNS]; MAX_UNKNOWNS];
        let mut b = [[0.0; SENSITIVITY_INPUTS]; MAX_UNKNOWNS];
        for (c, con) in active.iter().enumerate().take(cols) {
            if let Some(row) = a.get_mut(c) {
                *row = self.margin_gradient(*con);
            }
        }
        if let Some(row) = b.get_mut(leaving) {
            row[0] = 1.0;
        }
        if !solve_in_place(&mut a, &mut b, cols, 1) {
            return None;
        }
        let mut d = [0.0; MAX_UNKNOWNS];
        for (v, row) in d.iter_mut().zip(&b).take(cols) {
            *v = row[0];
        }
        let rate = |g: &[f64; MAX_UNKNOWNS]| -> f64 {
            g.iter().zip(&d).take(cols).map(|(g, d)| g * d).sum()
        };
        // First margin to close along d (the primal ratio test, linearised).
        let mut first: Option<(f64, Constraint)> = None;
        let mut consider = |margin: f64, r: f64, c: Constraint| {
            if r < -1e-12 {
                let t = margin.max(0.0) / -r;
                if first.is_none_or(|(best, _)| t < best) {
                    first = Some((t, c));
                }
            }
        };
        for i in 0..self.work.rows {
            if !set.touches(i) {
                let gap = self.work.wheels[i].contact.residual;
                consider(
                    gap,
                    rate(&self.work.jacobian_row(i)),
                    Constraint::Contact(i),
                );
            }
        }
        if self.options.check_joint_limits {
            for (k, (limit, angle)) in self
                .suspension
                .joint_limits()
                .iter()
                .zip(configuration.joints())
                .enumerate()
            {
                if set.lock(k).is_some() {
                    continue;
                }
                for (margin, upper) in [
                    (limit.max_rad - angle, true),
                    (angle - limit.min_rad, false),
                ] {
                    let c = Constraint::Lock { joint: k, upper };
                    consider(margin, rate(&self.margin_gradient(c)), c);
                }
            }
        }
        let (_, entering) = first?;
        Some((active[leaving], entering))
    }

    /// Gradient of constraint `c`'s margin (a wheel's gap, a joint's distance to its limit)
    /// with respect to the unknowns, at the workspace's last evaluation.
    pub(super) fn margin_gradient(&self, c: Constraint) -> [f64; MAX_UNKNOWNS] {
        match c {
            Constraint::Contact(i) => self.work.jacobian_row(i),
            Constraint::Lock { joint, upper } => {
                let mut g = [0.0; MAX_UNKNOWNS];
                let sign = if upper { -1.0 } else { 1.0 };
                for (i, v) in g.iter_mut().skip(3).enumerate().take(self.work.coords) {
                    let mut unit = [0.0; MAX_JOINTS];
                    unit[i] = 1.0;
                    let rate = self.suspension.joint_rates(&unit);
                    *v = sign * rate[joint];
                }
                g
            }
        }
    }

    /// The equation of `set` to release for `entering`: the dual-simplex ratio test on the
    /// linearisation at the workspace's state (see [`settle`](Self::settle)). `None` when no
    /// release lets the entering inequality be met with the released margin opening.
    pub(super) fn leaving(
        &self,
        set: &ActiveSet,
        entering: Constraint,
        cols: usize,
    ) -> Option<Constraint> {
        let mut active = [Constraint::Contact(0); MAX_UNKNOWNS];
        let mut count = 0;
        for c in set.constraints() {
            *active.get_mut(count)? = c;
            count += 1;
        }
        if count != cols {
            return None;
        }
        // Gᵀ [y λ] = [g_e, ∂z/∂u]: g_e = Σ y_c g_c, ∂z/∂u = Σ λ_c g_c.
        let mut a = [[0.0; MAX_UNKNOWNS]; MAX_UNKNOWNS];
        let mut b = [[0.0; SENSITIVITY_INPUTS]; MAX_UNKNOWNS];
        for (c, con) in active.iter().enumerate().take(count) {
            let g = self.margin_gradient(*con);
            for (r, v) in g.iter().enumerate().take(cols) {
                a[r][c] = *v;
            }
        }
        let ge = self.margin_gradient(entering);
        // ∂(height of the load point P)/∂u: 1 for z, (axis × R·P)_z for roll and pitch.
        let arm = self.work.rotation * self.load_point_m();
        // The suspension's coordinates do not move the body, so neither P.
        let mut load = [0.0; MAX_UNKNOWNS];
        load[0] = 1.0;
        load[1] = self.work.roll_axis.cross(&arm).z;
        load[2] = self.work.pitch_axis.cross(&arm).z;
        for (r, (g, l)) in ge.iter().zip(load).enumerate().take(cols) {
            b[r][0] = *g;
            b[r][1] = l;
        }
        if !solve_in_place(&mut a, &mut b, cols, 2) {
            return None;
        }
        let scale = b.iter().take(cols).fold(0.0_f64, |m, r| m.max(r[0].abs()));
        let mut best: Option<(f64, f64, Constraint)> = None;
        for (con, r) in active.iter().zip(&b).take(count) {
            let (y, load) = (r[0], r[1]);
            if y.is_nan() || y <= 1e-9 * scale {
                continue;
            }
            let ratio = load.max(0.0) / y;
            let better = match best {
                None => true,
                Some((q, yb, _)) => ratio < q || (ratio == q && y > yb),
            };
            if better {
                best = Some((ratio, y, *con));
            }
        }
        best.map(|(_, _, c)| c)
    }
}
