//! The active set of a settle — which wheels touch (their contact is an equation) and which
//! joints are locked at a limit — and the reduced unknowns such a set leaves free.
//!
//! A settle solves a square system: as many equations (touching wheels and locked joints) as
//! unknowns `u = (z, roll, pitch, coordinates…)`. A locked joint is a linear equation on the
//! coordinates (`a·q + c = bound`, `a` from [`Suspension::joint_rates`]); [`Reduction`]
//! eliminates one coordinate per lock, so the Newton solve runs on the remaining unknowns and
//! the locked joint sits exactly at its bound.

use crate::settle::MAX_UNKNOWNS;
use crate::suspension::Suspension;
use crate::{MAX_JOINTS, MAX_WHEELS};

/// Which constraints a settle holds as equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct ActiveSet {
    /// Bit `i`: wheel `i` touches (its contact residual is an equation).
    pub contacts: u16,
    /// Bit `k`: joint `k` is locked at its lower limit.
    pub at_min: u16,
    /// Bit `k`: joint `k` is locked at its upper limit.
    pub at_max: u16,
}

/// One constraint of the active set, as the active-set loop swaps them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Constraint {
    /// Wheel `i`'s contact (gap ≥ 0).
    Contact(usize),
    /// Joint `joint` at its upper (`upper`) or lower limit (margin ≥ 0).
    Lock { joint: usize, upper: bool },
}

impl ActiveSet {
    /// Every one of `wheels` wheels touching, no joint locked.
    pub fn all_contacts(wheels: usize) -> Self {
        Self {
            contacts: mask(wheels),
            at_min: 0,
            at_max: 0,
        }
    }

    /// Whether wheel `i` touches.
    pub fn touches(&self, i: usize) -> bool {
        i < 16 && self.contacts & (1 << i) != 0
    }

    /// `Some(upper)` when joint `k` is locked (at its upper limit when `upper`).
    pub fn lock(&self, k: usize) -> Option<bool> {
        if k >= 16 {
            None
        } else if self.at_max & (1 << k) != 0 {
            Some(true)
        } else if self.at_min & (1 << k) != 0 {
            Some(false)
        } else {
            None
        }
    }

    /// Whether any joint is locked.
    pub fn has_locks(&self) -> bool {
        self.at_min | self.at_max != 0
    }

    /// Number of equations.
    pub fn size(&self) -> usize {
        (self.contacts.count_ones() + self.at_min.count_ones() + self.at_max.count_ones()) as usize
    }

    /// Whether the set fits a suspension of `wheels` wheels and `joints` joints with `unknowns`
    /// unknowns: bits only for existing wheels and joints, no joint locked at both limits, and
    /// as many equations as unknowns.
    pub fn fits(&self, wheels: usize, joints: usize, unknowns: usize) -> bool {
        self.contacts & !mask(wheels) == 0
            && (self.at_min | self.at_max) & !mask(joints) == 0
            && self.at_min & self.at_max == 0
            && self.size() == unknowns
    }

    /// The active constraints in a fixed order: touching wheels ascending, then locks by joint.
    pub fn constraints(&self) -> impl Iterator<Item = Constraint> + '_ {
        (0..MAX_WHEELS)
            .filter(|&i| self.touches(i))
            .map(Constraint::Contact)
            .chain((0..MAX_JOINTS).filter_map(|k| {
                self.lock(k)
                    .map(|upper| Constraint::Lock { joint: k, upper })
            }))
    }

    /// The set with `c` added.
    pub fn with(self, c: Constraint) -> Self {
        let mut s = self;
        match c {
            Constraint::Contact(i) => s.contacts |= bit(i),
            Constraint::Lock { joint, upper: true } => s.at_max |= bit(joint),
            Constraint::Lock {
                joint,
                upper: false,
            } => s.at_min |= bit(joint),
        }
        s
    }

    /// The set with `c` removed.
    pub fn without(self, c: Constraint) -> Self {
        let mut s = self;
        match c {
            Constraint::Contact(i) => s.contacts &= !bit(i),
            Constraint::Lock { joint, .. } => {
                s.at_max &= !bit(joint);
                s.at_min &= !bit(joint);
            }
        }
        s
    }
}

