//! Coupling kernels of the monolithic system: the chamber volume constraint with its pressure
//! load on the wall, and the fluid + body block. Both are [`ElementKernel`]s on the combined
//! unknowns, so the structure's [`crate::structure::SparseAssembler`] assembles them with the
//! ring and cable kernels.
//!
//! Fluid rows are multiplied by fixed weights (`ROW_WEIGHTS`, the reciprocal of a typical
//! residual magnitude in units of the wall's newtons) so that partial pivoting compares
//! equations of like size; the weights change neither the solution nor the Newton iterates.

// The kernels index local unknowns by the formula names of `fluid_index` (`fluid::equations`).
#![allow(clippy::needless_range_loop)]

use super::fluid_index as fi;
use super::params::CoupledParams;
use super::rod_index as ri;
use super::DofMap;
use crate::assembly::{ElementKernel, KernelError};
use crate::body::{Body, BodyInputs};
use crate::cables::CableMode;
use crate::fluid::equations::{FluidBodyEquations, Linearisation, VolumeRow};
use crate::fluid::nozzle::Nozzle;
use crate::fluid::valve::Valve;
use crate::fluid::vortex::{PulseState, Vortex};
use crate::structure::{RingModel, SurfaceAreaKernel};

/// Row weight of each fluid equation (1 / typical residual, with 1 N as the wall's scale).
pub(crate) const ROW_WEIGHTS: [f64; fi::COUNT] = [
    1e4,  // V_c − wA (m³): 1e-4 m³
    1e4,  // mass balance (m³/s): 1e-4 m³/s
    1e-2, // nozzle (Pa): 100 Pa
    1e4,  // valve flow (m³/s)
    1.0,  // valve lag (−)
    1e-2, // over-pressure (Pa)
    1.0,  // stroke (m/s)
    1.0,  // body position (m/s)
    1.0,  // body momentum (N)
    1e4,  // W_n (m³/s)
    1e4,  // W_v (m³/s)
];

/// Volume constraint and chamber pressure per ring element e, on `[q_e (6), V_c, p_c]`:
/// wall rows `−p_c w ∂A_e/∂q_e`, V_c row `−w A_e` (the fluid kernel adds `+V_c`).
pub(crate) struct ChamberCouplingKernel<'a> {
    pub ring: &'a RingModel,
    /// The nodes' `(sin ψ, cos ψ)` at the state of the evaluation, when known
    /// (`SurfaceAreaKernel::node_trig`).
    pub node_trig: Option<&'a [(f64, f64)]>,
    pub volume_dof: usize,
    pub pressure_dof: usize,
}

impl ChamberCouplingKernel<'_> {
    fn area(&self) -> SurfaceAreaKernel<'_> {
        SurfaceAreaKernel {
            node_trig: self.node_trig,
            ..SurfaceAreaKernel::inner_area(self.ring)
        }
    }
}

impl ElementKernel for ChamberCouplingKernel<'_> {
    fn n_elements(&self) -> usize {
        self.ring.n_elements()
    }
    fn n_local_dofs(&self) -> usize {
        8
    }
    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        self.area().local_dofs_into(element, &mut dofs[..6]);
        dofs[6] = self.volume_dof;
        dofs[7] = self.pressure_dof;
    }
    /// The pressure's potential `−p_c w A_e` (so that the wall force is its gradient).
    fn energy(&self, element: usize, local: &[f64]) -> Result<f64, KernelError> {
        let a = self.area().energy(element, &local[..6])?;
        Ok(-local[7] * self.ring.section.width * a)
    }
    fn internal_force_into(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        // The residual alone: no area Hessian (Newton's residual-only passes are most of the
        // coupled step's assemblies).
        self.evaluate(element, local, force, None);
        Ok(())
    }
    fn stiffness_into(
        &self,
        element: usize,
        local: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let mut force = [0.0; 8];
        self.force_and_stiffness_into(element, local, &mut force, stiffness)
    }
    fn force_and_stiffness_into(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        self.evaluate(element, local, force, Some(stiffness));
        Ok(())
    }
}

impl ChamberCouplingKernel<'_> {
    /// Force and, with `stiffness`, tangent of `element` from one evaluation of the element's
    /// surface points (`SurfaceAreaKernel::area_gradient_hessian`).
    fn evaluate(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
        stiffness: Option<&mut [f64]>,
    ) {
        let q = &local[..6];
        let w = self.ring.section.width;
        let p = local[7];
        let wv = ROW_WEIGHTS[fi::VOLUME];
        let mut h = [0.0; 36];
        let (area, g) = self.area().area_gradient_hessian(
            element,
            q,
            stiffness.is_some().then_some(&mut h[..]),
        );
        for a in 0..6 {
            force[a] = -p * w * g[a];
        }
        force[6] = -wv * w * area;
        force[7] = 0.0;
        let Some(stiffness) = stiffness else {
            return;
        };
        stiffness.iter_mut().for_each(|k| *k = 0.0);
        for a in 0..6 {
            for b in 0..6 {
                stiffness[a * 8 + b] = -p * w * h[a * 6 + b];
            }
            stiffness[a * 8 + 7] = -w * g[a];
            stiffness[6 * 8 + a] = -wv * w * g[a];
        }
    }
}

