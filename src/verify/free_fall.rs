//! One sphere falling onto a fixed wall (SPEC §4.1, dissertation Ch. 2 case 1, App. 2.C).
//!
//! The sphere (radius r0, mass m) starts at rest with its centre at height z0 above the wall's
//! top surface z = 0; gravity g acts along −z. It is in contact while z < r0, with a linear
//! spring k (SPEC §3.2) and one of three damping kinds:
//!
//! * [`Damping::None`];
//! * [`Damping::Viscous`]: dashpot c = 2 β_v √(m k) in parallel with the spring, acting over the
//!   whole overlap including the tensile phase before separation (SPEC §3.4, no clamping);
//! * [`Damping::Local`]: Cundall's local damping F_d = −α |F| sgn(v) on the net force (SPEC §3.5),
//!   so the net acceleration is multiplied by (1 − α) when force and velocity have the same
//!   sign and by (1 + α) otherwise.
//!
//! Two independent solutions are provided:
//!
//! * closed-form stage chaining ([`FreeFall::trajectory`], [`FreeFall::events`]): free fall
//!   z = z0 − ½ g t²; undamped contact Eq. 2.42, duration Eq. 2.44; viscous contact Eq. 2.45 with
//!   the exit found by bisection on the closed form; local damping by the four-interval chaining
//!   A→B→C→D→E of SPEC §4.1 (and, if the sphere is captured, further quarter oscillations);
//!   ballistic rebound; later bounces repeat the cycle from the apex.
//! * a piecewise ODE reference ([`FreeFall::ode_trajectory`], [`FreeFall::ode_events`]) that
//!   integrates the equation of motion with [`crate::verify::ode`], switching the smooth RHS at
//!   located events (contact opens/closes, velocity and net force change sign).
//!
//! Notation (SPEC §4.1): ω = √(k/m), δ_s = m g / k, z_e = r0 − δ_s, x = z − z_e. Units: m, kg,
//! N/m, m/s², s.

use serde::{Deserialize, Serialize};

use super::ode::{integrate_piecewise, Direction, OdeOptions, PiecewiseSystem, Transition};
use super::{require_positive, VerifyError};

/// Damping of the single-sphere case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Damping {
    /// No damping.
    None,
    /// Contact dashpot with damping ratio `ratio` = β_v (c = 2 β_v √(m k)), SPEC §3.4.
    Viscous { ratio: f64 },
    /// Local (non-viscous) damping coefficient α ∈ [0, 1), SPEC §3.5.
    Local { alpha: f64 },
}

impl Damping {
    /// The damping called `name` in the reference tables (`reference/<case>/reference.csv`):
    /// `none`, `viscous_<β_v>` or `local_<α>`.
    pub fn from_name(name: &str) -> Option<Damping> {
        match name.split_once('_') {
            None if name == "none" => Some(Damping::None),
            Some(("viscous", r)) => r.parse().ok().map(|ratio| Damping::Viscous { ratio }),
            Some(("local", a)) => a.parse().ok().map(|alpha| Damping::Local { alpha }),
            _ => None,
        }
    }
}

/// Parameters of SPEC §4.1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FreeFallParams {
    /// Sphere radius r0 [m].
    pub r0: f64,
    /// Sphere mass m [kg].
    pub mass: f64,
    /// Contact stiffness k [N/m].
    pub k: f64,
    /// Gravity magnitude g [m/s²] (acting along −z).
    pub g: f64,
    /// Initial centre height z0 [m] (> r0), at rest.
    pub z0: f64,
    /// Damping kind.
    pub damping: Damping,
}

impl FreeFallParams {
    /// Table 2.1 / App. 2.C: r0 = 0.1 m, density 2600 kg/m³ (m = 10.891 kg), g = 9.81 m/s²,
    /// z0 = 1.0 m, with the given stiffness (2.0e5 primary, 5.878e5 alternative) and damping.
    pub fn table_2_1(k: f64, damping: Damping) -> Self {
        let r0 = 0.1;
        FreeFallParams {
            r0,
            mass: 2600.0 * 4.0 / 3.0 * std::f64::consts::PI * r0 * r0 * r0,
            k,
            g: 9.81,
            z0: 1.0,
            damping,
        }
    }
}

