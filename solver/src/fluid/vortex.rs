//! Starting-jet (slug) model with the nozzle-exit over-pressure of a forming vortex ring.
//!
//! Per pulse, with u = Q_n/A_n the exit velocity and D = D_n:
//!
//! ```text
//! stroke      L(t)  = ∫ u dt          formation time t* = L/D
//! slug impulse I_U  = ρ A ∫ u² dt     circulation  Γ_U = ½ ∫ u² dt     energy E_U = ½ρA ∫ u³ dt
//! thrust      F     = ρ A u² + A p_o  (the jet part lives in `crate::body`)
//! ```
//!
//! Exit over-pressure while the leading ring forms, zero after pinch-off:
//!
//! ```text
//! p_o = [ C ρ D du/dt + (κ − 1) ρ u² ] · g(t*) · h(u)
//! g(t*) = ½ (1 − tanh((t* − F)/w_F))          ring-formation window, pinch-off at t* = F
//! h(u)  = ½ (1 + tanh((u − 2u_th)/(u_th/2)))  outflow indicator: 3.4e-4 at u = 0, 1 − 3.4e-4 at 4u_th
//! ```
//!
//! - added-mass term C ρ D du/dt: the potential-flow pressure needed to accelerate the fluid
//!   ahead of the exit, as for a disk (C = 2/(3π), free tube end) or a baffled piston
//!   (C = 4/(3π), nozzle flush with a flat face) [D, physics-data]. For an impulsive start it
//!   adds I_p/I_U = C/(L/D); potential flow returns it on deceleration *unless* the ring has
//!   pinched off, which is what g does. Krueger 2005 relates the over-pressure to the
//!   acceleration of the ambient fluid by the forming ring.
//! - impulse-ratio term (κ − 1) ρ u²: the formation-phase thrust enhancement measured by
//!   Krueger & Gharib 2003 [A; κ ≈ 1.3–1.4 at L/D = 2 is R]; κ = 1 switches it off (default).
//! - F = 4 (Gharib, Rambod & Shariff 1998) [A]; w_F = 0.1 smooths the switch for Newton (the
//!   jump of the window happens over ±0.2 in t*, a few per cent of a stroke).
//! - h keeps p_o off in backflow and vanishes (to 3.4e-4) at u = 0, where the formation count
//!   is reset: p_o = core·g·h then does not jump when t* is reset (a jump would make the time
//!   integration first order), and its width u_th/2 is wide enough to be resolved by
//!   millisecond steps at the robot's exit accelerations (~2 m/s²: 2.5 ms). Cost: the first
//!   2u_th of exit velocity carry no over-pressure, i.e. the added-mass start impulse is
//!   C ρ D A (u_0 − 2u_th), 2–4 % less for the robot's 0.5–1 m/s jets.
//! - the whole term is switchable (`enabled`), since tube nozzles may have none (Moslemi) and
//!   parallel exits without radial velocity have none (Krieg & Mohseni 2013) [A].
//!
//! Pulse bookkeeping: a pulse starts when outflow (u > `pulse_threshold_velocity`) begins after
//! a period without outflow (u at or below the threshold); t* counts from the last time level
//! with u ≤ 0 before it (the end of the backflow or of the rest between pulses), so the stroke
//! of the whole outflow counts. A pulse that rises out of a slow forward leak without passing
//! through zero keeps counting from the last zero (documented limitation). The stroke is carried as the cumulative state S = ∫u dt (never
//! reset, so the integrator history stays valid); the pulse start stores S_start and
//! t* = (S − S_start)/D. All of this is [`PulseState`], plain data.

use crate::common::{
    check, non_negative, positive, smooth_step, ParamError, ParamProblem, WaterParams,
};

/// Over-pressure and pulse parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VortexParams {
    /// Whether the exit over-pressure acts at all. Default true.
    pub enabled: bool,
    /// Formation number F (−). Default 4.0 (Gharib et al. 1998). Valid: > 0.
    pub formation_number: f64,
    /// C of the added-mass term (−). Default 2/(3π) = 0.2122 (free disk; the robot's nozzles
    /// stand out of the rear cap). Use 4/(3π) for a nozzle flush with a flat face. Valid: ≥ 0.
    pub exit_added_mass_coefficient: f64,
    /// κ of the impulse-ratio term (−). Default 1.0 (off). Valid: ≥ 1.
    pub formation_impulse_ratio: f64,
    /// Width w_F of the pinch-off switch in formation-time units (−). Default 0.1. Valid: ≥ 0.
    pub pinch_off_width: f64,
    /// u_th (m/s): pulse-detection threshold and scale of the outflow indicator h (centre
    /// 2u_th, half-width u_th/2). Default 0.01 m/s (1–2 % of the robot's jet speeds). Valid: > 0.
    pub pulse_threshold_velocity: f64,
}