/// BDF rate of a differential unknown: ż = c (z − z_n) + β.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Rate {
    /// z_n, the value at the start of the step.
    pub start: f64,
    /// β = −(a2/h)(z_n − z_{n−1}).
    pub history: f64,
}

/// The fluid and body equations ([`crate::fluid::equations`]) as one element on the fluid range,
/// with the BDF rates ẏ = c (y − y_n) + β folded into the Jacobian.
pub(crate) struct FluidBodyKernel<'a> {
    pub dofs: &'a DofMap,
    pub nozzle: &'a Nozzle,
    pub valve: &'a Valve,
    pub vortex: &'a Vortex,
    pub body: &'a Body,
    pub pulse: PulseState,
    /// c = a0/h (1/s).
    pub rate_factor: f64,
    pub rates: [Rate; fi::COUNT],
    /// V_body − V_c: what the body's chamber volume adds to the slice's (m³).
    pub body_volume_offset: f64,
}

impl FluidBodyKernel<'_> {
    fn rate(&self, local: &[f64], k: usize) -> f64 {
        self.rate_factor * (local[k] - self.rates[k].start) + self.rates[k].history
    }

    /// ẏ of every fluid unknown at local state `local`.
    fn rates_at(&self, local: &[f64]) -> [f64; fi::COUNT] {
        std::array::from_fn(|k| self.rate(local, k))
    }

    /// The shared equation set with the coupled model's options: ambient nozzle exit pressure,
    /// the body's volume offset.
    fn equations(&self) -> FluidBodyEquations<'_> {
        FluidBodyEquations {
            nozzle: self.nozzle,
            valve: self.valve,
            vortex: self.vortex,
            body: self.body,
            overpressure_loads_nozzle: false,
            body_volume_offset: self.body_volume_offset,
        }
    }

    /// The body's inputs at local state `local`.
    pub fn body_inputs(&self, local: &[f64]) -> BodyInputs {
        self.equations().body_inputs(local, &self.rates_at(local))
    }
}

impl ElementKernel for FluidBodyKernel<'_> {
    fn n_elements(&self) -> usize {
        1
    }
    fn n_local_dofs(&self) -> usize {
        fi::COUNT
    }
    fn local_dofs_into(&self, _element: usize, dofs: &mut [usize]) {
        for (k, d) in dofs.iter_mut().enumerate() {
            *d = self.dofs.fluid.start + k;
        }
    }
    fn energy(&self, _element: usize, _local: &[f64]) -> Result<f64, KernelError> {
        Ok(0.0)
    }
    fn internal_force_into(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let mut stiffness = [0.0; fi::COUNT * fi::COUNT];
        self.force_and_stiffness_into(element, local, force, &mut stiffness)
    }
    fn stiffness_into(
        &self,
        element: usize,
        local: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let mut force = [0.0; fi::COUNT];
        self.force_and_stiffness_into(element, local, &mut force, stiffness)
    }
    /// Weighted rows of the fluid-body set with J = ∂F/∂y + c ∂F/∂ẏ; the V_c row carries V_c
    /// (the coupling kernel adds −w A(q)).
    fn force_and_stiffness_into(
        &self,
        _element: usize,
        y: &[f64],
        r: &mut [f64],
        jac: &mut [f64],
    ) -> Result<(), KernelError> {
        const N: usize = fi::COUNT;
        let mut lin = Linearisation::default();
        self.equations().linearise_into(
            y,
            &self.rates_at(y),
            &self.pulse,
            VolumeRow::Wall,
            &mut lin,
        );
        r.copy_from_slice(&lin.residual);
        lin.combined_into(self.rate_factor, jac);
        for row in 0..N {
            r[row] *= ROW_WEIGHTS[row];
            for col in 0..N {
                jac[row * N + col] *= ROW_WEIGHTS[row];
            }
        }
        if r.iter().chain(jac.iter()).any(|v| !v.is_finite()) {
            return Err(KernelError::NonFinite { element: 0 });
        }
        Ok(())
    }
}

/// With the motor model, the cable rows' contraction term: cable i on `[T_i, α]` adds
/// `+c(α)` to the taut row `d_i − L_i0` (the `CableKernel` runs with zero contraction).
pub(super) struct CableRodKernel<'a> {
    pub modes: &'a [crate::cables::CableMode],
    pub tension_offset: usize,
    pub angle_dof: usize,
    pub rod_length: f64,
}

