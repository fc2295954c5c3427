//! Tension-only cables in space: the cables of the finite-element shell, from a fairlead point
//! to attachment nodes of a 3D wall whose unknowns start with the node's displacement.
//!
//! The same unilateral constraint as the ring's cables (module docs of [`crate::cables`], one
//! implementation of the terms: [`super::cable_energy`], [`super::cable_force_into`],
//! [`super::cable_stiffness_into`] with `D = 3`): cable `i` from the fairlead `O_i` to the
//! attachment at `x_i = X_i + u_i` (reference position plus displacement, the node's first
//! three unknowns), free length `L_i = L_i0 − c`, gap `g_i = L_i − |x_i − O_i|`,
//! `g_i ≥ 0, T_i ≥ 0, T_i g_i = 0`, the taut/slack set by [`super::ActiveSetRule`].
//!
//! On a symmetry sector an attachment on a mirror plane carries only its share `s` of the cable
//! (the mirror image carries the rest): the Lagrangian term is `−s T g`, so `T` is the whole
//! cable's tension and the sector's wall feels `s T e`.

use super::{cable_energy, cable_force_into, cable_stiffness_into, CableGeometry, CableMode};
use crate::assembly::{ElementKernel, KernelError};

/// One cable of a 3D wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialCable {
    /// Node the cable is tied to.
    pub attachment_node: usize,
    /// Reference position `X` of that node (m).
    pub reference_position: [f64; 3],
    /// Fairlead point `O` (m).
    pub fairlead: [f64; 3],
    /// Free length `L₀` at zero contraction (m).
    pub rest_length: f64,
    /// Share `s` of the cable's force on the meshed wall (1, or ½ on a mirror plane).
    pub share: f64,
}

impl SpatialCable {
    /// A cable just taut in the reference configuration, `L₀ = |X − O|`.
    pub fn taut_at_reference(
        attachment_node: usize,
        reference_position: [f64; 3],
        fairlead: [f64; 3],
        share: f64,
    ) -> Self {
        let rest_length = (0..3)
            .map(|k| (reference_position[k] - fairlead[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        Self {
            attachment_node,
            reference_position,
            fairlead,
            rest_length,
            share,
        }
    }
}

/// The cables as an [`ElementKernel`]: element `i` acts on the displacement of its node
/// (unknowns `node_stride · a_i + 0, 1, 2`) and its tension at `tension_offset + i`.
pub struct SpatialCableKernel<'a> {
    pub cables: &'a [SpatialCable],
    /// Current contraction c (m).
    pub contraction: f64,
    pub modes: Vec<CableMode>,
    /// Unknowns per node of the wall (5 for the shell).
    pub node_stride: usize,
    pub tension_offset: usize,
}

impl SpatialCableKernel<'_> {
    /// Free length `L₀ − c` of cable `i` (m).
    pub fn free_length(&self, i: usize) -> f64 {
        self.cables[i].rest_length - self.contraction
    }

    /// Gap `g = L − |x − O|` of cable `i` at the node's displacement `u` (m).
    pub fn gap(&self, i: usize, u: [f64; 3]) -> f64 {
        let r = self.offset(i, &u);
        self.free_length(i) - r.iter().map(|v| v * v).sum::<f64>().sqrt()
    }

    fn offset(&self, i: usize, local: &[f64]) -> [f64; 3] {
        let c = &self.cables[i];
        std::array::from_fn(|k| c.reference_position[k] + local[k] - c.fairlead[k])
    }

    fn geometry(&self, i: usize, local: &[f64]) -> CableGeometry<3> {
        CableGeometry {
            r: self.offset(i, local),
            free_length: self.free_length(i),
            rest_length: self.cables[i].rest_length,
            share: self.cables[i].share,
            element: i,
        }
    }
}

impl ElementKernel for SpatialCableKernel<'_> {
    fn n_elements(&self) -> usize {
        self.cables.len()
    }