/// Events of the first impact–rebound cycle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FreeFallEvents {
    /// Time of first contact (z = r0) [s].
    pub impact_time: f64,
    /// Velocity at first contact [m/s] (negative).
    pub impact_velocity: f64,
    /// Duration of the first contact [s].
    pub contact_duration: f64,
    /// Lowest centre height during the contact [m].
    pub lowest_z: f64,
    /// Time of the lowest point [s].
    pub lowest_time: f64,
    /// Velocity when the contact ends [m/s] (positive).
    pub exit_velocity: f64,
    /// Height of the first apex after the rebound [m].
    pub apex_z: f64,
    /// Time of the first apex [s].
    pub apex_time: f64,
    /// First return to z0 (undamped case only; damped spheres never get back) [s].
    pub bounce_time: Option<f64>,
    /// Interval boundaries B, C, D of the local-damping contact (SPEC §4.1), if local damping.
    pub local_intervals: Option<LocalIntervals>,
}

/// Interval boundaries of the local-damping contact (SPEC §4.1 table): B = equilibrium passed
/// moving down, C = lowest point, D = equilibrium passed moving up, E = contact end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LocalIntervals {
    /// Time at B [s].
    pub t_b: f64,
    /// Velocity at B [m/s].
    pub v_b: f64,
    /// Time at C [s].
    pub t_c: f64,
    /// Depth of C below z_e [m].
    pub x_c: f64,
    /// Time at D [s].
    pub t_d: f64,
    /// Velocity at D [m/s].
    pub v_d: f64,
    /// Time at E (contact end) [s].
    pub t_e: f64,
    /// Velocity at E [m/s].
    pub v_e: f64,
}

