//! The cap of an opening (the nozzle's) in the chamber's inner surface: the fan of triangles
//! from the loop's centroid to its edges, which closes the surface so that the pressure's
//! potential `−p V` is the enclosed volume's, with its exact gradient and Hessian.
//!
//! With the loop's inner-surface points `y_k`, its edges `(a → b)` as they run in their
//! elements (outward normals: the cap runs them backwards), and the apex
//! `c = P Σ_k w_k y_k` (the weighted centroid; `P = I`, or the projector on the axis `e_x`
//! through the origin for a symmetry sector, whose loop is an arc with its end nodes on the
//! mirror planes, weighted ½ like their mirror images), the cap adds to the cone volume of the
//! elements (`volume.rs`, origin on the axis) the tetrahedra `(0, c, y_b, y_a)`:
//!
//! ```text
//! V_cap = c · A,   A = ⅙ Σ_e y_b × y_a
//! ∂V/∂y_k = w_k P A + ⅙ Σ_{e: b = k} y_a × c + ⅙ Σ_{e: a = k} c × y_b
//! ∂²V/∂y_k∂y_j = w_k P G_j + w_j G_kᵀ P + ⅙ Σ_e ([c]_× at (a, b), −[c]_× at (b, a)),
//! G_j = ∂A/∂y_j = ⅙ (Σ_{e: a = j} [y_b]_× − Σ_{e: b = j} [y_a]_×)
//! ```
//!
//! (`[v]_× w = v × w`). For a symmetry sector the tetrahedra's faces on the mirror planes
//! have no volume (the origin and `c` lie on the axis), so the sector's total is its share of
//! the whole chamber. A rigid motion of the whole (capped, closed) surface leaves the volume
//! unchanged; that, the closed form of a capped capsule and finite differences are the tests.

use super::mitc4::NODE_DOFS;
use super::model::ShellStructure;
use super::pressure::inner_point;
use super::rotations::NodalTriads;
use crate::assembly::{ElementKernel, KernelError};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Why a cap could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CapError {
    #[error("the opening needs at least two nodes, got {0}")]
    TooFewNodes(usize),
    #[error("nodes {0} and {1} of the opening are not joined by a boundary edge of the mesh")]
    NotAnEdge(usize, usize),
}

/// The cap of one opening (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct OpeningCap {
    nodes: Vec<usize>,
    weights: Vec<f64>,
    /// Edges `(a, b)` in local loop indices, as they run in their elements.
    edges: Vec<[usize; 2]>,
    projector: Matrix3<f64>,
}

fn cross_matrix(v: Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

impl OpeningCap {
    /// The cap of the opening whose edge runs through `loop_nodes` in order, closed (the
    /// whole loop, the last node joined to the first) or an arc of a symmetry sector (ends on
    /// the mirror planes, apex on the x axis), on the mesh `quads`.
    pub fn try_new(
        loop_nodes: &[usize],
        closed: bool,
        quads: &[[usize; 4]],
    ) -> Result<Self, CapError> {
        let m = loop_nodes.len();
        if m < 2 {
            return Err(CapError::TooFewNodes(m));
        }
        let n_edges = if closed { m } else { m - 1 };
        let mut edges = Vec::with_capacity(n_edges);
        for k in 0..n_edges {
            let (i, j) = (k, (k + 1) % m);
            let (p, q) = (loop_nodes[i], loop_nodes[j]);
            let (mut forward, mut backward) = (0, 0);
            for quad in quads {
                for a in 0..4 {
                    let edge = [quad[a], quad[(a + 1) % 4]];
                    forward += usize::from(edge == [p, q]);
                    backward += usize::from(edge == [q, p]);
                }
            }
            match (forward, backward) {
                (1, 0) => edges.push([i, j]),
                (0, 1) => edges.push([j, i]),
                _ => return Err(CapError::NotAnEdge(p, q)),
            }
        }
        let mut weights = vec![1.0; m];
        if !closed {
            weights[0] = 0.5;
            weights[m - 1] = 0.5;
        }
        let total: f64 = weights.iter().sum();
        weights.iter_mut().for_each(|w| *w /= total);
        let projector = if closed {
            Matrix3::identity()
        } else {
            Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        };
        Ok(Self {
            nodes: loop_nodes.to_vec(),
            weights,
            edges,
            projector,
        })
    }

    /// The loop's nodes.
    pub fn nodes(&self) -> &[usize] {
        &self.nodes
    }

    fn apex(&self, y: &[Vector3<f64>]) -> Vector3<f64> {
        self.projector
            * y.iter()
                .zip(&self.weights)
                .fold(Vector3::zeros(), |s, (p, w)| s + *w * p)
    }

    fn area_vector(&self, y: &[Vector3<f64>]) -> Vector3<f64> {
        self.edges
            .iter()
            .fold(Vector3::zeros(), |s, &[a, b]| s + y[b].cross(&y[a]))
            / 6.0
    }

    /// The cap's volume for the loop points `y` (one per loop node, m³).
    pub fn volume(&self, y: &[Vector3<f64>]) -> f64 {
        self.apex(y).dot(&self.area_vector(y))
    }

    /// `∂V/∂y_k`, one per loop node.
    pub fn gradient(&self, y: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        let c = self.apex(y);
        let pa = self.projector * self.area_vector(y);
        let mut g: Vec<Vector3<f64>> = self.weights.iter().map(|w| *w * pa).collect();
        for &[a, b] in &self.edges {
            g[b] += y[a].cross(&c) / 6.0;
            g[a] += c.cross(&y[b]) / 6.0;
        }
        g
    }

    /// `∂²V/∂y²` (3m × 3m, loop-node-major, symmetric).
    pub fn hessian(&self, y: &[Vector3<f64>]) -> DMatrix<f64> {
        let m = self.nodes.len();
        let c = self.apex(y);
        let mut big_g = vec![Matrix3::zeros(); m];
        for &[a, b] in &self.edges {
            big_g[a] += cross_matrix(y[b]) / 6.0;
            big_g[b] -= cross_matrix(y[a]) / 6.0;
        }
        let mut h = DMatrix::zeros(3 * m, 3 * m);
        for k in 0..m {
            for j in 0..m {
                let block = self.weights[k] * self.projector * big_g[j]
                    + self.weights[j] * big_g[k].transpose() * self.projector;
                let mut view = h.fixed_view_mut::<3, 3>(3 * k, 3 * j);
                view += block;
            }
        }
        let cc = cross_matrix(c) / 6.0;
        for &[a, b] in &self.edges {
            let mut view = h.fixed_view_mut::<3, 3>(3 * a, 3 * b);
            view += cc;
            let mut view = h.fixed_view_mut::<3, 3>(3 * b, 3 * a);
            view -= cc;
        }
        h
    }
}

/// The chamber pressure on the cap of an opening, as one element on the loop nodes'
/// unknowns: potential `−p V_cap(y(q))` with `y` the inner-surface points
/// (`pressure::inner_point`), so that with [`super::pressure::PressureKernel`] the pressure is
/// work-conjugate to the whole enclosed volume.
pub struct CapPressureKernel<'a> {
    pub structure: &'a ShellStructure,
    pub triads: &'a NodalTriads,
    pub cap: &'a OpeningCap,
    pub pressure: f64,
}