impl Default for VortexParams {
    fn default() -> Self {
        Self {
            enabled: true,
            formation_number: 4.0,
            exit_added_mass_coefficient: 2.0 / (3.0 * std::f64::consts::PI),
            formation_impulse_ratio: 1.0,
            pinch_off_width: 0.1,
            pulse_threshold_velocity: 0.01,
        }
    }
}

impl VortexParams {
    pub fn validate(&self) -> Vec<ParamProblem> {
        let mut p = Vec::new();
        positive(&mut p, "formation_number", self.formation_number);
        non_negative(
            &mut p,
            "exit_added_mass_coefficient",
            self.exit_added_mass_coefficient,
        );
        if !(self.formation_impulse_ratio.is_finite() && self.formation_impulse_ratio >= 1.0) {
            p.push((
                "formation_impulse_ratio",
                format!(
                    "must be finite and >= 1, got {}",
                    self.formation_impulse_ratio
                ),
            ));
        }
        non_negative(&mut p, "pinch_off_width", self.pinch_off_width);
        positive(
            &mut p,
            "pulse_threshold_velocity",
            self.pulse_threshold_velocity,
        );
        p
    }
}

/// Over-pressure residual r_o = p_o − P(Q, dQ/dt, S) and its partials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OverpressureResidual {
    /// r_o (Pa).
    pub value: f64,
    /// ∂r_o/∂p_o = 1.
    pub d_overpressure: f64,
    /// ∂r_o/∂Q_n (Pa s/m³).
    pub d_flow: f64,
    /// ∂r_o/∂(dQ_n/dt) (Pa s²/m³).
    pub d_flow_rate: f64,
    /// ∂r_o/∂S (Pa/m).
    pub d_stroke: f64,
}

/// Stroke residual r_S = dS/dt − Q_n/A_n and its partials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrokeResidual {
    pub value: f64,
    /// ∂r_S/∂(dS/dt) = 1.
    pub d_stroke_rate: f64,
    /// ∂r_S/∂Q_n = −1/A_n.
    pub d_flow: f64,
}

/// Pulse bookkeeping; plain data.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PulseState {
    /// Whether outflow is under way.
    pub in_pulse: bool,
    /// S at the start of the current (or next) pulse (m).
    pub stroke_at_start: f64,
    /// Time the current pulse started (s).
    pub start_time: f64,
    /// Number of pulses started so far.
    pub count: usize,
}

/// What `end_step` saw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PulseEvent {
    None,
    Started,
    Ended,
}

/// The over-pressure model bound to one nozzle.
#[derive(Clone, Debug, PartialEq)]
pub struct Vortex {
    params: VortexParams,
    density: f64,
    diameter: f64,
    area: f64,
}

impl Vortex {
    pub fn try_new(
        params: VortexParams,
        water: WaterParams,
        nozzle_diameter: f64,
    ) -> Result<Self, ParamError> {
        let mut problems = params.validate();
        problems.extend(water.validate());
        positive(&mut problems, "nozzle_diameter", nozzle_diameter);
        check("vortex", problems)?;
        Ok(Self {
            params,
            density: water.density,
            diameter: nozzle_diameter,
            area: 0.25 * std::f64::consts::PI * nozzle_diameter * nozzle_diameter,
        })
    }

    /// t* = (S − S_start)/D.
    pub fn formation_time(&self, stroke: f64, pulse: &PulseState) -> f64 {
        (stroke - pulse.stroke_at_start) / self.diameter
    }

    /// Formation window g(t*) and dg/dt*.
    pub fn formation_window(&self, formation_time: f64) -> (f64, f64) {
        let (s, ds) = smooth_step(
            formation_time - self.params.formation_number,
            self.params.pinch_off_width,
        );
        (1.0 - s, -ds)
    }