    fn n_local_dofs(&self) -> usize {
        4
    }

    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        let first = self.node_stride * self.cables[element].attachment_node;
        dofs.copy_from_slice(&[
            first,
            first + 1,
            first + 2,
            self.tension_offset + element,
        ]);
    }

    fn energy(&self, element: usize, local_state: &[f64]) -> Result<f64, KernelError> {
        let geometry = self.geometry(element, local_state);
        cable_energy(&geometry, self.modes[element], local_state[3])
    }

    fn internal_force_into(
        &self,
        element: usize,
        local_state: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let geometry = self.geometry(element, local_state);
        cable_force_into(&geometry, self.modes[element], local_state[3], force)
    }

    fn stiffness_into(
        &self,
        element: usize,
        local_state: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let geometry = self.geometry(element, local_state);
        cable_stiffness_into(&geometry, self.modes[element], local_state[3], stiffness)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::testing::{check_kernels, check_kernels_with_scaled_tangent};

    /// Three cables on a 5-unknown-per-node wall (the shell's layout), one of each mode, with
    /// a mirror-plane share, at a displaced state with non-zero tensions.
    fn setup() -> (Vec<SpatialCable>, Vec<f64>, usize) {
        let stride = 5;
        let fairlead = [0.01, 0.002, -0.001];
        let positions = [[0.0, 0.0375, 0.0], [0.02, 0.0, 0.0375], [-0.01, -0.03, 0.02]];
        let cables: Vec<SpatialCable> = positions
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                SpatialCable::taut_at_reference(2 * i + 1, x, fairlead, [1.0, 0.5, 1.0][i])
            })
            .collect();
        let n_nodes = 6;
        let offset = stride * n_nodes;
        let mut state = vec![0.0; offset + cables.len()];
        for (i, v) in state.iter_mut().enumerate().take(offset) {
            *v = 0.004 * ((i as f64) * 0.7).sin();
        }
        state[offset..].copy_from_slice(&[0.7, 0.4, 0.2]);
        (cables, state, offset)
    }

    fn kernel(cables: &[SpatialCable], offset: usize) -> SpatialCableKernel<'_> {
        SpatialCableKernel {
            cables,
            contraction: 0.006,
            modes: vec![
                CableMode::Taut,
                CableMode::PrescribedTension(0.3),
                CableMode::Slack,
            ],
            node_stride: 5,
            tension_offset: offset,
        }
    }

    fn classes(n: usize, offset: usize) -> Vec<usize> {
        (0..n)
            .map(|i| {
                if i >= offset {
                    2
                } else {
                    usize::from(i % 5 >= 3)
                }
            })
            .collect()
    }

    /// Force = ∇energy and tangent = ∂force by central differences on every branch (taut,
    /// prescribed, slack; share 1 and ½), block by block; and the check rejects a tangent
    /// with any block scaled by 1.001 (so a 0.1 % error cannot pass).
    #[test]
    fn force_and_tangent_match_finite_differences_and_a_scaled_block_fails() {
        let (cables, state, offset) = setup();
        let k = kernel(&cables, offset);
        let n = state.len();
        let steps = vec![1e-7; n];
        let classes = classes(n, offset);
        let check = check_kernels(&[&k], &state, &steps, &classes, true);
        assert!(check.force_error < 1e-7, "{check:?}");
        assert!(check.tangent_error < 1e-6, "{check:?}");
        // The blocks that carry values: (u, u) the string, (u, T) and (T, u) the coupling,
        // (T, T) the slack and prescribed rows.
        for (rows, cols) in [(0, 0), (0, 2), (2, 0), (2, 2)] {
            let scaled =
                check_kernels_with_scaled_tangent(&[&k], &state, &steps, &classes, true, |i, j| {
                    if classes[i] == rows && classes[j] == cols {
                        1.001
                    } else {
                        1.0
                    }
                });
            assert!(
                scaled.tangent_error > 1e-6,
                "block ({rows}, {cols}) scaled by 1.001 passed: {scaled:?}"
            );
        }
    }

    /// The terms are the ring's: a cable in the plane z = 0 gives the 2D kernel's force and
    /// tangent in the plane (share 1), and the share scales the wall terms.
    #[test]
    fn a_planar_cable_is_the_ring_cable_and_the_share_scales_the_wall_terms() {
        use crate::cables::{Cable, CableKernel};
        let x = [0.03, 0.02, 0.0];
        let o = [0.001, -0.002, 0.0];
        let spatial = [SpatialCable::taut_at_reference(0, x, o, 1.0)];
        let planar = [Cable::taut_at_reference(0, [x[0], x[1]], [o[0], o[1]])];
        let u = [0.002, -0.001, 0.0];
        let t = 0.8;
        let k3 = SpatialCableKernel {
            cables: &spatial,
            contraction: 0.004,
            modes: vec![CableMode::Taut],
            node_stride: 5,
            tension_offset: 5,
        };
        let k2 = CableKernel {
            cables: &planar,
            contraction: 0.004,
            modes: vec![CableMode::Taut],
            tension_offset: 3,
        };
        let (mut f3, mut f2) = ([0.0; 4], [0.0; 3]);
        k3.internal_force_into(0, &[u[0], u[1], u[2], t], &mut f3)
            .unwrap();
        k2.internal_force_into(0, &[x[0] + u[0], x[1] + u[1], t], &mut f2)
            .unwrap();
        assert_eq!([f3[0], f3[1], f3[3]], f2);
        assert_eq!(f3[2], 0.0);
        assert!((k3.gap(0, u) + f3[3]).abs() < 1e-15);
        let half = [SpatialCable {
            share: 0.5,
            ..spatial[0]
        }];
        let kh = SpatialCableKernel {
            cables: &half,
            ..k3
        };
        let mut fh = [0.0; 4];
        kh.internal_force_into(0, &[u[0], u[1], u[2], t], &mut fh)
            .unwrap();
        for k in 0..4 {
            assert!((fh[k] - 0.5 * f3[k]).abs() < 1e-15);
        }
    }
}