/// Closed-form motion inside one stage; τ is the time since the stage started.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Motion {
    /// z = z0 + v0 τ + ½ a τ².
    Ballistic { z0: f64, v0: f64, a: f64 },
    /// x = x0 cos Ωτ + (v0/Ω) sin Ωτ, z = z_e + x.
    Harmonic { x0: f64, v0: f64, omega: f64 },
    /// Damped oscillator ẍ + 2ζω ẋ + ω² x = 0 (Eq. 2.45 for ζ < 1).
    Viscous { x0: f64, v0: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Stage {
    t0: f64,
    duration: f64,
    motion: Motion,
}

/// The single-sphere reference (SPEC §4.1).
#[derive(Debug, Clone, PartialEq)]
pub struct FreeFall {
    p: FreeFallParams,
    omega: f64,
    delta_s: f64,
    z_e: f64,
    first_cycle: Vec<Stage>,
    events: FreeFallEvents,
}

impl FreeFall {
    /// Validate the parameters and solve the first impact–rebound cycle.
    ///
    /// Errors: non-positive r0, m, k, g; z0 ≤ r0; β_v < 0; α ∉ [0, 1); or
    /// [`VerifyError::NoRebound`] if the sphere is captured by the wall on its first impact.
    pub fn new(p: FreeFallParams) -> Result<Self, VerifyError> {
        require_positive("r0", p.r0)?;
        require_positive("mass", p.mass)?;
        require_positive("k", p.k)?;
        require_positive("g", p.g)?;
        if !(p.z0.is_finite() && p.z0 > p.r0) {
            return Err(VerifyError::InvalidParameter {
                name: "z0",
                value: p.z0,
                reason: "must be > r0 (start above the wall, out of contact)",
            });
        }
        match p.damping {
            Damping::None => {}
            Damping::Viscous { ratio } => {
                if !(ratio.is_finite() && ratio >= 0.0) {
                    return Err(VerifyError::InvalidParameter {
                        name: "damping.ratio",
                        value: ratio,
                        reason: "must be >= 0",
                    });
                }
            }
            Damping::Local { alpha } => {
                if !(alpha.is_finite() && (0.0..1.0).contains(&alpha)) {
                    return Err(VerifyError::InvalidParameter {
                        name: "damping.alpha",
                        value: alpha,
                        reason: "must lie in [0, 1)",
                    });
                }
            }
        }
        let omega = (p.k / p.mass).sqrt();
        let delta_s = p.mass * p.g / p.k;
        let mut ff = FreeFall {
            p,
            omega,
            delta_s,
            z_e: p.r0 - delta_s,
            first_cycle: Vec::new(),
            events: FreeFallEvents {
                impact_time: 0.0,
                impact_velocity: 0.0,
                contact_duration: 0.0,
                lowest_z: 0.0,
                lowest_time: 0.0,
                exit_velocity: 0.0,
                apex_z: 0.0,
                apex_time: 0.0,
                bounce_time: None,
                local_intervals: None,
            },
        };
        let (stages, events) = ff.cycle(0.0, p.z0);
        ff.events = events.ok_or(VerifyError::NoRebound)?;
        ff.first_cycle = stages;
        Ok(ff)
    }

    /// The parameters.
    pub fn params(&self) -> &FreeFallParams {
        &self.p
    }

    /// Natural frequency ω = √(k/m) [rad/s].
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// Static equilibrium height z_e = r0 − m g / k [m].
    pub fn equilibrium_z(&self) -> f64 {
        self.z_e
    }

    /// Events of the first impact–rebound cycle (closed form).
    pub fn events(&self) -> FreeFallEvents {
        self.events
    }

    /// Centre height z(t) [m] at each time (closed form; times need not be sorted; t < 0 gives z0).
    pub fn trajectory(&self, times: &[f64]) -> Vec<f64> {
        self.trajectory_with_velocity(times)
            .into_iter()
            .map(|(z, _)| z)
            .collect()
    }

    /// Centre height and velocity (z, v) at each time (closed form).
    pub fn trajectory_with_velocity(&self, times: &[f64]) -> Vec<(f64, f64)> {
        let t_max = times.iter().copied().fold(0.0, f64::max);
        let stages = self.stages_until(t_max);
        times
            .iter()
            .map(|&t| {
                if t <= 0.0 {
                    return (self.p.z0, 0.0);
                }
                let i = stages.partition_point(|s| s.t0 <= t).saturating_sub(1);
                let s = &stages[i];
                self.eval(&s.motion, (t - s.t0).min(s.duration))
            })
            .collect()
    }

    /// All stages up to (at least) time `t_max`, repeating impact–rebound cycles from each apex.
    fn stages_until(&self, t_max: f64) -> Vec<Stage> {
        let mut stages = self.first_cycle.clone();
        let mut ev = self.events;
        while stages.last().is_some_and(|s| s.duration.is_finite()) {
            let last = stages.last().map_or(0.0, |s| s.t0 + s.duration);
            if last > t_max {
                break;
            }
            let (more, e) = self.cycle(ev.apex_time, ev.apex_z);
            stages.extend(more);
            match e {
                Some(e) => ev = e,
                None => {
                    // Captured: `cycle` already extended the contact to at least its own
                    // horizon; keep adding quarter oscillations if needed.
                    let end = stages.last().map_or(0.0, |s| s.t0 + s.duration);
                    if end <= t_max {
                        let s = *stages.last().expect("captured cycle has stages");
                        stages.extend(self.captured_local_quarters(s, t_max));
                    }
                    break;
                }
            }
        }
        stages
    }

    fn eval(&self, m: &Motion, tau: f64) -> (f64, f64) {
        match *m {
            Motion::Ballistic { z0, v0, a } => (z0 + v0 * tau + 0.5 * a * tau * tau, v0 + a * tau),
            Motion::Harmonic { x0, v0, omega } => {
                let (s, c) = (omega * tau).sin_cos();
                (self.z_e + x0 * c + v0 / omega * s, -x0 * omega * s + v0 * c)
            }
            Motion::Viscous { x0, v0 } => {
                let (x, v) = self.viscous_xv(x0, v0, tau);
                (self.z_e + x, v)
            }
        }
    }

    /// Damped oscillator about z_e: x(τ), ẋ(τ) for any ζ (under-, critically, over-damped).
    fn viscous_xv(&self, x0: f64, v0: f64, tau: f64) -> (f64, f64) {
        let w = self.omega;
        let zeta = match self.p.damping {
            Damping::Viscous { ratio } => ratio,
            _ => 0.0,
        };
        if zeta < 1.0 {
            // Eq. 2.45: x = e^{−ζωτ}[x0 cos ω_d τ + ((v0 + ζωx0)/ω_d) sin ω_d τ].
            let wd = w * (1.0 - zeta * zeta).sqrt();
            let b = (v0 + zeta * w * x0) / wd;
            let e = (-zeta * w * tau).exp();
            let (s, c) = (wd * tau).sin_cos();
            let x = e * (x0 * c + b * s);
            let v = e * ((-zeta * w * x0 + wd * b) * c + (-zeta * w * b - wd * x0) * s);
            (x, v)
        } else if zeta == 1.0 {
            let b = v0 + w * x0;
            let e = (-w * tau).exp();
            ((x0 + b * tau) * e, (b - w * (x0 + b * tau)) * e)
        } else {
            let q = (zeta * zeta - 1.0).sqrt();
            let (s1, s2) = (-w * (zeta - q), -w * (zeta + q));
            let a2 = (v0 - s1 * x0) / (s2 - s1);
            let a1 = x0 - a2;
            let (e1, e2) = ((s1 * tau).exp(), (s2 * tau).exp());
            (a1 * e1 + a2 * e2, a1 * s1 * e1 + a2 * s2 * e2)
        }
    }

    /// Acceleration multipliers of the flight stages (falling, rising).
    fn flight_multipliers(&self) -> (f64, f64) {
        match self.p.damping {
            Damping::Local { alpha } => (1.0 - alpha, 1.0 + alpha),
            _ => (1.0, 1.0),
        }
    }

    /// One cycle from rest at height `z_start` (> r0) at time `t_start`: fall, contact and (if the
    /// sphere leaves the wall) the rise to the next apex. Returns the stages and, if there was a
    /// rebound, the events of the cycle. A captured cycle ends with a stage of infinite duration
    /// (viscous) or with a few quarter oscillations (local; see `captured_local_quarters`).
    fn cycle(&self, t_start: f64, z_start: f64) -> (Vec<Stage>, Option<FreeFallEvents>) {
        let p = &self.p;
        let (m_down, m_up) = self.flight_multipliers();
        let mut stages = Vec::new();
        // Free fall: ÿ = −(1−α) g (local) or −g.
        let a_down = -p.g * m_down;
        let t1 = (2.0 * (z_start - p.r0) / -a_down).sqrt();
        stages.push(Stage {
            t0: t_start,
            duration: t1,
            motion: Motion::Ballistic {
                z0: z_start,
                v0: 0.0,
                a: a_down,
            },
        });
        let t_impact = t_start + t1;
        let v_impact = -(2.0 * -a_down * (z_start - p.r0)).sqrt();
        let ds = self.delta_s;
        let w = self.omega;
        let mut t = t_impact;
        let mut local_iv = None;
        let (exit_v, lowest_z, lowest_time) = match p.damping {
            Damping::None => {
                // Eq. 2.42 / 2.44: t_c = (2/ω)[π − arctan(|v0|/(ω δ_s))].
                let tc = 2.0 / w * (std::f64::consts::PI - (-v_impact / (w * ds)).atan());
                stages.push(Stage {
                    t0: t,
                    duration: tc,
                    motion: Motion::Harmonic {
                        x0: ds,
                        v0: v_impact,
                        omega: w,
                    },
                });
                let amp = (ds * ds + (v_impact / w).powi(2)).sqrt();
                let t_low = t + 0.5 * tc;
                t += tc;
                (-v_impact, self.z_e - amp, t_low)
            }
            Damping::Viscous { .. } => {
                let (x0, v0) = (ds, v_impact);
                let (t_low, x_low) = self.viscous_lowest(x0, v0);
                match self.viscous_exit(x0, v0, t_low) {
                    Some(tc) => {
                        stages.push(Stage {
                            t0: t,
                            duration: tc,
                            motion: Motion::Viscous { x0, v0 },
                        });
                        let (_, ve) = self.viscous_xv(x0, v0, tc);
                        let res = (ve, self.z_e + x_low, t + t_low);
                        t += tc;
                        res
                    }
                    None => {
                        stages.push(Stage {
                            t0: t,
                            duration: f64::INFINITY,
                            motion: Motion::Viscous { x0, v0 },
                        });
                        return (stages, None);
                    }
                }
            }
            Damping::Local { alpha } => {
                let w1 = w * (1.0 - alpha).sqrt();
                let w2 = w * (1.0 + alpha).sqrt();
                let half_pi = std::f64::consts::FRAC_PI_2;
                // A→B: x from δ_s to 0, ω1. x = R cos(ω1 τ + ψ), ψ = atan2(|v_A|/ω1, δ_s).
                let psi = (-v_impact / w1).atan2(ds);
                let tab = (half_pi - psi) / w1;
                stages.push(Stage {
                    t0: t,
                    duration: tab,
                    motion: Motion::Harmonic {
                        x0: ds,
                        v0: v_impact,
                        omega: w1,
                    },
                });
                t += tab;
                // v_B² = v_A² + (1−α) ω² δ_s².
                let u_b = (v_impact * v_impact + w1 * w1 * ds * ds).sqrt();
                let t_b = t;
                // B→C: quarter period of ω2, depth x_C = |v_B| / (ω √(1+α)).
                let tbc = half_pi / w2;
                stages.push(Stage {
                    t0: t,
                    duration: tbc,
                    motion: Motion::Harmonic {
                        x0: 0.0,
                        v0: -u_b,
                        omega: w2,
                    },
                });
                t += tbc;
                let x_c = u_b / w2;
                let t_c = t;
                // C→D: quarter period of ω1, |v_D| = ω √(1−α) x_C.
                let tcd = half_pi / w1;
                stages.push(Stage {
                    t0: t,
                    duration: tcd,
                    motion: Motion::Harmonic {
                        x0: -x_c,
                        v0: 0.0,
                        omega: w1,
                    },
                });
                t += tcd;
                let u_d = w1 * x_c;
                let t_d = t;
                // D→E: ω2 up to x = δ_s if the amplitude u_D/ω2 exceeds δ_s.
                let amp_d = u_d / w2;
                if amp_d <= ds {
                    let q = Stage {
                        t0: t,
                        duration: half_pi / w2,
                        motion: Motion::Harmonic {
                            x0: 0.0,
                            v0: u_d,
                            omega: w2,
                        },
                    };
                    stages.push(q);
                    let horizon = t + 10.0 / w;
                    stages.extend(self.captured_local_quarters(q, horizon));
                    return (stages, None);
                }
                let tde = (ds / amp_d).asin() / w2;
                stages.push(Stage {
                    t0: t,
                    duration: tde,
                    motion: Motion::Harmonic {
                        x0: 0.0,
                        v0: u_d,
                        omega: w2,
                    },
                });
                t += tde;
                // v_E² = v_D² − (1+α) ω² δ_s².
                let v_e = (u_d * u_d - w2 * w2 * ds * ds).sqrt();
                local_iv = Some(LocalIntervals {
                    t_b,
                    v_b: -u_b,
                    t_c,
                    x_c,
                    t_d,
                    v_d: u_d,
                    t_e: t,
                    v_e,
                });
                (v_e, self.z_e - x_c, t_c)
            }
        };
        let t_exit = t;
        // Rebound: ÿ = −(1+α) g (local) or −g; apex at r0 + v_E² / (2 (1+α) g).
        let a_up = -p.g * m_up;
        let t_rise = exit_v / -a_up;
        stages.push(Stage {
            t0: t,
            duration: t_rise,
            motion: Motion::Ballistic {
                z0: p.r0,
                v0: exit_v,
                a: a_up,
            },
        });
        let apex_z = p.r0 + exit_v * exit_v / (2.0 * -a_up);
        let apex_time = t + t_rise;
        let events = FreeFallEvents {
            impact_time: t_impact,
            impact_velocity: v_impact,
            contact_duration: t_exit - t_impact,
            lowest_z,
            lowest_time,
            exit_velocity: exit_v,
            apex_z,
            apex_time,
            bounce_time: matches!(p.damping, Damping::None).then_some(apex_time),
            local_intervals: local_iv,
        };
        (stages, Some(events))
    }

    /// Quarter oscillations of a captured local-damping contact after stage `last` (which ends
    /// at a turning point or at x = 0), until `t_max`. Each quarter is harmonic about z_e with
    /// ω√(1−α) (speeding up) or ω√(1+α) (slowing down).
    fn captured_local_quarters(&self, last: Stage, t_max: f64) -> Vec<Stage> {
        let mut out = Vec::new();
        let alpha = match self.p.damping {
            Damping::Local { alpha } => alpha,
            _ => return out,
        };
        let w1 = self.omega * (1.0 - alpha).sqrt();
        let w2 = self.omega * (1.0 + alpha).sqrt();
        let half_pi = std::f64::consts::FRAC_PI_2;
        let mut t = last.t0 + last.duration;
        let (mut x, mut v) = {
            let (z, v) = self.eval(&last.motion, last.duration);
            (z - self.z_e, v)
        };
        // Snap to the exact quarter boundary the last stage ended on.
        if x.abs() * self.omega > v.abs() {
            v = 0.0;
        } else {
            x = 0.0;
        }
        while t <= t_max {
            let (omega, dur) = if v == 0.0 {
                (w1, half_pi / w1) // from rest towards z_e: speeding up
            } else {
                (w2, half_pi / w2) // from z_e outwards: slowing down
            };
            out.push(Stage {
                t0: t,
                duration: dur,
                motion: Motion::Harmonic {
                    x0: x,
                    v0: v,
                    omega,
                },
            });
            t += dur;
            if v == 0.0 {
                v = -x.signum() * omega * x.abs();
                x = 0.0;
            } else {
                x = v.signum() * v.abs() / omega;
                v = 0.0;
            }
        }
        out
    }

    /// First velocity zero of the viscous contact (the lowest point): (τ, x).
    fn viscous_lowest(&self, x0: f64, v0: f64) -> (f64, f64) {
        let zeta = match self.p.damping {
            Damping::Viscous { ratio } => ratio,
            _ => 0.0,
        };
        let w = self.omega;
        let tau = if zeta < 1.0 {
            let wd = w * (1.0 - zeta * zeta).sqrt();
            let b = (v0 + zeta * w * x0) / wd;
            // ẋ ∝ v0 cos θ − D sin θ with D = ζωb + ω_d x0; first zero θ ∈ (0, π).
            let d = zeta * w * b + wd * x0;
            let mut th = (v0 / d).atan();
            if th <= 0.0 {
                th += std::f64::consts::PI;
            }
            th / wd
        } else {
            // Over/critically damped: bisection on ẋ over a bracket that surely contains the zero.
            let mut hi = 1.0 / w;
            while self.viscous_xv(x0, v0, hi).1 < 0.0 && hi < 1e3 / w {
                hi *= 2.0;
            }
            bisect(|tau| self.viscous_xv(x0, v0, tau).1, 0.0, hi)
        };
        (tau, self.viscous_xv(x0, v0, tau).0)
    }

    /// Time at which the viscous contact returns to x = δ_s (z = r0), if it does before the next
    /// turning point (otherwise the sphere never leaves the wall).
    fn viscous_exit(&self, x0: f64, v0: f64, t_low: f64) -> Option<f64> {
        let zeta = match self.p.damping {
            Damping::Viscous { ratio } => ratio,
            _ => 0.0,
        };
        if zeta >= 1.0 {
            return None;
        }
        let wd = self.omega * (1.0 - zeta * zeta).sqrt();
        let t_high = t_low + std::f64::consts::PI / wd;
        let ds = self.delta_s;
        if self.viscous_xv(x0, v0, t_high).0 <= ds {
            return None;
        }
        // x is increasing on (t_low, t_high): a single root.
        Some(bisect(
            |tau| self.viscous_xv(x0, v0, tau).0 - ds,
            t_low,
            t_high,
        ))
    }

    /// Piecewise ODE reference: (z, v) at each time of the non-decreasing grid `times`.
    pub fn ode_trajectory(
        &self,
        times: &[f64],
        opts: &OdeOptions,
    ) -> Result<Vec<(f64, f64)>, VerifyError> {
        let sys = FreeFallOde {
            ff: self,
            stop_at_first_apex: false,
        };
        let t_end = times.last().copied().unwrap_or(0.0);
        let sol = integrate_piecewise(
            &sys,
            Mode::Flight { rising: false },
            0.0,
            &[self.p.z0, 0.0],
            t_end,
            times,
            opts,
        )?;
        Ok(sol.states.iter().map(|y| (y[0], y[1])).collect())
    }

    /// Events of the first cycle from the piecewise ODE reference (independent of the closed
    /// forms; used to cross-check them).
    pub fn ode_events(&self, opts: &OdeOptions) -> Result<FreeFallEvents, VerifyError> {
        let sys = FreeFallOde {
            ff: self,
            stop_at_first_apex: true,
        };
        let horizon = 100.0 * (self.events.apex_time + 1.0);
        let sol = integrate_piecewise(
            &sys,
            Mode::Flight { rising: false },
            0.0,
            &[self.p.z0, 0.0],
            horizon,
            &[],
            opts,
        )?;
        let mut impact = None;
        let mut lowest = None;
        let mut exit = None;
        let mut apex = None;
        let mut crossings = Vec::new();
        for e in &sol.events {
            match (e.mode_before, e.index) {
                (Mode::Flight { rising: false }, 0) if impact.is_none() => impact = Some(e),
                (Mode::Contact { .. }, 0) if exit.is_none() => exit = Some(e),
                (Mode::Contact { sv: -1, .. }, 1) if lowest.is_none() => lowest = Some(e),
                (Mode::Contact { .. }, 2) => crossings.push(e),
                (Mode::Flight { rising: true }, 0) => apex = Some(e),
                _ => {}
            }
        }
        let (impact, lowest, exit, apex) = match (impact, lowest, exit, apex) {
            (Some(a), Some(b), Some(c), Some(d)) => (a, b, c, d),
            _ => return Err(VerifyError::NoRebound),
        };
        let local_intervals = match (self.p.damping, crossings.as_slice()) {
            (Damping::Local { .. }, [b, d, ..]) => Some(LocalIntervals {
                t_b: b.t,
                v_b: b.y[1],
                t_c: lowest.t,
                x_c: self.z_e - lowest.y[0],
                t_d: d.t,
                v_d: d.y[1],
                t_e: exit.t,
                v_e: exit.y[1],
            }),
            _ => None,
        };
        Ok(FreeFallEvents {
            impact_time: impact.t,
            impact_velocity: impact.y[1],
            contact_duration: exit.t - impact.t,
            lowest_z: lowest.y[0],
            lowest_time: lowest.t,
            exit_velocity: exit.y[1],
            apex_z: apex.y[0],
            apex_time: apex.t,
            bounce_time: matches!(self.p.damping, Damping::None).then_some(apex.t),
            local_intervals,
        })
    }
}

/// Bisection for a monotone sign change of f on [a, b] (to floating-point resolution).
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Discrete state of the ODE reference.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// Out of contact, moving up (`rising`) or down.
    Flight { rising: bool },
    /// In contact; signs of x = z − z_e and of the velocity.
    Contact { sx: i8, sv: i8 },
    /// Captured and at rest at z_e: the oscillation amplitude fell below 1e-12·r0, where the
    /// event signs would only resolve rounding noise.
    Rest,
}

