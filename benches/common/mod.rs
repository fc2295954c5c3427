//! Fixed, deterministic inputs shared by the ring benches (not a bench target itself).
//!
//! Every bench works on the robot's ring (R_o = 40 mm, h = 5 mm, EcoFlex 00-30 neo-Hookean with
//! Kelvin-Voigt viscosity, slice width 30 mm, 4 cables at 45°, 135°, ... to a centred fairlead)
//! and on the Newton system of one implicit dynamic-wall step (Newmark β = 1/4, γ = 1/2,
//! Δt = 1 ms): wall with viscosity, chamber pressure, taut cables, lumped inertia. The state is
//! a four-lobe contraction (2 mm radial amplitude) plus a seeded perturbation, so every input is
//! the same from run to run.

// Each bench file uses a different part of this module.
#![allow(dead_code)]

use softjet_mesh::{ring_mesh, RingMeshParams};
use softjet_solver::assembly::ElementKernel;
use softjet_solver::cables::{Cable, CableKernel, CableMode};
use softjet_solver::structure::beam::ViscousVelocity;
use softjet_solver::structure::InertiaKernel;
use softjet_solver::structure::{
    RingModel, SurfaceAreaKernel, WallKernel, WallMaterial, WallSection,
};
use std::f64::consts::FRAC_PI_4;

/// Ring sizes (elements) of every size-dependent bench.
pub const RING_SIZES: [usize; 6] = [32, 64, 128, 256, 512, 1024];

/// Time step of the step system (s).
pub const TIME_STEP: f64 = 1e-3;

/// Deterministic pseudo-random numbers in [−1, 1) (64-bit LCG, fixed seed).
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// The robot's ring with `n_elements` elements.
pub fn robot_ring(n_elements: usize) -> RingModel {
    let mesh = ring_mesh(&RingMeshParams {
        mid_radius: 0.040 - 0.0025,
        attachment_angles_rad: (0..4).map(|k| FRAC_PI_4 * (1 + 2 * k) as f64).collect(),
        n_elements,
    })
    .expect("valid robot mesh");
    RingModel::new(
        mesh,
        WallMaterial::ecoflex_00_30(),
        WallSection::new(0.005, 0.03),
    )
}

/// Cables just taut in the reference configuration, fairlead at the centre.
pub fn robot_cables(ring: &RingModel) -> Vec<Cable> {
    ring.mesh
        .attachment_nodes
        .iter()
        .map(|&node| Cable::taut_at_reference(node, ring.mesh.nodes[node], [0.0, 0.0]))
        .collect()
}

/// Four-lobe contraction (inward at the attachments, 2 mm) plus seeded noise of 1 % of an
/// element length in positions and 0.01 rad in rotations.
pub fn deformed_state(ring: &RingModel, seed: u64) -> Vec<f64> {
    let mut rng = Lcg::new(seed);
    let mut q = ring.reference_state();
    let noise = 0.01 * ring.elements[0].length;
    for (i, &a) in ring.mesh.node_angles_rad.iter().enumerate() {
        let inward = 0.002 * (4.0 * (a - FRAC_PI_4)).cos();
        q[3 * i] += -inward * a.cos() + noise * rng.next();
        q[3 * i + 1] += -inward * a.sin() + noise * rng.next();
        q[3 * i + 2] += 0.01 * rng.next();
    }
    q
}

/// The Newton system of one implicit dynamic-wall step at a fixed deformed state.
pub struct StepSystem {
    pub ring: RingModel,
    pub cables: Vec<Cable>,
    pub masses: Vec<f64>,
    /// Newmark predictor `q*` and the velocity offset `v*`.
    pub predictor: Vec<f64>,
    pub velocity_offset: Vec<f64>,
    /// Unknowns `[q, T]` at which the system is evaluated.
    pub unknowns: Vec<f64>,
}

impl StepSystem {
    pub fn new(n_elements: usize) -> Self {
        let ring = robot_ring(n_elements);
        let cables = robot_cables(&ring);
        let masses = ring
            .lumped_masses()
            .iter()
            .flat_map(|m| [m[0], m[0], m[1]])
            .collect();
        let predictor = deformed_state(&ring, 1);
        let mut rng = Lcg::new(2);
        let velocity_offset = (0..ring.n_dofs()).map(|_| 0.01 * rng.next()).collect();
        let mut unknowns = deformed_state(&ring, 3);
        unknowns.extend((0..cables.len()).map(|i| 0.05 + 0.01 * i as f64));
        Self {
            ring,
            cables,
            masses,
            predictor,
            velocity_offset,
            unknowns,
        }
    }

    pub fn n_unknowns(&self) -> usize {
        self.unknowns.len()
    }

    /// Calls `f` with the kernels of the step system (wall, pressure, cables, inertia).
    pub fn with_kernels<R>(&self, f: impl FnOnce(&[&dyn ElementKernel]) -> R) -> R {
        let (beta, gamma) = (0.25, 0.5);
        let wall = self.wall_kernel(gamma / (beta * TIME_STEP));
        let pressure = SurfaceAreaKernel::chamber_pressure(&self.ring, 200.0);
        let cables = CableKernel {
            cables: &self.cables,
            contraction: 0.002,
            modes: vec![CableMode::Taut; self.cables.len()],
            tension_offset: self.ring.n_dofs(),
        };
        let inertia = InertiaKernel {
            masses: &self.masses,
            predictor: &self.predictor,
            factor: 1.0 / (beta * TIME_STEP * TIME_STEP),
        };
        f(&[&wall, &pressure, &cables, &inertia])
    }

    /// The wall kernel with Kelvin-Voigt viscosity and the integrator's velocity update rate.
    pub fn wall_kernel(&self, rate: f64) -> WallKernel<'_> {
        WallKernel {
            ring: &self.ring,
            viscous: Some(std::borrow::Cow::Owned(ViscousVelocity {
                velocity_offset: self.velocity_offset.clone(),
                state_offset: self.predictor.clone(),
                rate,
            })),
        }
    }
}
