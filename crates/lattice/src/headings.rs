//! Heading sets and the lattice symmetries that map one start heading's primitives onto another's.

use std::f64::consts::{FRAC_PI_2, TAU};

use crate::LatticeError;

/// Two angles closer than this (rad) are the same heading.
const ANGLE_EPS: f64 = 1e-9;

/// An angle in [0, 2π) (the range Nav2's loader bins with `yaw / (2π/72)`).
pub fn normalize_0_2pi(angle: f64) -> f64 {
    let a = angle.rem_euclid(TAU);
    // rem_euclid of a tiny negative angle rounds to 2π itself.
    if a >= TAU { 0.0 } else { a }
}

/// Wrapped difference a − b in (−π, π].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    roughtraj::forward::wrap_angle(a - b)
}

/// The discrete headings of a lattice, ascending in [0, 2π), symmetric under a half turn.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingSet {
    angles: Vec<f64>,
    uniform: bool,
}

impl HeadingSet {
    /// N uniform headings k·2π/N (N even, ≥ 4).
    pub fn uniform(count: usize) -> Result<Self, LatticeError> {
        if count < 4 || !count.is_multiple_of(2) {
            return Err(LatticeError::invalid(
                "headings.count",
                format!(
                    "{count} headings: need an even number ≥ 4 (the set must be symmetric under π)"
                ),
            ));
        }
        let angles = (0..count).map(|k| k as f64 * TAU / count as f64).collect();
        Ok(Self {
            angles,
            uniform: true,
        })
    }

    /// Nav2's non-uniform set: the directions atan2(j, i) of the cells on the perimeter of the
    /// square of half-size n = N/8 cells (N = 16: 0, 26.57°, 45°, 63.43°, 90°, …).
    pub fn square_perimeter(count: usize) -> Result<Self, LatticeError> {
        if count < 8 || !count.is_multiple_of(8) {
            return Err(LatticeError::invalid(
                "headings.count",
                format!(
                    "{count} headings: the square-perimeter set needs a multiple of 8 (16 = Nav2's)"
                ),
            ));
        }
        let n = (count / 8) as i64;
        let mut angles: Vec<f64> = Vec::with_capacity(count);
        for i in -n..=n {
            for j in -n..=n {
                if i.abs() == n || j.abs() == n {
                    angles.push(normalize_0_2pi((j as f64).atan2(i as f64)));
                }
            }
        }
        angles.sort_by(f64::total_cmp);
        let uniform = count == 8;
        Ok(Self { angles, uniform })
    }

    /// Number of headings.
    pub fn len(&self) -> usize {
        self.angles.len()
    }

    /// Always false for a validated set.
    pub fn is_empty(&self) -> bool {
        self.angles.is_empty()
    }

    /// The angles, rad, ascending in [0, 2π).
    pub fn angles(&self) -> &[f64] {
        &self.angles
    }

    /// Angle of heading `index`, rad.
    pub fn angle(&self, index: usize) -> f64 {
        self.angles[index % self.angles.len()]
    }

    /// Whether the headings are uniformly spaced.
    pub fn is_uniform(&self) -> bool {
        self.uniform
    }

    /// The index of the heading equal to `angle` (within 1e-9 rad), if any.
    pub fn index_of(&self, angle: f64) -> Option<usize> {
        self.angles
            .iter()
            .position(|a| angle_diff(*a, angle).abs() < ANGLE_EPS)
    }

    /// The index of the heading nearest to `angle` (ties to the lower index).
    pub fn nearest(&self, angle: f64) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, a) in self.angles.iter().enumerate() {
            let d = angle_diff(*a, angle).abs();
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// The smallest gap between neighbouring headings, rad.
    pub fn min_gap(&self) -> f64 {
        let n = self.angles.len();
        (0..n)
            .map(|i| angle_diff(self.angles[(i + 1) % n], self.angles[i]).abs())
            .fold(f64::INFINITY, f64::min)
    }
}

/// An isometry of the square grid (an element of the dihedral group D4): (dx, dy) ↦ M·(dx, dy)
/// with an integer matrix M, and headings θ ↦ det(M)·θ + quarter_turns·π/2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct GridSymmetry {
    /// Quarter turns after the optional reflection (0..4).
    pub quarter_turns: u8,
    /// Whether the reflection y ↦ −y comes first.
    pub reflect: bool,
}

impl GridSymmetry {
    /// The identity.
    pub const IDENTITY: Self = Self {
        quarter_turns: 0,
        reflect: false,
    };

    /// The eight elements: the four rotations, then the four reflections.
    pub fn all() -> [Self; 8] {
        let mut out = [Self::IDENTITY; 8];
        for (k, g) in out.iter_mut().enumerate() {
            *g = Self {
                quarter_turns: (k % 4) as u8,
                reflect: k >= 4,
            };
        }
        out
    }

    /// Maps a cell offset.
    pub fn cell(self, dx: i64, dy: i64) -> (i64, i64) {
        let (mut x, mut y) = (dx, if self.reflect { -dy } else { dy });
        for _ in 0..self.quarter_turns {
            (x, y) = (-y, x);
        }
        (x, y)
    }