struct FreeFallOde<'a> {
    ff: &'a FreeFall,
    stop_at_first_apex: bool,
}

impl PiecewiseSystem for FreeFallOde<'_> {
    type Mode = Mode;
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, mode: Mode, _t: f64, y: &[f64], d: &mut [f64]) {
        let p = &self.ff.p;
        d[0] = y[1];
        d[1] = match mode {
            Mode::Flight { rising } => {
                let (m_down, m_up) = self.ff.flight_multipliers();
                -p.g * if rising { m_up } else { m_down }
            }
            Mode::Rest => {
                d[0] = 0.0;
                0.0
            }
            Mode::Contact { sx, sv } => {
                let x = y[0] - self.ff.z_e;
                let w2 = self.ff.omega * self.ff.omega;
                match p.damping {
                    Damping::None => -w2 * x,
                    Damping::Viscous { ratio } => -w2 * x - 2.0 * ratio * self.ff.omega * y[1],
                    // Net force −kx; same sign as v when sx·sv < 0 → ×(1−α), else ×(1+α).
                    Damping::Local { alpha } => -w2 * x * (1.0 + alpha * f64::from(sx * sv)),
                }
            }
        };
    }
    fn event_count(&self, mode: Mode) -> usize {
        match mode {
            Mode::Flight { .. } => 1,
            Mode::Contact { .. } => 3,
            Mode::Rest => 0,
        }
    }
    fn event_direction(&self, mode: Mode, i: usize) -> Direction {
        match (mode, i) {
            (Mode::Flight { rising: true }, _) => Direction::Falling, // v → 0 at the apex
            (Mode::Flight { rising: false }, _) => Direction::Falling, // z − r0 → 0
            (Mode::Contact { .. }, 0) => Direction::Rising,           // z − r0 → 0 (exit)
            (Mode::Contact { sx, .. }, 1) => {
                // velocity zero: turns upward below z_e, downward above
                if sx < 0 {
                    Direction::Rising
                } else {
                    Direction::Falling
                }
            }
            (Mode::Rest, _) => Direction::Either,
            (Mode::Contact { sv, .. }, _) => {
                // x = z − z_e crossing in the direction of motion
                if sv < 0 {
                    Direction::Falling
                } else {
                    Direction::Rising
                }
            }
        }
    }
    fn event(&self, mode: Mode, i: usize, _t: f64, y: &[f64]) -> f64 {
        let p = &self.ff.p;
        match (mode, i) {
            (Mode::Flight { rising: true }, _) => y[1],
            (Mode::Flight { rising: false }, _) => y[0] - p.r0,
            (Mode::Contact { .. }, 0) => y[0] - p.r0,
            (Mode::Contact { .. }, 1) => y[1],
            (Mode::Rest, _) => 0.0,
            _ => y[0] - self.ff.z_e,
        }
    }
    fn transition(&self, mode: Mode, i: usize, _t: f64, y: &mut [f64]) -> Transition<Mode> {
        if let Mode::Contact { .. } = mode {
            let amp = (y[0] - self.ff.z_e).hypot(y[1] / self.ff.omega);
            if i > 0 && amp < 1e-12 * self.ff.p.r0 {
                y[0] = self.ff.z_e;
                y[1] = 0.0;
                return Transition::Switch(Mode::Rest);
            }
        }
        match (mode, i) {
            (Mode::Flight { rising: true }, _) => {
                if self.stop_at_first_apex {
                    Transition::Stop
                } else {
                    Transition::Switch(Mode::Flight { rising: false })
                }
            }
            (Mode::Flight { rising: false }, _) => {
                Transition::Switch(Mode::Contact { sx: 1, sv: -1 })
            }
            (Mode::Contact { .. }, 0) => Transition::Switch(Mode::Flight { rising: true }),
            (Mode::Contact { sx, sv }, 1) => Transition::Switch(Mode::Contact { sx, sv: -sv }),
            (Mode::Contact { sx, sv }, _) => Transition::Switch(Mode::Contact { sx: -sx, sv }),
            (Mode::Rest, _) => Transition::Switch(Mode::Rest),
        }
    }
}
