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
//! The attachment is one node or a patch of nodes (a distributing coupling, [`SpatialCable`]):
//! a cable tied to a single node of a shear-deformable shell is a point load, whose local
//! response is singular in the continuum (docs/physics.md §7.8).
//!
//! On a symmetry sector an attachment on a mirror plane carries only its share `s` of the cable
//! (the mirror image carries the rest): the Lagrangian term is `−s T g`, so `T` is the whole
//! cable's tension and the sector's wall feels `s T e`.

use super::{cable_energy, cable_force_into, cable_stiffness_into, CableGeometry, CableMode};
use crate::assembly::{ElementKernel, KernelError};

/// One cable of a 3D wall. Its attachment point is `x = M Σ_a w_a (X_a + u_a)`: one node
/// (`w = 1`, `M = I`), or a patch of nodes whose weights sum to one (a distributing coupling:
/// the cable's force is spread over the patch as `w_a Mᵀ f`, the patch free to deform), `M`
/// the projector onto a mirror plane for a patch cut by one (the sector holds half the patch;
/// the whole patch's mean is the projection of the half's, by the mirror symmetry), else `I`.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialCable {
    /// Nodes and weights of the attachment (weights sum to 1).
    pub attachment: Vec<(usize, f64)>,
    /// Reference position `X_a` of every attachment node (m).
    pub reference_positions: Vec<[f64; 3]>,
    /// The projector `M` (symmetric).
    pub projector: [[f64; 3]; 3],
    /// Fairlead point `O` (m).
    pub fairlead: [f64; 3],
    /// Free length `L₀` at zero contraction (m).
    pub rest_length: f64,
    /// Share `s` of the cable's force on the meshed wall (1, or ½ on a mirror plane).
    pub share: f64,
}

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn apply(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| (0..3).map(|j| m[i][j] * v[j]).sum())
}

impl SpatialCable {
    /// A cable tied to one node at `reference_position`, just taut in the reference
    /// configuration, `L₀ = |X − O|`.
    pub fn taut_at_reference(
        attachment_node: usize,
        reference_position: [f64; 3],
        fairlead: [f64; 3],
        share: f64,
    ) -> Self {
        Self::over_patch(
            vec![(attachment_node, 1.0)],
            vec![reference_position],
            IDENTITY,
            fairlead,
            share,
        )
    }

    /// A cable tied over a patch (`attachment` nodes and weights, normalised here to sum to
    /// one; their reference positions), projected by `projector`, just taut at rest.
    pub fn over_patch(
        mut attachment: Vec<(usize, f64)>,
        reference_positions: Vec<[f64; 3]>,
        projector: [[f64; 3]; 3],
        fairlead: [f64; 3],
        share: f64,
    ) -> Self {
        assert!(
            !attachment.is_empty() && attachment.len() == reference_positions.len(),
            "one reference position per attachment node"
        );
        let total: f64 = attachment.iter().map(|a| a.1).sum();
        assert!(
            total > 0.0,
            "attachment weights must sum to a positive value"
        );
        attachment.iter_mut().for_each(|a| a.1 /= total);
        let mut cable = Self {
            attachment,
            reference_positions,
            projector,
            fairlead,
            rest_length: 0.0,
            share,
        };
        let r = cable.offset(|_| [0.0; 3]);
        cable.rest_length = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        cable
    }

    /// The attachment point's reference position `M Σ w_a X_a` (m).
    pub fn reference_point(&self) -> [f64; 3] {
        let r = self.offset(|_| [0.0; 3]);
        std::array::from_fn(|k| r[k] + self.fairlead[k])
    }

    /// `x − O` with the displacement `u(k)` of the k-th attachment node.
    fn offset(&self, u: impl Fn(usize) -> [f64; 3]) -> [f64; 3] {
        let mut mean = [0.0; 3];
        for (k, (&(_, w), x)) in self
            .attachment
            .iter()
            .zip(&self.reference_positions)
            .enumerate()
        {
            let uk = u(k);
            for d in 0..3 {
                mean[d] += w * (x[d] + uk[d]);
            }
        }
        let p = apply(&self.projector, mean);
        std::array::from_fn(|d| p[d] - self.fairlead[d])
    }
}