fn bit(i: usize) -> u16 {
    if i < 16 { 1 << i } else { 0 }
}

fn mask(n: usize) -> u16 {
    if n >= 16 { u16::MAX } else { (1u16 << n) - 1 }
}

/// The reduced system of an active set: its rows (the touching wheels) and its unknowns (every
/// unknown but one coordinate per locked joint, which the locks determine).
///
/// Each eliminated unknown is `u[index] = value − Σ_j coefficient[j]·w[j]`, `w` the free
/// unknowns (for a rocker-bogie every lock fixes one coordinate: the coefficients are zero and
/// the joint sits exactly at its bound).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Reduction {
    rows: [usize; MAX_WHEELS],
    row_count: usize,
    free: [usize; MAX_UNKNOWNS],
    free_count: usize,
    eliminated: [usize; MAX_JOINTS],
    value: [f64; MAX_JOINTS],
    coefficient: [[f64; MAX_UNKNOWNS]; MAX_JOINTS],
    eliminated_count: usize,
}

impl Reduction {
    /// The reduction of `set` for `suspension` (`unknowns` = 3 + its coordinate count). `None`
    /// when the locked joints' equations are dependent (a lock that the others already fix) or
    /// a locked joint does not depend on the coordinates.
    pub fn new<S: Suspension + ?Sized>(
        set: &ActiveSet,
        suspension: &S,
        unknowns: usize,
    ) -> Option<Self> {
        let coords = unknowns.saturating_sub(3).min(MAX_JOINTS);
        let limits = suspension.joint_limits();
        let offset = suspension.joints_from_coordinates(&[0.0; MAX_JOINTS]);
        // Lock rows: a_k·q = bound − c_k (a_k from the joint map's Jacobian, column by column).
        let mut rows = [[0.0; MAX_JOINTS]; MAX_JOINTS];
        let mut rhs = [0.0; MAX_JOINTS];
        let mut count = 0;
        for (k, (limit, offset)) in limits.iter().zip(offset).enumerate().take(MAX_JOINTS) {
            let Some(upper) = set.lock(k) else { continue };
            let bound = if upper { limit.max_rad } else { limit.min_rad };
            // At most one row per joint: `count` < MAX_JOINTS here.
            for (i, a) in rows[count].iter_mut().enumerate().take(coords) {
                let mut unit = [0.0; MAX_JOINTS];
                unit[i] = 1.0;
                *a = suspension.joint_rates(&unit)[k];
            }
            rhs[count] = bound - offset;
            count += 1;
        }
        // Gauss–Jordan with the largest pivot of each row: row r then reads
        // q[pivot[r]] + Σ_{non-pivot i} rows[r][i]·q[i] = rhs[r].
        let mut pivots = [0; MAX_JOINTS];
        let mut is_pivot = [false; MAX_JOINTS];
        for r in 0..count {
            let row = rows[r];
            // The largest nonzero entry among the coordinates not yet eliminated (NaN never).
            let largest = row
                .iter()
                .enumerate()
                .take(coords)
                .filter(|(i, _)| !is_pivot[*i])
                .fold(None, |best: Option<(usize, f64)>, (i, v)| {
                    if v.abs() > best.map_or(0.0, |(_, b)| b.abs()) {
                        Some((i, *v))
                    } else {
                        best
                    }
                });
            // None: the lock is dependent on the others or moves no coordinate.
            let (p, a) = largest.filter(|(_, a)| a.abs() > 1e-12)?;
            let inv = 1.0 / a;
            let scaled: [f64; MAX_JOINTS] =
                std::array::from_fn(|i| if i == p { 1.0 } else { row[i] * inv });
            let scaled_rhs = if a == 1.0 { rhs[r] } else { rhs[r] * inv };
            rows[r] = scaled;
            rhs[r] = scaled_rhs;
            for s in 0..count {
                if s != r {
                    let f = rows[s][p];
                    if f != 0.0 {
                        for i in 0..coords {
                            rows[s][i] -= f * scaled[i];
                        }
                        rows[s][p] = 0.0;
                        rhs[s] -= f * scaled_rhs;
                    }
                }
            }
            pivots[r] = p;
            is_pivot[p] = true;
        }
        let mut out = Reduction {
            rows: [0; MAX_WHEELS],
            row_count: 0,
            free: [0; MAX_UNKNOWNS],
            free_count: 0,
            eliminated: [0; MAX_JOINTS],
            value: [0.0; MAX_JOINTS],
            coefficient: [[0.0; MAX_UNKNOWNS]; MAX_JOINTS],
            eliminated_count: count,
        };
        for i in (0..suspension.wheel_count().min(MAX_WHEELS)).filter(|&i| set.touches(i)) {
            out.rows[out.row_count] = i;
            out.row_count += 1;
        }
        for u in 0..unknowns.min(MAX_UNKNOWNS) {
            if u < 3 || !is_pivot[u - 3] {
                out.free[out.free_count] = u;
                out.free_count += 1;
            }
        }
        for r in 0..count {
            let p = pivots[r];
            out.eliminated[r] = 3 + p;
            out.value[r] = rhs[r];
            for j in 0..out.free_count {
                let u = out.free[j];
                if u >= 3 {
                    out.coefficient[r][j] = rows[r][u - 3];
                }
            }
        }
        Some(out)
    }

