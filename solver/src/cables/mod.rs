//! Tension-only cables from a fairlead point to attachment nodes of the ring.
//!
//! Cable `i` runs from the fairlead point `O_i` (m; default the ring centre) to attachment node
//! `a_i` at position `x_i`. Its free length is `L_i = L_i0 − c`, `c` the cable contraction
//! (m, input: the rod kinematics live elsewhere). With distance `d_i = |x_i − O_i|` and gap
//! `g_i = L_i − d_i`, the cable is a unilateral constraint (Signorini complementarity):
//! `g_i ≥ 0, T_i ≥ 0, T_i g_i = 0`, tension `T_i` (N) the Lagrange multiplier. The cable
//! force on the node is `T_i (O_i − x_i)/d_i` (towards the fairlead).
//!
//! With the Lagrangian `ℒ = Π(q) − Σ_taut T_i g_i(q)`, a taut cable contributes to the
//! residual `∂ℒ/∂x_i = T_i e_i` (`e_i = (x_i − O_i)/d_i`) and `∂ℒ/∂T_i = d_i − L_i`, and to the
//! tangent `∂²ℒ/∂x_i² = (T_i/d_i)(I − e_i e_iᵀ)` (the string's geometric stiffness) and
//! `∂²ℒ/∂x_i∂T_i = e_i`. A slack cable contributes only `∂ℒ/∂T_i = −s T_i` (s = 1 m/N),
//! forcing `T_i = 0`, so the sparsity pattern stays the same whether it is taut or slack.
//! The taut/slack set is found by an active-set loop in the analyses: solve with the set,
//! release taut cables with `T_i < 0`, engage slack ones with `g_i < 0`, repeat.
//!
//! A cable may instead carry a prescribed tension `T_p` (a follower load towards the fairlead,
//! potential `T_p d_i`); its tension unknown then obeys `T_i − T_p = 0`.

pub mod active_set;
pub mod rod;
pub mod spatial;

pub use active_set::ActiveSetRule;
pub use spatial::{SpatialCable, SpatialCableKernel};

use crate::assembly::{ElementKernel, KernelError};

/// One cable: attachment node, fairlead point and rest (free) length at zero contraction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cable {
    /// Ring node the cable is tied to.
    pub attachment_node: usize,
    /// Fairlead point O (m).
    pub fairlead: [f64; 2],
    /// Free length L₀ at zero contraction (m).
    pub rest_length: f64,
}

impl Cable {
    /// A cable just taut in the reference configuration: `L₀ = |X − O|`.
    pub fn taut_at_reference(
        attachment_node: usize,
        reference_position: [f64; 2],
        fairlead: [f64; 2],
    ) -> Self {
        let rest_length =
            (reference_position[0] - fairlead[0]).hypot(reference_position[1] - fairlead[1]);
        Self {
            attachment_node,
            fairlead,
            rest_length,
        }
    }
}

/// Tension, gap and taut flag of one cable at a solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableState {
    /// Tension T (N), ≥ 0.
    pub tension: f64,
    /// Gap g = L − |x − O| (m), ≥ 0 (zero when taut).
    pub gap: f64,
    /// Whether the cable is in the taut (active) set.
    pub taut: bool,
}

/// How a cable is driven in a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CableMode {
    /// Unilateral constraint, currently taut (`g = 0`).
    Taut,
    /// Unilateral constraint, currently slack (`T = 0`).
    Slack,
    /// Prescribed tension (N).
    PrescribedTension(f64),
}

/// The cables as an [`ElementKernel`]: element `i` acts on `(x_{a_i}, y_{a_i}, T_i)`, the
/// tension unknown at `tension_offset + i`.
pub struct CableKernel<'a> {
    pub cables: &'a [Cable],
    /// Current contraction c (m).
    pub contraction: f64,
    pub modes: Vec<CableMode>,
    pub tension_offset: usize,
}

impl CableKernel<'_> {
    /// Free length `L₀ − c` of cable `i` (m).
    pub fn free_length(&self, i: usize) -> f64 {
        self.cables[i].rest_length - self.contraction
    }

    /// Gap `g = L − |x − O|` of cable `i` at node position `x` (m).
    pub fn gap(&self, i: usize, x: [f64; 2]) -> f64 {
        let o = self.cables[i].fairlead;
        self.free_length(i) - (x[0] - o[0]).hypot(x[1] - o[1])
    }

    fn geometry(&self, i: usize, r: [f64; 2]) -> CableGeometry<2> {
        CableGeometry {
            r,
            free_length: self.free_length(i),
            rest_length: self.cables[i].rest_length,
            share: 1.0,
            element: i,
        }
    }

    /// `x − O` of cable `i` at node position `x` (the first two local unknowns).
    fn offset(&self, i: usize, local: &[f64]) -> [f64; 2] {
        let o = self.cables[i].fairlead;
        [local[0] - o[0], local[1] - o[1]]
    }
}

/// Compliance used to pin the tension of a slack cable to zero (m/N).
const SLACK_COMPLIANCE: f64 = 1.0;