    /// Maps a metric point (the same linear map as [`GridSymmetry::cell`]).
    pub fn point(self, px: f64, py: f64) -> (f64, f64) {
        let (mut x, mut y) = (px, if self.reflect { -py } else { py });
        for _ in 0..self.quarter_turns {
            (x, y) = (-y, x);
        }
        (x, y)
    }

    /// Maps a heading, rad (unwrapped: continuous along a path).
    pub fn heading(self, theta: f64) -> f64 {
        let t = if self.reflect { -theta } else { theta };
        t + f64::from(self.quarter_turns) * FRAC_PI_2
    }

    /// Whether it reverses orientation (yaw rates change sign).
    pub fn is_reflection(self) -> bool {
        self.reflect
    }

    /// A short name: `identity`, `rot90`, `rot180`, `rot270`, `mirror`, `mirror+rot90`, ….
    pub fn name(self) -> &'static str {
        match (self.reflect, self.quarter_turns) {
            (false, 0) => "identity",
            (false, 1) => "rot90",
            (false, 2) => "rot180",
            (false, _) => "rot270",
            (true, 0) => "mirror",
            (true, 1) => "mirror+rot90",
            (true, 2) => "mirror+rot180",
            (true, _) => "mirror+rot270",
        }
    }

    /// The permutation of heading indices, if the set is invariant under this symmetry.
    pub fn heading_map(self, set: &HeadingSet) -> Option<Vec<usize>> {
        set.angles()
            .iter()
            .map(|a| set.index_of(self.heading(*a)))
            .collect()
    }
}

/// How one start heading's primitives are obtained: from a representative heading's by a
/// symmetry (the identity for a representative itself).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Assignment {
    /// The representative start heading whose primitives are solved.
    pub representative: usize,
    /// The symmetry mapping them onto this heading.
    pub symmetry: GridSymmetry,
    /// The symmetry's heading permutation.
    pub heading_map: Vec<usize>,
}

/// Assigns every heading to a representative: `preferred` representatives first (in order),
/// then any heading not yet reached becomes one. Reflections are used only when `reflections`
/// (they negate yaw rates, so they are symmetries only when the start and end yaw rates are 0).
/// Returns one assignment per heading, or the first heading no representative reaches when
/// `preferred` is given and `allow_new` is false.
pub fn assign(
    set: &HeadingSet,
    preferred: &[usize],
    allow_new: bool,
    reflections: bool,
) -> Result<Vec<Assignment>, usize> {
    let maps: Vec<(GridSymmetry, Vec<usize>)> = GridSymmetry::all()
        .into_iter()
        .filter(|g| reflections || !g.is_reflection())
        .filter_map(|g| g.heading_map(set).map(|m| (g, m)))
        .collect();
    let n = set.len();
    let mut out: Vec<Option<Assignment>> = vec![None; n];
    let mut reps: Vec<usize> = preferred.to_vec();
    if allow_new {
        reps.extend(0..n);
    }
    for r in reps {
        if out[r].is_some() && !preferred.contains(&r) {
            continue;
        }
        // A preferred heading is always its own representative.
        for (g, m) in &maps {
            let h = m[r];
            let own = h == r && *g == GridSymmetry::IDENTITY;
            if out[h].is_none() || (own && preferred.contains(&r)) {
                out[h] = Some(Assignment {
                    representative: r,
                    symmetry: *g,
                    heading_map: m.clone(),
                });
            }
        }
    }
    out.into_iter()
        .enumerate()
        .map(|(h, a)| a.ok_or(h))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nav2_sixteen_headings_are_the_square_perimeter_directions() {
        let set = HeadingSet::square_perimeter(16).unwrap();
        let deg: Vec<f64> = set.angles().iter().map(|a| a.to_degrees()).collect();
        assert!((deg[1] - 26.565051177).abs() < 1e-6);
        assert!((deg[2] - 45.0).abs() < 1e-9);
        assert!((deg[4] - 90.0).abs() < 1e-9);
        assert!(!set.is_uniform());
        // symmetric under a half turn: heading i + 8 is heading i + π
        for i in 0..8 {
            assert!(
                angle_diff(set.angle(i + 8), set.angle(i) + std::f64::consts::PI).abs() < 1e-12
            );
        }
    }

    #[test]
    fn every_symmetry_maps_cells_like_headings() {
        for g in GridSymmetry::all() {
            for (dx, dy) in [(3, 1), (-2, 5), (0, 1)] {
                let (x, y) = g.cell(dx, dy);
                let before = (dy as f64).atan2(dx as f64);
                let after = (y as f64).atan2(x as f64);
                assert!(angle_diff(g.heading(before), after).abs() < 1e-12, "{g:?}");
            }
        }
    }

    #[test]
    fn sixteen_uniform_headings_reduce_to_three_representatives() {
        let set = HeadingSet::uniform(16).unwrap();
        let a = assign(&set, &[], true, true).unwrap();
        let mut reps: Vec<usize> = a.iter().map(|x| x.representative).collect();
        reps.sort_unstable();
        reps.dedup();
        assert_eq!(reps, vec![0, 1, 2]);
        let rotations_only = assign(&set, &[], true, false).unwrap();
        let mut reps: Vec<usize> = rotations_only.iter().map(|x| x.representative).collect();
        reps.sort_unstable();
        reps.dedup();
        assert_eq!(reps, vec![0, 1, 2, 3]);
    }
}