/// The cables as an [`ElementKernel`]: element `i` acts on the displacements of its
/// attachment nodes (unknowns `node_stride · a + 0, 1, 2`; padded to the largest patch with
/// weight-zero copies of the first node) and its tension at `tension_offset + i`.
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

    /// Gap `g = L − |x − O|` of cable `i` at the global `state` (m).
    pub fn gap(&self, i: usize, state: &[f64]) -> f64 {
        let cable = &self.cables[i];
        let r = cable.offset(|k| {
            let first = self.node_stride * cable.attachment[k].0;
            [state[first], state[first + 1], state[first + 2]]
        });
        self.free_length(i) - r.iter().map(|v| v * v).sum::<f64>().sqrt()
    }

    /// Nodes of the largest patch.
    fn slots(&self) -> usize {
        self.cables
            .iter()
            .map(|c| c.attachment.len())
            .max()
            .unwrap_or(1)
    }

    fn geometry(&self, i: usize, local: &[f64]) -> CableGeometry<3> {
        let cable = &self.cables[i];
        CableGeometry {
            r: cable.offset(|k| [local[3 * k], local[3 * k + 1], local[3 * k + 2]]),
            free_length: self.free_length(i),
            rest_length: cable.rest_length,
            share: cable.share,
            element: i,
        }
    }
}

