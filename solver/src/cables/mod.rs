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

pub use active_set::ActiveSetRule;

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

    fn direction(&self, i: usize, local: &[f64]) -> Result<([f64; 2], f64), KernelError> {
        let o = self.cables[i].fairlead;
        let r = [local[0] - o[0], local[1] - o[1]];
        let d = r[0].hypot(r[1]);
        // The direction is undefined at the fairlead; relative to the rest length this is
        // a wall pulled onto the pulley, a physical failure rather than a numerical one.
        if d <= 1e-9 * self.cables[i].rest_length.abs().max(1e-12) {
            return Err(KernelError::CableAtFairlead {
                element: i,
                distance: d,
            });
        }
        Ok(([r[0] / d, r[1] / d], d))
    }
}

/// Compliance used to pin the tension of a slack cable to zero (m/N).
const SLACK_COMPLIANCE: f64 = 1.0;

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
        let t = local_state[2];
        Ok(match self.modes[element] {
            CableMode::Taut => {
                let (_, d) = self.direction(element, local_state)?;
                -t * (self.free_length(element) - d)
            }
            CableMode::Slack => -0.5 * SLACK_COMPLIANCE * t * t,
            CableMode::PrescribedTension(tp) => {
                let (_, d) = self.direction(element, local_state)?;
                tp * d + 0.5 * (t - tp) * (t - tp)
            }
        })
    }

    fn internal_force_into(
        &self,
        element: usize,
        local_state: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let t = local_state[2];
        match self.modes[element] {
            CableMode::Taut => {
                let (e, d) = self.direction(element, local_state)?;
                force.copy_from_slice(&[t * e[0], t * e[1], d - self.free_length(element)]);
            }
            CableMode::Slack => force.copy_from_slice(&[0.0, 0.0, -SLACK_COMPLIANCE * t]),
            CableMode::PrescribedTension(tp) => {
                let (e, _) = self.direction(element, local_state)?;
                force.copy_from_slice(&[tp * e[0], tp * e[1], t - tp]);
            }
        }
        Ok(())
    }

    fn stiffness_into(
        &self,
        element: usize,
        local_state: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        stiffness.iter_mut().for_each(|k| *k = 0.0);
        let t = local_state[2];
        let string = |tension: f64, stiffness: &mut [f64]| -> Result<[f64; 2], KernelError> {
            let (e, d) = self.direction(element, local_state)?;
            for a in 0..2 {
                for b in 0..2 {
                    let identity = if a == b { 1.0 } else { 0.0 };
                    stiffness[a * 3 + b] = tension / d * (identity - e[a] * e[b]);
                }
            }
            Ok(e)
        };
        match self.modes[element] {
            CableMode::Taut => {
                let e = string(t, stiffness)?;
                stiffness[2] = e[0];
                stiffness[5] = e[1];
                stiffness[6] = e[0];
                stiffness[7] = e[1];
            }
            CableMode::Slack => stiffness[8] = -SLACK_COMPLIANCE,
            CableMode::PrescribedTension(tp) => {
                string(tp, stiffness)?;
                stiffness[8] = 1.0;
            }
        }
        Ok(())
    }
}