    /// Wheels whose contacts are the system's rows, in order.
    pub fn rows(&self) -> &[usize] {
        &self.rows[..self.row_count]
    }

    /// Number of free unknowns (the system's columns).
    pub fn free_count(&self) -> usize {
        self.free_count
    }

    /// The full unknowns from the free ones (`w`, [`free_count`](Self::free_count) used).
    pub fn full(&self, w: &[f64]) -> [f64; MAX_UNKNOWNS] {
        let mut u = [0.0; MAX_UNKNOWNS];
        for (f, v) in self.free.iter().zip(w).take(self.free_count) {
            if let Some(x) = u.get_mut(*f) {
                *x = *v;
            }
        }
        for r in 0..self.eliminated_count.min(MAX_JOINTS) {
            let mut v = self.value[r];
            for (c, x) in self.coefficient[r].iter().zip(w).take(self.free_count) {
                if *c != 0.0 {
                    v -= c * x;
                }
            }
            if let Some(x) = u.get_mut(self.eliminated[r]) {
                *x = v;
            }
        }
        u
    }

    /// The free unknowns of `u`.
    pub fn reduce(&self, u: &[f64; MAX_UNKNOWNS]) -> [f64; MAX_UNKNOWNS] {
        let mut w = [0.0; MAX_UNKNOWNS];
        for (x, f) in w.iter_mut().zip(&self.free).take(self.free_count) {
            *x = u[*f];
        }
        w
    }

    /// A Jacobian row over the free unknowns from one over all unknowns (chain rule through
    /// the eliminated ones).
    pub fn reduce_row(&self, full: &[f64; MAX_UNKNOWNS]) -> [f64; MAX_UNKNOWNS] {
        let mut row = self.reduce(full);
        for r in 0..self.eliminated_count.min(MAX_JOINTS) {
            let d = full[self.eliminated[r]];
            for (x, c) in row
                .iter_mut()
                .zip(&self.coefficient[r])
                .take(self.free_count)
            {
                if *c != 0.0 {
                    *x -= d * c;
                }
            }
        }
        row
    }

    /// A derivative of all unknowns from one of the free unknowns (the locks' values do not
    /// move: an eliminated unknown's derivative is `−Σ coefficient·dw`, zero for a
    /// rocker-bogie's locked joint).
    pub fn expand_derivative(&self, dw: &[f64]) -> [f64; MAX_UNKNOWNS] {
        let mut du = self.full(dw);
        for r in 0..self.eliminated_count.min(MAX_JOINTS) {
            if let Some(x) = du.get_mut(self.eliminated[r]) {
                *x -= self.value[r];
                if self.coefficient[r].iter().all(|c| *c == 0.0) {
                    *x = 0.0;
                }
            }
        }
        du
    }
}