impl CapPressureKernel<'_> {
    /// Loop points, `J = ∂y/∂q` (3m × 5m, block diagonal) and the second derivatives.
    #[allow(clippy::type_complexity)]
    fn points(
        &self,
        q: &[f64],
    ) -> Result<(Vec<Vector3<f64>>, DMatrix<f64>, Vec<[[Vector3<f64>; 2]; 2]>), KernelError> {
        if !q.iter().all(|v| v.is_finite()) {
            return Err(KernelError::NonFinite { element: 0 });
        }
        let m = self.cap.nodes.len();
        let mut y = Vec::with_capacity(m);
        let mut jac = DMatrix::zeros(3 * m, NODE_DOFS * m);
        let mut second = Vec::with_capacity(m);
        for (k, &node) in self.cap.nodes.iter().enumerate() {
            let c = NODE_DOFS * k;
            let p = inner_point(self.structure, self.triads, node, &q[c..c + NODE_DOFS]);
            jac.view_mut((3 * k, c), (3, NODE_DOFS))
                .copy_from(&p.jacobian);
            y.push(p.y);
            second.push(p.second);
        }
        Ok((y, jac, second))
    }

    fn gradient_vector(g: &[Vector3<f64>]) -> DVector<f64> {
        DVector::from_iterator(3 * g.len(), g.iter().flat_map(|v| [v[0], v[1], v[2]]))
    }
}

impl ElementKernel for CapPressureKernel<'_> {
    fn n_elements(&self) -> usize {
        1
    }

    fn n_local_dofs(&self) -> usize {
        NODE_DOFS * self.cap.nodes.len()
    }

    fn local_dofs_into(&self, _element: usize, dofs: &mut [usize]) {
        for (l, dof) in dofs.iter_mut().enumerate() {
            *dof = NODE_DOFS * self.cap.nodes[l / NODE_DOFS] + l % NODE_DOFS;
        }
    }

    fn energy(&self, _element: usize, q: &[f64]) -> Result<f64, KernelError> {
        let (y, _, _) = self.points(q)?;
        Ok(-self.pressure * self.cap.volume(&y))
    }

    fn internal_force_into(
        &self,
        _element: usize,
        q: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let (y, jac, _) = self.points(q)?;
        let g = Self::gradient_vector(&self.cap.gradient(&y));
        let f = jac.transpose() * g * (-self.pressure);
        force.copy_from_slice(f.as_slice());
        Ok(())
    }

    fn stiffness_into(
        &self,
        _element: usize,
        q: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let (y, jac, second) = self.points(q)?;
        let grad = self.cap.gradient(&y);
        let mut k = jac.transpose() * self.cap.hessian(&y) * &jac;
        for (a, g) in grad.iter().enumerate() {
            let c = NODE_DOFS * a + 3;
            for p in 0..2 {
                for r in 0..2 {
                    k[(c + p, c + r)] += g.dot(&second[a][p][r]);
                }
            }
        }
        k *= -self.pressure;
        let n = k.nrows();
        for a in 0..n {
            for b in 0..n {
                stiffness[a * n + b] = k[(a, b)];
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