impl ElementKernel for SpatialCableKernel<'_> {
    fn n_elements(&self) -> usize {
        self.cables.len()
    }

    fn n_local_dofs(&self) -> usize {
        3 * self.slots() + 1
    }

    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        let cable = &self.cables[element];
        let slots = self.slots();
        for k in 0..slots {
            let node = cable.attachment[if k < cable.attachment.len() { k } else { 0 }].0;
            for d in 0..3 {
                dofs[3 * k + d] = self.node_stride * node + d;
            }
        }
        dofs[3 * slots] = self.tension_offset + element;
    }

    fn energy(&self, element: usize, local_state: &[f64]) -> Result<f64, KernelError> {
        let geometry = self.geometry(element, local_state);
        cable_energy(
            &geometry,
            self.modes[element],
            local_state[3 * self.slots()],
        )
    }

    fn internal_force_into(
        &self,
        element: usize,
        local_state: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let slots = self.slots();
        let cable = &self.cables[element];
        let geometry = self.geometry(element, local_state);
        let mut f = [0.0; 4];
        cable_force_into(
            &geometry,
            self.modes[element],
            local_state[3 * slots],
            &mut f,
        )?;
        // Chain rule through x = M Σ w_k (X_k + u_k): ∂x/∂u_k = w_k M (M symmetric).
        let fm = apply(&cable.projector, [f[0], f[1], f[2]]);
        force.iter_mut().for_each(|v| *v = 0.0);
        for (k, &(_, w)) in cable.attachment.iter().enumerate() {
            for d in 0..3 {
                force[3 * k + d] = w * fm[d];
            }
        }
        force[3 * slots] = f[3];
        Ok(())
    }

    fn stiffness_into(
        &self,
        element: usize,
        local_state: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let slots = self.slots();
        let n = 3 * slots + 1;
        let cable = &self.cables[element];
        let geometry = self.geometry(element, local_state);
        let mut k4 = [0.0; 16];
        cable_stiffness_into(
            &geometry,
            self.modes[element],
            local_state[3 * slots],
            &mut k4,
        )?;
        let m = &cable.projector;
        // M K_xx M, M K_xT, K_Tx M.
        let mut kxx = [[0.0; 3]; 3];
        let mut kxt = [0.0; 3];
        let mut ktx = [0.0; 3];
        for i in 0..3 {
            for j in 0..3 {
                kxx[i][j] = (0..3)
                    .map(|p| {
                        (0..3)
                            .map(|q| m[i][p] * k4[4 * p + q] * m[q][j])
                            .sum::<f64>()
                    })
                    .sum();
            }
            kxt[i] = (0..3).map(|p| m[i][p] * k4[4 * p + 3]).sum();
            ktx[i] = (0..3).map(|q| k4[12 + q] * m[q][i]).sum();
        }
        stiffness.iter_mut().for_each(|v| *v = 0.0);
        for (a, &(_, wa)) in cable.attachment.iter().enumerate() {
            for (b, &(_, wb)) in cable.attachment.iter().enumerate() {
                for i in 0..3 {
                    for j in 0..3 {
                        stiffness[(3 * a + i) * n + 3 * b + j] = wa * wb * kxx[i][j];
                    }
                }
            }
            for i in 0..3 {
                stiffness[(3 * a + i) * n + 3 * slots] = wa * kxt[i];
                stiffness[(3 * slots) * n + 3 * a + i] = wa * ktx[i];
            }
        }
        stiffness[(3 * slots) * n + 3 * slots] = k4[15];
        Ok(())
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
        let positions = [
            [0.0, 0.0375, 0.0],
            [0.02, 0.0, 0.0375],
            [-0.01, -0.03, 0.02],
        ];
        let mut cables: Vec<SpatialCable> = positions
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                SpatialCable::taut_at_reference(2 * i + 1, x, fairlead, [1.0, 0.5, 1.0][i])
            })
            .collect();
        // A patch of three nodes (one shared with a single-node cable) cut by the mirror plane
        // z = 0: projector diag(1, 1, 0), share ½; the other cables padded to its size.
        cables.push(SpatialCable::over_patch(
            vec![(0, 1.0), (2, 2.0), (3, 0.5)],
            vec![[0.005, 0.036, 0.0], [0.0, 0.0375, 0.0], [0.0, 0.036, 0.006]],
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]],
            [0.0, 0.0, 0.0],
            0.5,
        ));
        let n_nodes = 6;
        let offset = stride * n_nodes;
        let mut state = vec![0.0; offset + cables.len()];
        for (i, v) in state.iter_mut().enumerate().take(offset) {
            *v = 0.004 * ((i as f64) * 0.7).sin();
        }
        state[offset..].copy_from_slice(&[0.7, 0.4, 0.2, 0.9]);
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
                CableMode::Taut,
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
    /// prescribed, slack; share 1 and ½; one node and a projected patch), block by block; and the check rejects a tangent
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
        let global = [u[0], u[1], u[2], 0.0, 0.0, t];
        assert!((k3.gap(0, &global) + f3[3]).abs() < 1e-15);
        let half = [SpatialCable {
            share: 0.5,
            ..spatial[0].clone()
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

    /// A patch whose nodes all move alike is the single node: the mean point moves with them, and
    /// the force splits by the weights.
    #[test]
    fn a_rigidly_translated_patch_is_its_mean_point() {
        let fairlead = [0.0, 0.0, 0.0];
        let xs = [
            [0.001, 0.03, 0.0],
            [-0.002, 0.031, 0.001],
            [0.0, 0.029, -0.002],
        ];
        let weights = [0.2, 0.5, 0.3];
        let patch = [SpatialCable::over_patch(
            (0..3).map(|k| (k, weights[k])).collect(),
            xs.to_vec(),
            IDENTITY,
            fairlead,
            1.0,
        )];
        let mean: [f64; 3] =
            std::array::from_fn(|d| (0..3).map(|k| weights[k] * xs[k][d]).sum::<f64>());
        let single = [SpatialCable::taut_at_reference(0, mean, fairlead, 1.0)];
        assert!((patch[0].rest_length - single[0].rest_length).abs() < 1e-15);
        let make = |cables| SpatialCableKernel {
            cables,
            contraction: 0.003,
            modes: vec![CableMode::Taut],
            node_stride: 3,
            tension_offset: 9,
        };
        let (kp, ks) = (make(&patch[..]), make(&single[..]));
        let u = [0.001, -0.002, 0.0005];
        let t = 0.6;
        let mut local = Vec::new();
        for _ in 0..3 {
            local.extend_from_slice(&u);
        }
        local.push(t);
        let mut fp = vec![0.0; 10];
        kp.internal_force_into(0, &local, &mut fp).unwrap();
        let mut fs = [0.0; 4];
        ks.internal_force_into(0, &[u[0], u[1], u[2], t], &mut fs)
            .unwrap();
        for k in 0..3 {
            for d in 0..3 {
                assert!((fp[3 * k + d] - weights[k] * fs[d]).abs() < 1e-15);
            }
        }
        assert!((fp[9] - fs[3]).abs() < 1e-15);
    }
}