    /// P(Q, dQ/dt, S) (Pa) and its partials (∂/∂Q, ∂/∂Q̇, ∂/∂S).
    pub fn overpressure(
        &self,
        flow: f64,
        flow_rate: f64,
        stroke: f64,
        pulse: &PulseState,
    ) -> (f64, [f64; 3]) {
        if !self.params.enabled {
            return (0.0, [0.0; 3]);
        }
        let p = &self.params;
        let rho = self.density;
        let u = flow / self.area;
        let a = flow_rate / self.area;
        let (g, dg) = self.formation_window(self.formation_time(stroke, pulse));
        let uth = p.pulse_threshold_velocity;
        let (h, dh) = smooth_step(u - 2.0 * uth, 0.5 * uth);
        let c = p.exit_added_mass_coefficient * rho * self.diameter;
        let k = (p.formation_impulse_ratio - 1.0) * rho;
        let core = c * a + k * u * u;
        let value = core * g * h;
        let d_flow = (2.0 * k * u * g * h + core * g * dh) / self.area;
        let d_flow_rate = c * g * h / self.area;
        let d_stroke = core * dg * h / self.diameter;
        (value, [d_flow, d_flow_rate, d_stroke])
    }

    /// Over-pressure residual, see the module docs.
    pub fn overpressure_residual(
        &self,
        overpressure: f64,
        flow: f64,
        flow_rate: f64,
        stroke: f64,
        pulse: &PulseState,
    ) -> OverpressureResidual {
        let (value, [df, dfr, ds]) = self.overpressure(flow, flow_rate, stroke, pulse);
        OverpressureResidual {
            value: overpressure - value,
            d_overpressure: 1.0,
            d_flow: -df,
            d_flow_rate: -dfr,
            d_stroke: -ds,
        }
    }

    /// Stroke residual, see the module docs.
    pub fn stroke_residual(&self, stroke_rate: f64, flow: f64) -> StrokeResidual {
        StrokeResidual {
            value: stroke_rate - flow / self.area,
            d_stroke_rate: 1.0,
            d_flow: -1.0 / self.area,
        }
    }

    /// Call before a step with the state at its beginning: while no pulse is under way and
    /// there is no outflow (u ≤ 0), a pulse that starts later counts its stroke from here. The
    /// formation count therefore starts at the last zero of the exit velocity before the pulse
    /// (error O(u̇ h²) in the stroke), not at the threshold crossing (which would be O(u_th h)).
    pub fn begin_step(&self, pulse: &mut PulseState, stroke: f64, velocity: f64, time: f64) {
        if !pulse.in_pulse && velocity <= 0.0 {
            pulse.stroke_at_start = stroke;
            pulse.start_time = time;
        }
    }

    /// Call after an accepted step with the exit velocity at its end.
    pub fn end_step(&self, pulse: &mut PulseState, velocity: f64) -> PulseEvent {
        let outflow = velocity > self.params.pulse_threshold_velocity;
        match (pulse.in_pulse, outflow) {
            (false, true) => {
                pulse.in_pulse = true;
                pulse.count += 1;
                PulseEvent::Started
            }
            (true, false) => {
                pulse.in_pulse = false;
                PulseEvent::Ended
            }
            _ => PulseEvent::None,
        }
    }
}

/// The "impulsive" constant-velocity programme of the slug-model validation (docs/validation.md
/// §3.5): exit velocity `speed` held over a stroke L/D with cosine ramps of `ramp` formation-time
/// units at start and stop, and the impulse ratio I/I_slug the over-pressure model gives for it.
pub mod impulsive {
    use super::{PulseState, Vortex};
    use std::f64::consts::PI;

    /// Smoothly started and stopped constant-velocity programme: cosine ramps of duration
    /// t_r = ramp·D/U0 at both ends, total stroke (L/D)·D.
    pub struct Programme {
        speed: f64,
        t_r: f64,
        t_p: f64,
    }

    impl Programme {
        /// Stroke ratio L/D, nozzle diameter D (m), plateau speed U0 (m/s), ramp in D/U0 units.
        pub fn new(stroke_ratio: f64, diameter: f64, speed: f64, ramp: f64) -> Self {
            let t_r = ramp * diameter / speed;
            Self {
                speed,
                t_r,
                t_p: stroke_ratio * diameter / speed - t_r,
            }
        }

        /// Ramp duration t_r, s.
        pub fn ramp_time(&self) -> f64 {
            self.t_r
        }

        /// Plateau duration t_p, s.
        pub fn plateau_time(&self) -> f64 {
            self.t_p
        }

        /// Duration of the programme, s.
        pub fn end(&self) -> f64 {
            2.0 * self.t_r + self.t_p
        }