impl ElementKernel for CableRodKernel<'_> {
    fn n_elements(&self) -> usize {
        self.modes.len()
    }
    fn n_local_dofs(&self) -> usize {
        2
    }
    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        dofs[0] = self.tension_offset + element;
        dofs[1] = self.angle_dof;
    }
    fn energy(&self, _element: usize, _local: &[f64]) -> Result<f64, KernelError> {
        Ok(0.0)
    }
    fn internal_force_into(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let mut k = [0.0; 4];
        self.force_and_stiffness_into(element, local, force, &mut k)
    }
    fn stiffness_into(
        &self,
        element: usize,
        local: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let mut f = [0.0; 2];
        self.force_and_stiffness_into(element, local, &mut f, stiffness)
    }
    fn force_and_stiffness_into(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        force.iter_mut().for_each(|f| *f = 0.0);
        stiffness.iter_mut().for_each(|k| *k = 0.0);
        if self.modes[element] == crate::cables::CableMode::Taut {
            let [c, dc, _] = crate::cables::rod::contraction_derivatives(self.rod_length, local[1]);
            force[0] = c;
            stiffness[1] = dc;
        }
        Ok(())
    }
}

/// DC gearmotor on the rod, one element on `[α, ω, T_0 .. T_{n−1}]`:
/// `r_α = dα/dt − ω`, `r_ω = J dω/dt − τ_s (1 − ω/ω₀) + Σ T_i c'(α)` (N m, weighted).
pub(super) struct RodMotorKernel {
    pub angle_dof: usize,
    pub tension_offset: usize,
    pub n_cables: usize,
    pub rod_length: f64,
    pub inertia: f64,
    pub stall_torque: f64,
    pub no_load_speed: f64,
    pub rate_factor: f64,
    pub rates: [Rate; 2],
}

/// Row weight of the motor torque balance (1 / typical torque 0.1 N m).
const TORQUE_WEIGHT: f64 = 10.0;

impl ElementKernel for RodMotorKernel {
    fn n_elements(&self) -> usize {
        1
    }
    fn n_local_dofs(&self) -> usize {
        2 + self.n_cables
    }
    fn local_dofs_into(&self, _element: usize, dofs: &mut [usize]) {
        dofs[0] = self.angle_dof;
        dofs[1] = self.angle_dof + 1;
        for i in 0..self.n_cables {
            dofs[2 + i] = self.tension_offset + i;
        }
    }
    fn energy(&self, _element: usize, _local: &[f64]) -> Result<f64, KernelError> {
        Ok(0.0)
    }
    fn internal_force_into(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let n = self.n_local_dofs();
        let mut k = vec![0.0; n * n];
        self.force_and_stiffness_into(element, local, force, &mut k)
    }
    fn stiffness_into(
        &self,
        element: usize,
        local: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let mut f = vec![0.0; self.n_local_dofs()];
        self.force_and_stiffness_into(element, local, &mut f, stiffness)
    }
    fn force_and_stiffness_into(
        &self,
        _element: usize,
        y: &[f64],
        r: &mut [f64],
        jac: &mut [f64],
    ) -> Result<(), KernelError> {
        let n = self.n_local_dofs();
        let c = self.rate_factor;
        r.iter_mut().for_each(|v| *v = 0.0);
        jac.iter_mut().for_each(|v| *v = 0.0);
        let rate = |k: usize| c * (y[k] - self.rates[k].start) + self.rates[k].history;
        r[0] = rate(0) - y[1];
        jac[0] = c;
        jac[1] = -1.0;
        let [_, dc, ddc] = crate::cables::rod::contraction_derivatives(self.rod_length, y[0]);
        let tensions = &y[2..];
        let load: f64 = tensions.iter().sum::<f64>() * dc;
        let w = TORQUE_WEIGHT;
        r[1] = w
            * (self.inertia * rate(1) - self.stall_torque * (1.0 - y[1] / self.no_load_speed)
                + load);
        jac[n] = w * tensions.iter().sum::<f64>() * ddc;
        jac[n + 1] = w * (self.inertia * c + self.stall_torque / self.no_load_speed);
        for i in 0..self.n_cables {
            jac[n + 2 + i] = w * dc;
        }
        Ok(())
    }
}

/// The motor model's kernels (cable contraction through α, rod torque balance), if enabled.
pub(super) fn motor_kernels<'a>(
    params: &CoupledParams,
    dofs: &DofMap,
    modes: &'a [CableMode],
    rate_factor: f64,
    rates: [Rate; ri::COUNT],
) -> (Option<CableRodKernel<'a>>, Option<RodMotorKernel>) {
    let Some(m) = &params.motor else {
        return (None, None);
    };
    let angle_dof = dofs.rod.start + ri::ANGLE;
    (
        Some(CableRodKernel {
            modes,
            tension_offset: dofs.cables.start,
            angle_dof,
            rod_length: params.rod.length,
        }),
        Some(RodMotorKernel {
            angle_dof,
            tension_offset: dofs.cables.start,
            n_cables: dofs.cables.len(),
            rod_length: params.rod.length,
            inertia: m.inertia,
            stall_torque: m.stall_torque,
            no_load_speed: m.no_load_speed,
            rate_factor,
            rates,
        }),
    )
}
