//! The current nodal triads of a shell and their update by the incremental rotations: the
//! large-rotation state of the nonlinear element.
//!
//! The rotation unknowns `(α_a, β_a)` of node `a` are the components of an *incremental*
//! rotation vector `θ_a = α_a V_1^a + β_a V_2^a` in the node's **current** triad
//! `(V_1^a, V_2^a, V_n^a)` (initially the reference triad of [`ShellStructure::triad`]); the
//! director is `d_a = R(θ_a) V_n^a` (Rodrigues, `director::director`). [`NodalTriads::update`]
//! folds the increment into the triad, `V_i ← R(θ_a) V_i` for `i = 1, 2, n`, and resets
//! `(α_a, β_a)` to zero, which leaves the configuration (positions and directors) unchanged.
//! Done after every Newton iteration, the rotation unknowns stay small, so the
//! parametrisation's limit `|θ| < π` (where `∂d/∂(α, β)` loses rank) bounds one iteration's
//! rotation instead of the total one: a strip can roll up to a full circle and beyond. This is
//! the update of the director vector by the incremental rotation of Ramm (1977), Simo & Fox
//! (1989) and Bathe (*Finite Element Procedures* §6.5.2), with the strains still measured from
//! the reference configuration (total Lagrangian).
//!
//! Constraints stay on the unknowns fixed from the reference triads: a fixed unknown is zero in
//! every increment, so a clamped node keeps its triad, and at a node on a mirror plane (whose
//! free rotation is about the plane's normal, along `V_1` or `V_2`) the update turns the triad
//! about that vector, which stays the one the constraint fixed.

use super::mitc4::NODE_DOFS;
use super::model::ShellStructure;
use nalgebra::{Rotation3, Vector3};

/// The current triad `(V_1, V_2, V_n)` of every node.
#[derive(Debug, Clone, PartialEq)]
pub struct NodalTriads {
    triads: Vec<[Vector3<f64>; 3]>,
}

impl NodalTriads {
    /// The reference triads of `structure` (no rotation yet).
    pub fn reference(structure: &ShellStructure) -> Self {
        Self {
            triads: (0..structure.n_nodes())
                .map(|node| structure.triad(node))
                .collect(),
        }
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.triads.len()
    }

    /// The current triad `(V_1, V_2, V_n)` of `node`.
    pub fn triad(&self, node: usize) -> [Vector3<f64>; 3] {
        self.triads[node]
    }

    /// The current director of `node` at the rotation unknowns of `state` (node-major,
    /// `NODE_DOFS` per node).
    pub fn director(&self, node: usize, state: &[f64]) -> Vector3<f64> {
        let [v1, v2, vn] = self.triads[node];
        let c = NODE_DOFS * node;
        super::director::director(v1, v2, vn, state[c + 3], state[c + 4]).d
    }

    /// Folds the incremental rotations of `state` into the triads and zeroes them in `state`;
    /// the configuration is unchanged. Returns the largest incremental rotation angle folded.
    pub fn update(&mut self, state: &mut [f64]) -> f64 {
        assert_eq!(
            state.len(),
            NODE_DOFS * self.triads.len(),
            "one state per node"
        );
        let mut largest = 0.0_f64;
        for (node, triad) in self.triads.iter_mut().enumerate() {
            let c = NODE_DOFS * node;
            let (alpha, beta) = (state[c + 3], state[c + 4]);
            if alpha == 0.0 && beta == 0.0 {
                continue;
            }
            let theta = alpha * triad[0] + beta * triad[1];
            largest = largest.max(theta.norm());
            let rotation = Rotation3::from_scaled_axis(theta);
            let vn = (rotation * triad[2]).normalize();
            // Re-orthonormalise against the round-off of many updates.
            let v1 = rotation * triad[0];
            let v1 = (v1 - vn * vn.dot(&v1)).normalize();
            let v2 = vn.cross(&v1);
            *triad = [v1, v2, vn];
            state[c + 3] = 0.0;
            state[c + 4] = 0.0;
        }
        largest
    }
}
