//! Combinators: [`Sum`] of terrains and a [`Transformed`] (rotated and translated) copy.

use crate::analytic::{ParameterError, check_coordinate, check_finite, check_point};
use crate::{Domain, Terrain, TerrainError, TerrainSample};

/// The sum h(x, y) = Σᵢ hᵢ(x, y) of terrains; its gradient is the sum of the gradients.
///
/// The domain is the intersection of the terms' domains (a query outside it is
/// [`TerrainError::OutOfBounds`]). An empty sum is the flat plane z = 0. Queries do not allocate.
/// `Sum<Analytic>` avoids dynamic dispatch; the default `Sum<Box<dyn Terrain>>` takes any terms.
#[derive(Debug, Clone)]
pub struct Sum<T: Terrain = Box<dyn Terrain>> {
    terms: Vec<T>,
    domain: Domain,
}

impl<T: Terrain> Default for Sum<T> {
    fn default() -> Self {
        Sum {
            terms: Vec::new(),
            domain: Domain::Unbounded,
        }
    }
}

impl<T: Terrain> Sum<T> {
    /// The sum of `terms`.
    pub fn new(terms: Vec<T>) -> Self {
        let domain = terms
            .iter()
            .fold(Domain::Unbounded, |d, t| d.intersect(&t.domain()));
        Sum { terms, domain }
    }

    /// Adds a term.
    pub fn push(&mut self, term: T) {
        self.domain = self.domain.intersect(&term.domain());
        self.terms.push(term);
    }

    /// The terms, in order.
    pub fn terms(&self) -> &[T] {
        &self.terms
    }
}

impl<T: Terrain> FromIterator<T> for Sum<T> {
    fn from_iter<I: IntoIterator<Item = T>>(iter: I) -> Self {
        Sum::new(iter.into_iter().collect())
    }
}

impl<T: Terrain> Terrain for Sum<T> {
    #[inline]
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        check_point(x, y)?;
        if !self.domain.contains(x, y) {
            return Err(TerrainError::OutOfBounds {
                x,
                y,
                domain: self.domain,
            });
        }
        let mut acc = TerrainSample::default();
        for term in &self.terms {
            let s = term.sample(x, y)?;
            acc.height += s.height;
            acc.dz_dx += s.dz_dx;
            acc.dz_dy += s.dz_dy;
        }
        Ok(acc)
    }

    fn domain(&self) -> Domain {
        self.domain
    }

    fn feature_length(&self) -> Option<f64> {
        self.terms.iter().fold(None, |acc, t| {
            crate::shorter_feature(acc, t.feature_length())
        })
    }
}

/// A copy of a terrain rotated by `rotation_rad` (counter-clockwise, about the world z axis
/// through the origin) and then translated by (`dx`, `dy`) metres.
///
/// With p the world point, d = (dx, dy) and R(θ) the 2D rotation:
/// h'(p) = h(R(θ)ᵀ (p − d)) and ∇h'(p) = R(θ) ∇h(R(θ)ᵀ (p − d)).
///
/// If the inner terrain is bounded, [`Terrain::domain`] reports the axis-aligned bounding box of
/// its transformed rectangle; a query inside that box but outside the rotated rectangle still
/// fails with [`TerrainError::OutOfBounds`]. Errors report the world (outer) coordinates.
#[derive(Debug, Clone)]
pub struct Transformed<T: Terrain> {
    inner: T,
    dx: f64,
    dy: f64,
    rotation_rad: f64,
    cos: f64,
    sin: f64,
    domain: Domain,
}

impl<T: Terrain> Transformed<T> {
    /// `inner` rotated by `rotation_rad` then translated by (`dx`, `dy`) metres. All finite.
    pub fn new(inner: T, dx: f64, dy: f64, rotation_rad: f64) -> Result<Self, ParameterError> {
        let dx = check_coordinate("dx", dx)?;
        let dy = check_coordinate("dy", dy)?;
        let rotation_rad = check_finite("rotation", rotation_rad)?;
        let (sin, cos) = rotation_rad.sin_cos();
        let domain = match inner.domain() {
            Domain::Unbounded => Domain::Unbounded,
            Domain::Rect {
                x_min,
                x_max,
                y_min,
                y_max,
            } => {
                let corners = [
                    (x_min, y_min),
                    (x_max, y_min),
                    (x_min, y_max),
                    (x_max, y_max),
                ];
                let mut b = [
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                ];
                for (qx, qy) in corners {
                    let px = cos * qx - sin * qy + dx;
                    let py = sin * qx + cos * qy + dy;
                    b = [b[0].min(px), b[1].max(px), b[2].min(py), b[3].max(py)];
                }
                Domain::Rect {
                    x_min: b[0],
                    x_max: b[1],
                    y_min: b[2],
                    y_max: b[3],
                }
            }
        };
        Ok(Transformed {
            inner,
            dx,
            dy,
            rotation_rad,
            cos,
            sin,
            domain,
        })
    }

    /// The untransformed terrain.
    pub fn inner(&self) -> &T {
        &self.inner
    }
    /// Translation (dx, dy), metres.
    pub fn translation(&self) -> (f64, f64) {
        (self.dx, self.dy)
    }
    /// Rotation, radians, counter-clockwise seen from above.
    pub fn rotation_rad(&self) -> f64 {
        self.rotation_rad
    }
}

impl<T: Terrain> Terrain for Transformed<T> {
    #[inline]
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        check_point(x, y)?;
        let (ux, uy) = (x - self.dx, y - self.dy);
        let qx = self.cos * ux + self.sin * uy;
        let qy = -self.sin * ux + self.cos * uy;
        let s = self.inner.sample(qx, qy).map_err(|e| match e {
            TerrainError::OutOfBounds { .. } => TerrainError::OutOfBounds {
                x,
                y,
                domain: self.domain,
            },
            TerrainError::NoData { .. } => TerrainError::NoData { x, y },
            TerrainError::NonFinite { .. } => TerrainError::NonFinite { x, y },
        })?;
        Ok(TerrainSample {
            height: s.height,
            dz_dx: self.cos * s.dz_dx - self.sin * s.dz_dy,
            dz_dy: self.sin * s.dz_dx + self.cos * s.dz_dy,
        })
    }

    fn domain(&self) -> Domain {
        self.domain
    }

    fn feature_length(&self) -> Option<f64> {
        self.inner.feature_length()
    }
}