/// One cable at a state, in `D` dimensions (2 for the ring's section plane, 3 for the shell):
/// what the terms of the module docs need. The local unknowns are `(x_0, .., x_{D−1}, T)`.
pub(crate) struct CableGeometry<const D: usize> {
    /// `x − O`, attachment relative to the fairlead (m).
    pub r: [f64; D],
    /// Free length `L = L₀ − c` (m).
    pub free_length: f64,
    /// Rest length `L₀` (m), the scale of the test for an attachment at the fairlead.
    pub rest_length: f64,
    /// The share `s` of the cable's force that acts on the meshed part of the wall (1; ½ for
    /// an attachment on a mirror plane of a symmetry sector, whose other half acts on the
    /// mirror image): the Lagrangian term is `−s T g`, so that `T` stays the whole cable's
    /// tension.
    pub share: f64,
    /// The kernel element (for the error).
    pub element: usize,
}

impl<const D: usize> CableGeometry<D> {
    /// Unit direction `e = (x − O)/d` and distance `d`.
    fn direction(&self) -> Result<([f64; D], f64), KernelError> {
        // Folded hypot: for D = 2 exactly the ring's `hypot(x, y)` it was written with (the
        // coupled runs are sensitive to its last bit at their step cuts).
        let d = self.r.iter().fold(0.0_f64, |a, &b| a.hypot(b));
        // The direction is undefined at the fairlead; relative to the rest length this is
        // a wall pulled onto the pulley, a physical failure rather than a numerical one.
        if d <= 1e-9 * self.rest_length.abs().max(1e-12) {
            return Err(KernelError::CableAtFairlead {
                element: self.element,
                distance: d,
            });
        }
        Ok((self.r.map(|v| v / d), d))
    }
}

/// The cable's energy (module docs, times the share on the wall terms).
pub(crate) fn cable_energy<const D: usize>(
    geometry: &CableGeometry<D>,
    mode: CableMode,
    t: f64,
) -> Result<f64, KernelError> {
    let s = geometry.share;
    Ok(match mode {
        CableMode::Taut => {
            let (_, d) = geometry.direction()?;
            -s * t * (geometry.free_length - d)
        }
        CableMode::Slack => -0.5 * SLACK_COMPLIANCE * t * t,
        CableMode::PrescribedTension(tp) => {
            let (_, d) = geometry.direction()?;
            s * tp * d + 0.5 * (t - tp) * (t - tp)
        }
    })
}

/// The cable's force on `(x, T)` (length `D + 1`).
pub(crate) fn cable_force_into<const D: usize>(
    geometry: &CableGeometry<D>,
    mode: CableMode,
    t: f64,
    force: &mut [f64],
) -> Result<(), KernelError> {
    let s = geometry.share;
    match mode {
        CableMode::Taut => {
            let (e, d) = geometry.direction()?;
            for k in 0..D {
                force[k] = s * t * e[k];
            }
            force[D] = s * (d - geometry.free_length);
        }
        CableMode::Slack => {
            force[..D].iter_mut().for_each(|f| *f = 0.0);
            force[D] = -SLACK_COMPLIANCE * t;
        }
        CableMode::PrescribedTension(tp) => {
            let (e, _) = geometry.direction()?;
            for k in 0..D {
                force[k] = s * tp * e[k];
            }
            force[D] = t - tp;
        }
    }
    Ok(())
}

/// The cable's tangent on `(x, T)` (row-major `(D + 1)²`): the string's geometric stiffness
/// `s T/d (I − e eᵀ)` and the coupling `s e` of a taut cable.
pub(crate) fn cable_stiffness_into<const D: usize>(
    geometry: &CableGeometry<D>,
    mode: CableMode,
    t: f64,
    stiffness: &mut [f64],
) -> Result<(), KernelError> {
    let n = D + 1;
    stiffness.iter_mut().for_each(|k| *k = 0.0);
    let s = geometry.share;
    let string = |tension: f64, stiffness: &mut [f64]| -> Result<[f64; D], KernelError> {
        let (e, d) = geometry.direction()?;
        for a in 0..D {
            for b in 0..D {
                let identity = if a == b { 1.0 } else { 0.0 };
                stiffness[a * n + b] = s * tension / d * (identity - e[a] * e[b]);
            }
        }
        Ok(e)
    };
    match mode {
        CableMode::Taut => {
            let e = string(t, stiffness)?;
            for k in 0..D {
                stiffness[k * n + D] = s * e[k];
                stiffness[D * n + k] = s * e[k];
            }
        }
        CableMode::Slack => stiffness[D * n + D] = -SLACK_COMPLIANCE,
        CableMode::PrescribedTension(tp) => {
            string(tp, stiffness)?;
            stiffness[D * n + D] = 1.0;
        }
    }
    Ok(())
}

impl ElementKernel for CableKernel<'_> {
    fn n_elements(&self) -> usize {
        self.cables.len()
    }

    fn n_local_dofs(&self) -> usize {
        3
    }

    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        let node = self.cables[element].attachment_node;
        dofs.copy_from_slice(&[3 * node, 3 * node + 1, self.tension_offset + element]);
    }

    fn energy(&self, element: usize, local_state: &[f64]) -> Result<f64, KernelError> {
        let r = self.offset(element, local_state);
        let geometry = self.geometry(element, r);
        cable_energy(&geometry, self.modes[element], local_state[2])
    }

    fn internal_force_into(
        &self,
        element: usize,
        local_state: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let r = self.offset(element, local_state);
        let geometry = self.geometry(element, r);
        cable_force_into(&geometry, self.modes[element], local_state[2], force)
    }

    fn stiffness_into(
        &self,
        element: usize,
        local_state: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let r = self.offset(element, local_state);
        let geometry = self.geometry(element, r);
        cable_stiffness_into(&geometry, self.modes[element], local_state[2], stiffness)
    }
}
