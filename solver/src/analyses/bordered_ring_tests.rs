//! The bordered band LU on the Newton matrix of a real ring with cables and the coupled
//! model's chamber coupling kernel, against
//! faer's sparse LU (the matrix-only tests are in `crate::linalg::bordered`).

use super::wall_tests::robot_ring;
use crate::assembly::{ElementKernel, KernelError, SparseAssembler};
use crate::cables::{Cable, CableKernel, CableMode};
use crate::common::Lcg;
use crate::coupled::ChamberCouplingKernel;
use crate::linalg::bordered::tests::norm;
use crate::linalg::ring_border;
use crate::structure::beam::ViscousVelocity;
use crate::structure::inertia::InertiaKernel;
use crate::structure::{WallKernel, WallMaterial};

/// The rest of the chamber rows on `[V, p]`: `+V` in the volume row, `rate (V − V₀)` as the
/// mass balance (the pressure row has no diagonal, as a multiplier's).
struct ChamberRows {
    volume: usize,
    pressure: usize,
    reference_volume: f64,
    rate: f64,
}

impl ElementKernel for ChamberRows {
    fn n_elements(&self) -> usize {
        1
    }
    fn n_local_dofs(&self) -> usize {
        2
    }
    fn local_dofs_into(&self, _element: usize, dofs: &mut [usize]) {
        dofs.copy_from_slice(&[self.volume, self.pressure]);
    }
    fn energy(&self, _element: usize, _local: &[f64]) -> Result<f64, KernelError> {
        Ok(0.0)
    }
    fn internal_force_into(
        &self,
        _element: usize,
        local: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        force[0] = local[0];
        force[1] = self.rate * (local[0] - self.reference_volume);
        Ok(())
    }
    fn stiffness_into(
        &self,
        _element: usize,
        _local: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        stiffness.copy_from_slice(&[1.0, 0.0, self.rate, 0.0]);
        Ok(())
    }
}

#[test]
fn bordered_assembler_matches_sparse_lu_on_a_ring_with_cables_and_chamber() {
    let n_elements = 24;
    let ring = robot_ring(n_elements, WallMaterial::ecoflex_00_30());
    let n_ring = ring.n_dofs();
    let cables: Vec<Cable> = ring
        .mesh
        .attachment_nodes
        .iter()
        .map(|&node| Cable::taut_at_reference(node, ring.mesh.nodes[node], [0.0, 0.0]))
        .collect();
    let (volume, pressure) = (n_ring + cables.len(), n_ring + cables.len() + 1);
    let n_dofs = pressure + 1;
    let masses: Vec<f64> = ring
        .lumped_masses()
        .iter()
        .flat_map(|m| [m[0], m[0], m[1]])
        .collect();
    let h = 1e-3;
    let mut rng = Lcg::new(17);
    let predictor = ring.reference_state();
    let wall = WallKernel {
        ring: &ring,
        viscous: Some(std::borrow::Cow::Owned(ViscousVelocity {
            velocity_offset: (0..n_ring).map(|_| 0.01 * rng.next()).collect(),
            state_offset: predictor.clone(),
            rate: 1.5 / h,
        })),
    };
    let inertia = InertiaKernel {
        masses: &masses,
        predictor: &predictor,
        factor: 2.25 / (h * h),
    };
    let cable_kernel = CableKernel {
        cables: &cables,
        contraction: 0.002,
        modes: vec![CableMode::Taut; cables.len()],
        tension_offset: n_ring,
    };
    let coupling = ChamberCouplingKernel {
        node_trig: None,
        ring: &ring,
        volume_dof: volume,
        pressure_dof: pressure,
    };
    let reference_volume = ring.section.width * crate::structure::inner_area(&ring, &predictor);
    let rows = ChamberRows {
        volume,
        pressure,
        reference_volume,
        rate: 1.5 / h,
    };
    let kernels: [&dyn ElementKernel; 5] = [&wall, &inertia, &cable_kernel, &coupling, &rows];
    let mut faer_lu = SparseAssembler::new(n_dofs, &kernels);
    let mut bordered = SparseAssembler::new(n_dofs, &kernels);
    bordered
        .use_bordered_band(&ring_border(ring.n_nodes(), n_dofs))
        .unwrap();

    let noise = 0.01 * ring.elements[0].length;
    for state_seed in [18, 19] {
        let mut rng = Lcg::new(state_seed);
        let mut state = predictor.clone();
        state.iter_mut().enumerate().for_each(|(k, q)| {
            *q += if k % 3 == 2 { 0.01 } else { noise } * rng.next();
        });
        state.extend((0..cables.len()).map(|i| 0.05 + 0.01 * i as f64));
        state.extend([reference_volume, 200.0]);
        let mut residual = vec![0.0; n_dofs];
        faer_lu.assemble(&kernels, &state, &mut residual).unwrap();
        bordered.assemble(&kernels, &state, &mut residual).unwrap();
        let mut expected = residual.clone();
        faer_lu.solve_in_place(&mut expected).unwrap();
        let mut x = residual.clone();
        bordered.factorise().unwrap();
        bordered.solve_factored_in_place(&mut x).unwrap();
        let difference: Vec<f64> = x.iter().zip(&expected).map(|(a, b)| a - b).collect();
        let error = norm(&difference) / norm(&expected);
        println!("state {state_seed}: relative difference to the sparse LU {error:.1e}");
        assert!(error < 1e-10, "relative difference {error:e}");
        // Every unknown is solved for, the border ones included.
        assert!(x[pressure] != 0.0 && x[n_ring] != 0.0);
    }
}