        /// (u, du/dt, S) at time t: velocity, acceleration, stroke ∫u dt.
        pub fn at(&self, t: f64) -> (f64, f64, f64) {
            let (tr, tp, u0) = (self.t_r, self.t_p, self.speed);
            let w = PI / tr;
            if t < tr {
                let u = 0.5 * u0 * (1.0 - (w * t).cos());
                (
                    u,
                    0.5 * u0 * w * (w * t).sin(),
                    0.5 * u0 * (t - (w * t).sin() / w),
                )
            } else if t < tr + tp {
                (u0, 0.0, 0.5 * u0 * tr + u0 * (t - tr))
            } else {
                let s = t - tr - tp;
                let u = 0.5 * u0 * (1.0 + (w * s).cos());
                (
                    u,
                    -0.5 * u0 * w * (w * s).sin(),
                    0.5 * u0 * tr + u0 * tp + 0.5 * u0 * (s + (w * s).sin() / w),
                )
            }
        }
    }

    /// (I/I_slug, I_slug) of `programme` for `vortex` (water density `density`), by the composite
    /// trapezoid on `points` intervals.
    pub fn impulse_ratio(
        vortex: &Vortex,
        programme: &Programme,
        density: f64,
        points: usize,
    ) -> (f64, f64) {
        let pulse = PulseState::default();
        let dt = programme.end() / points as f64;
        let a = vortex.area;
        let (mut slug, mut extra) = (0.0, 0.0);
        for i in 0..=points {
            let t = i as f64 * dt;
            let wgt = if i == 0 || i == points { 0.5 } else { 1.0 };
            let (u, du, s) = programme.at(t);
            let (p_o, _) = vortex.overpressure(u * a, du * a, s, &pulse);
            slug += wgt * density * a * u * u * dt;
            extra += wgt * a * p_o * dt;
        }
        ((slug + extra) / slug, slug)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::central_difference;
    use std::f64::consts::PI;

    const D: f64 = 0.030;
    const U0: f64 = 1.0;
    /// Ramp time of the "impulsive" programme, in formation-time units.
    const RAMP: f64 = 0.02;

    struct Programme(impulsive::Programme);
    impl Programme {
        fn new(stroke_ratio: f64) -> Self {
            Programme(impulsive::Programme::new(stroke_ratio, D, U0, RAMP))
        }
    }

    /// (I/I_slug, I_slug) of the programme by composite trapezoid on a fine grid.
    fn impulse_ratio(vortex: &Vortex, stroke_ratio: f64) -> (f64, f64) {
        impulsive::impulse_ratio(vortex, &Programme::new(stroke_ratio).0, 1000.0, 400_000)
    }

    fn vortex(params: VortexParams) -> Vortex {
        Vortex::try_new(params, WaterParams::default(), D).unwrap()
    }

    #[test]
    fn impulse_ratio_versus_stroke_ratio() {
        let free = vortex(VortexParams::default());
        let face = vortex(VortexParams {
            exit_added_mass_coefficient: 4.0 / (3.0 * PI),
            ..VortexParams::default()
        });
        let kappa = vortex(VortexParams {
            exit_added_mass_coefficient: 0.0,
            formation_impulse_ratio: 1.3,
            ..VortexParams::default()
        });
        let off = vortex(VortexParams {
            enabled: false,
            ..VortexParams::default()
        });
        println!("| L/D | I/I_slug, C = 2/(3π) | C = 4/(3π) | κ = 1.3, C = 0 | off |");
        println!("| --- | --- | --- | --- | --- |");
        let mut previous_free = f64::INFINITY;
        for ld in 1..=16 {
            let ld = ld as f64;
            let (r_free, slug) = impulse_ratio(&free, ld);
            let (r_face, _) = impulse_ratio(&face, ld);
            let (r_kappa, _) = impulse_ratio(&kappa, ld);
            let (r_off, slug_off) = impulse_ratio(&off, ld);
            println!("| {ld:.0} | {r_free:.4} | {r_face:.4} | {r_kappa:.4} | {r_off:.4} |");
            // Disabled: exactly the slug impulse.
            assert_eq!(r_off, 1.0);
            assert_eq!(slug_off, slug);
            // Programme closed form: I_slug = ρAU0²(t_p + ¾ t_r), I_p = C ρ D A U0 when the ring
            // pinches off before the stop, 0 when the stop is still inside the window.
            let prog = Programme::new(ld);
            let closed_slug =
                1000.0 * free.area * U0 * U0 * (prog.0.plateau_time() + 0.75 * prog.0.ramp_time());
            assert!(
                (slug - closed_slug).abs() < 1e-9 * closed_slug,
                "slug {slug} vs {closed_slug}"
            );
            let c = 2.0 / (3.0 * PI);
            let u_lost = 2.0 * free.params.pulse_threshold_velocity;
            let closed_gain = c * D * (U0 - u_lost)
                / (U0 * U0 * (prog.0.plateau_time() + 0.75 * prog.0.ramp_time()));
            if ld <= 3.0 {
                // Start and stop impulses cancel inside the formation window.
                assert!((r_free - 1.0).abs() < 1e-4, "L/D {ld}: {r_free}");
                assert!((r_kappa - 1.3).abs() < 2e-3, "L/D {ld}: {r_kappa}");
            }
            if ld >= 5.0 {
                // Pinch-off before the stop: the start impulse stays, C/(L/D).
                assert!(
                    ((r_free - 1.0) - closed_gain).abs() < 2e-3 * closed_gain,
                    "L/D {ld}: {r_free} vs {}",
                    1.0 + closed_gain
                );
                assert!(((r_face - 1.0) - 2.0 * closed_gain).abs() < 2e-3 * closed_gain);
                // Past F the enhancement decays toward the trailing-jet limit 1.
                if ld >= 6.0 {
                    assert!(r_free < previous_free);
                }
                let kappa_closed = 0.3 * 4.0 / ld;
                assert!(
                    ((r_kappa - 1.0) - kappa_closed).abs() < 0.01 * kappa_closed,
                    "κ L/D {ld}: {r_kappa}"
                );
            }
            previous_free = r_free;
        }
    }

    #[test]
    fn overpressure_partials_match_finite_differences() {
        let v = vortex(VortexParams {
            formation_impulse_ratio: 1.25,
            ..VortexParams::default()
        });
        let a = v.area;
        let pulse = PulseState {
            stroke_at_start: 0.01,
            ..PulseState::default()
        };
        // Inside the window, on the switch, after it; around zero flow.
        for &(u, du, tstar) in &[
            (0.5, 3.0, 1.0),
            (0.8, -2.0, 3.95),
            (0.2, 1.0, 4.1),
            (-0.01, 4.0, 0.2),
            (1e-3, 2.0, 0.0),
        ] {
            let (q, qd, s) = (u * a, du * a, 0.01 + tstar * D);
            let r = v.overpressure_residual(0.0, q, qd, s, &pulse);
            let fq = central_difference(
                |x| v.overpressure_residual(0.0, x, qd, s, &pulse).value,
                q,
                1e-9,
            );
            let fqd = central_difference(
                |x| v.overpressure_residual(0.0, q, x, s, &pulse).value,
                qd,
                1e-9,
            );
            let fs = central_difference(
                |x| v.overpressure_residual(0.0, q, qd, x, &pulse).value,
                s,
                1e-7,
            );
            let tol = |d: f64| 1e-5 * d.abs() + 1e-6;
            assert!(
                (r.d_flow - fq).abs() < tol(fq),
                "u {u}: {} vs {fq}",
                r.d_flow
            );
            assert!(
                (r.d_flow_rate - fqd).abs() < tol(fqd),
                "u {u}: {} vs {fqd}",
                r.d_flow_rate
            );
            assert!(
                (r.d_stroke - fs).abs() < tol(fs),
                "u {u}: {} vs {fs}",
                r.d_stroke
            );
        }
        let sr = v.stroke_residual(0.3, 0.3 * a);
        assert!(sr.value.abs() < 1e-15 && (sr.d_flow + 1.0 / a).abs() < 1e-12);
    }

    #[test]
    fn pulses_reset_formation_time() {
        let v = vortex(VortexParams::default());
        let mut pulse = PulseState::default();
        v.begin_step(&mut pulse, 0.0, 0.0, 0.0);
        assert_eq!(v.end_step(&mut pulse, 0.005), PulseEvent::None);
        // Slow start below the threshold: the count keeps its origin.
        v.begin_step(&mut pulse, 0.0001, 0.005, 0.01);
        assert_eq!(v.end_step(&mut pulse, 0.5), PulseEvent::Started);
        v.begin_step(&mut pulse, 0.12, 0.5, 0.1);
        assert!((v.formation_time(0.12, &pulse) - 4.0).abs() < 1e-12);
        assert_eq!(v.end_step(&mut pulse, -0.1), PulseEvent::Ended);
        v.begin_step(&mut pulse, 0.11, -0.1, 0.5);
        assert_eq!(v.end_step(&mut pulse, 0.2), PulseEvent::Started);
        assert_eq!(pulse.count, 2);
        assert!((v.formation_time(0.14, &pulse) - 1.0).abs() < 1e-12);
    }
}
