//! Adaptive Dormand–Prince RK5(4) integrator with dense output and event location.
//!
//! This module owns the high-accuracy ODE reference used by the analytical checks of
//! SPEC §4.1–§4.2. The dissertation's own references were Maple's Runge–Kutta–Fehlberg 4(5)
//! (SPEC §4.2) and a fine-step RK4 ([C] values of SPEC §4.1); Dormand–Prince 5(4) is the
//! same family with a better error constant.
//!
//! * Method: the DOPRI5 tableau of Dormand & Prince (1980), local extrapolation (the 5th-order
//!   solution is propagated), FSAL, the standard step-size controller
//!   `h_new = h · clamp(0.9 · err^(-1/5), 0.2, 5)` with the mixed error norm
//!   `sc_i = atol + rtol · max(|y_i|, |y_new,i|)` (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4).
//! * Dense output: the 4th-order continuous extension of Hairer's `dopri5` (`contd5`), used to
//!   evaluate the solution on a caller-given time grid without shortening steps.
//! * Piecewise systems: a [`PiecewiseSystem`] has a discrete *mode* that selects a smooth
//!   right-hand side, plus event functions g_i(t, y) whose sign changes end the mode
//!   (contact opens/closes, a velocity changes sign, ...). Inside one mode the RHS is smooth, so
//!   the integrator keeps its full order; event functions are checked at the step end and at
//!   three interior dense-output points, and at an event the root is located on the dense output
//!   (Illinois false position to |Δθ| ≤ 1e-15 of the step), the state at the event is then
//!   recomputed with a true Runge–Kutta step ending exactly there, and
//!   [`PiecewiseSystem::transition`] chooses the next mode. Each event has a direction
//!   ([`Direction`]), so an event function that starts a mode at ≈ 0 does not trigger again.
//!
//! To integrate a new reference problem, implement [`PiecewiseSystem`] (or call [`solve_smooth`]
//! for a smooth RHS) and call [`integrate_piecewise`].
//!
//! No crate was used: the published Rust DOPRI5 crates offer dense output but no event
//! location with a mode switch, which the discontinuous contact laws need.

// Index loops over the state components mirror the Butcher tableau formulas.
#![allow(clippy::needless_range_loop)]

use thiserror::Error;

/// Errors of the ODE integrator.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OdeError {
    /// The step size fell below the floating-point resolution of t.
    #[error("step size underflow at t = {t}")]
    StepSizeUnderflow { t: f64 },
    /// More than `max_steps` steps were needed.
    #[error("more than {max_steps} steps needed (reached t = {t})")]
    TooManySteps { max_steps: usize, t: f64 },
    /// The output times are not sorted, or lie before t0.
    #[error("output times must be non-decreasing and >= t0")]
    BadTimeGrid,
    /// The RHS produced a non-finite value.
    #[error("non-finite state at t = {t}")]
    NonFinite { t: f64 },
    /// The initial state does not have the system's dimension.
    #[error("initial state has length {got}, system dimension is {expected}")]
    Dimension { expected: usize, got: usize },
}

/// Integrator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdeOptions {
    /// Relative tolerance (per component).
    pub rtol: f64,
    /// Absolute tolerance (per component, in the state's units).
    pub atol: f64,
    /// First trial step; `None` picks one from the RHS scale (Hairer's heuristic).
    pub h_initial: Option<f64>,
    /// Largest step allowed.
    pub h_max: f64,
    /// Maximum number of attempted steps.
    pub max_steps: usize,
}

impl Default for OdeOptions {
    fn default() -> Self {
        OdeOptions {
            rtol: 1e-11,
            atol: 1e-13,
            h_initial: None,
            h_max: f64::INFINITY,
            max_steps: 10_000_000,
        }
    }
}

/// Which sign change of an event function counts as the event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// g goes from < 0 to >= 0.
    Rising,
    /// g goes from > 0 to <= 0.
    Falling,
    /// Either of the above.
    Either,
}

/// What happens after an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition<M> {
    /// Continue in the given mode (the state may have been modified in place).
    Switch(M),
    /// End the integration at the event.
    Stop,
}

/// A system of ODEs whose right-hand side is smooth inside each discrete mode.
pub trait PiecewiseSystem {
    /// The discrete state that selects the smooth RHS.
    type Mode: Copy + std::fmt::Debug + PartialEq;
    /// Number of state components.
    fn dim(&self) -> usize;
    /// dy/dt in mode `mode`.
    fn rhs(&self, mode: Self::Mode, t: f64, y: &[f64], dydt: &mut [f64]);
    /// Number of event functions active in `mode`.
    fn event_count(&self, mode: Self::Mode) -> usize;
    /// The crossing direction that counts for event `i` in `mode`.
    fn event_direction(&self, mode: Self::Mode, i: usize) -> Direction;
    /// Value of event function `i` in `mode`.
    fn event(&self, mode: Self::Mode, i: usize, t: f64, y: &[f64]) -> f64;
    /// Called at a located event; returns the next mode (or stops). May modify `y`.
    fn transition(
        &self,
        mode: Self::Mode,
        i: usize,
        t: f64,
        y: &mut [f64],
    ) -> Transition<Self::Mode>;
}

/// One located event.
#[derive(Debug, Clone, PartialEq)]
pub struct EventRecord<M> {
    /// Time of the event.
    pub t: f64,
    /// State at the event (before any modification by the transition).
    pub y: Vec<f64>,
    /// Index of the event function that fired.
    pub index: usize,
    /// Mode in which the event fired.
    pub mode_before: M,
    /// Mode after the event (`None` if the integration stopped).
    pub mode_after: Option<M>,
}

/// Result of [`integrate_piecewise`].
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseSolution<M> {
    /// State at each requested output time that was reached (same order as the input grid).
    pub states: Vec<Vec<f64>>,
    /// All events, in time order.
    pub events: Vec<EventRecord<M>>,
    /// Time at which the integration ended.
    pub t_final: f64,
    /// State at `t_final`.
    pub y_final: Vec<f64>,
    /// Mode at `t_final`.
    pub mode_final: M,
    /// Whether a [`Transition::Stop`] ended the run.
    pub stopped_by_event: bool,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
}

// Dormand–Prince 5(4) tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output coefficients (Hairer's dopri5, contd5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Work arrays of one Dormand–Prince step.
struct Stages {
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    y_new: Vec<f64>,
    err: Vec<f64>,
    cont: [Vec<f64>; 5],
}

impl Stages {
    fn new(n: usize) -> Self {
        let z = || vec![0.0; n];
        Stages {
            k: [z(), z(), z(), z(), z(), z(), z()],
            tmp: z(),
            y_new: z(),
            err: z(),
            cont: [z(), z(), z(), z(), z()],
        }
    }

    /// One step from (t, y) with k[0] = f(t, y) already set. Fills y_new, err, k[1..7].
    fn step<S: PiecewiseSystem>(&mut self, sys: &S, mode: S::Mode, t: f64, y: &[f64], h: f64) {
        let n = y.len();
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let tmp = &mut self.tmp;
        for i in 0..n {
            tmp[i] = y[i] + h * A21 * k1[i];
        }
        sys.rhs(mode, t + C2 * h, tmp, k2);
        for i in 0..n {
            tmp[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(mode, t + C3 * h, tmp, k3);
        for i in 0..n {
            tmp[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(mode, t + C4 * h, tmp, k4);
        for i in 0..n {
            tmp[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(mode, t + C5 * h, tmp, k5);
        for i in 0..n {
            tmp[i] =
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(mode, t + h, tmp, k6);
        for i in 0..n {
            self.y_new[i] =
                y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        sys.rhs(mode, t + h, &self.y_new, k7);
        for i in 0..n {
            self.err[i] =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        }
    }

    fn error_norm(&self, y: &[f64], opts: &OdeOptions) -> f64 {
        let n = y.len();
        let mut s = 0.0;
        for i in 0..n {
            let sc = opts.atol + opts.rtol * y[i].abs().max(self.y_new[i].abs());
            let e = self.err[i] / sc;
            s += e * e;
        }
        (s / n as f64).sqrt()
    }

    /// Prepare the dense-output polynomial of the step just accepted.
    fn prepare_dense(&mut self, y: &[f64], h: f64) {
        let n = y.len();
        let k = &self.k;
        for i in 0..n {
            let dy = self.y_new[i] - y[i];
            let bspl = h * k[0][i] - dy;
            self.cont[0][i] = y[i];
            self.cont[1][i] = dy;
            self.cont[2][i] = bspl;
            self.cont[3][i] = dy - h * k[6][i] - bspl;
            self.cont[4][i] = h
                * (D1 * k[0][i]
                    + D3 * k[2][i]
                    + D4 * k[3][i]
                    + D5 * k[4][i]
                    + D6 * k[5][i]
                    + D7 * k[6][i]);
        }
    }

    /// Dense output at fraction θ ∈ [0, 1] of the last accepted step.
    fn dense(&self, theta: f64, out: &mut [f64]) {
        let th1 = 1.0 - theta;
        let c = &self.cont;
        for i in 0..out.len() {
            out[i] =
                c[0][i] + theta * (c[1][i] + th1 * (c[2][i] + theta * (c[3][i] + th1 * c[4][i])));
        }
    }
}

fn crossed(dir: Direction, g0: f64, g1: f64) -> bool {
    let rising = g0 < 0.0 && g1 >= 0.0;
    let falling = g0 > 0.0 && g1 <= 0.0;
    match dir {
        Direction::Rising => rising,
        Direction::Falling => falling,
        Direction::Either => rising || falling,
    }
}

/// Integrate a piecewise-smooth system from (t0, y0) in `mode0` up to `t_end`, returning the
/// state at each time of the non-decreasing grid `times` (times beyond the end of a run stopped
/// by an event are omitted), and every event.
pub fn integrate_piecewise<S: PiecewiseSystem>(
    sys: &S,
    mode0: S::Mode,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    times: &[f64],
    opts: &OdeOptions,
) -> Result<PiecewiseSolution<S::Mode>, OdeError> {
    let n = sys.dim();
    if y0.len() != n {
        return Err(OdeError::Dimension {
            expected: n,
            got: y0.len(),
        });
    }
    if times.windows(2).any(|w| w[1] < w[0]) || times.first().is_some_and(|&t| t < t0) {
        return Err(OdeError::BadTimeGrid);
    }
    let t_end = times.last().map_or(t_end, |&tl| tl.max(t_end));
    let mut st = Stages::new(n);
    let mut mode = mode0;
    let mut t = t0;
    let mut y = y0.to_vec();
    let mut states: Vec<Vec<f64>> = Vec::with_capacity(times.len());
    let mut events = Vec::new();
    let mut next_out = 0usize;
    while next_out < times.len() && times[next_out] <= t0 {
        states.push(y.clone());
        next_out += 1;
    }
    let mut accepted = 0usize;
    let mut rejected = 0usize;
    let mut stopped = false;

    sys.rhs(mode, t, &y, &mut st.k[0]);
    let mut h = match opts.h_initial {
        Some(h) => h,
        None => initial_step(&y, &st.k[0], opts),
    }
    .min(opts.h_max);
    let mut g_prev: Vec<f64> = (0..sys.event_count(mode))
        .map(|i| sys.event(mode, i, t, &y))
        .collect();
    let mut g_new = g_prev.clone();
    let mut ytmp = vec![0.0; n];
    let mut attempts = 0usize;

    while t < t_end {
        attempts += 1;
        if attempts > opts.max_steps {
            return Err(OdeError::TooManySteps {
                max_steps: opts.max_steps,
                t,
            });
        }
        let last = t + h >= t_end;
        if last {
            h = t_end - t;
        }
        if h <= f64::EPSILON * t.abs().max(1e-300) {
            return Err(OdeError::StepSizeUnderflow { t });
        }
        st.step(sys, mode, t, &y, h);
        let err = st.error_norm(&y, opts);
        if !err.is_finite() {
            if st.y_new.iter().all(|v| v.is_finite()) {
                return Err(OdeError::NonFinite { t });
            }
            h *= 0.2;
            rejected += 1;
            continue;
        }
        let fac = (0.9 * err.powf(-0.2)).clamp(0.2, 5.0);
        if err > 1.0 {
            h *= fac.min(1.0);
            rejected += 1;
            continue;
        }
        accepted += 1;
        st.prepare_dense(&y, h);
        let t_new = if last { t_end } else { t + h };

        // Event detection on the accepted step.
        let ne = g_prev.len();
        let mut first: Option<(usize, f64)> = None;
        for i in 0..ne {
            g_new[i] = sys.event(mode, i, t_new, &st.y_new);
            let dir = sys.event_direction(mode, i);
            // Sample the dense output inside the step too, so that an event function that
            // crosses and re-crosses within one long step (e.g. exactly integrated ballistic
            // flight) is not missed.
            let mut th0 = 0.0;
            let mut g0 = g_prev[i];
            for k in 1..=EVENT_SAMPLES {
                let th1 = k as f64 / EVENT_SAMPLES as f64;
                let g1 = if k == EVENT_SAMPLES {
                    g_new[i]
                } else {
                    st.dense(th1, &mut ytmp);
                    sys.event(mode, i, t + th1 * h, &ytmp)
                };
                if crossed(dir, g0, g1) {
                    let theta =
                        locate_root(sys, mode, i, t, h, &st, &mut ytmp, (th0, g0), (th1, g1));
                    if first.map_or(true, |(_, th)| theta < th) {
                        first = Some((i, theta));
                    }
                    break;
                }
                th0 = th1;
                g0 = g1;
            }
        }

        if let Some((ie, theta)) = first {
            let t_ev = t + theta * h;
            // Outputs up to the event from the dense polynomial.
            while next_out < times.len() && times[next_out] <= t_ev {
                let th = ((times[next_out] - t) / h).clamp(0.0, 1.0);
                st.dense(th, &mut ytmp);
                states.push(ytmp.clone());
                next_out += 1;
            }
            // State at the event from a genuine RK step ending there (more accurate than the
            // dense polynomial); if rounding leaves it just short of the crossing, take the
            // dense value at the bracket end, which has crossed, so the next mode cannot
            // re-trigger the same event.
            st.dense(theta, &mut ytmp);
            let y_dense = ytmp.clone();
            let hev = t_ev - t;
            let y_ev = if hev > 0.0 {
                st.step(sys, mode, t, &y, hev);
                let g_ev = sys.event(mode, ie, t_ev, &st.y_new);
                if crossed(sys.event_direction(mode, ie), g_prev[ie], g_ev) {
                    st.y_new.clone()
                } else {
                    y_dense
                }
            } else {
                y_dense
            };
            let mut y_after = y_ev.clone();
            let tr = sys.transition(mode, ie, t_ev, &mut y_after);
            events.push(EventRecord {
                t: t_ev,
                y: y_ev,
                index: ie,
                mode_before: mode,
                mode_after: match tr {
                    Transition::Switch(m) => Some(m),
                    Transition::Stop => None,
                },
            });
            t = t_ev;
            y = y_after;
            match tr {
                Transition::Stop => {
                    stopped = true;
                    break;
                }
                Transition::Switch(m) => {
                    mode = m;
                    sys.rhs(mode, t, &y, &mut st.k[0]);
                    g_prev = (0..sys.event_count(mode))
                        .map(|i| sys.event(mode, i, t, &y))
                        .collect();
                    g_new = g_prev.clone();
                    h = (h * fac).min(opts.h_max);
                }
            }
            continue;
        }

        while next_out < times.len() && times[next_out] <= t_new {
            let th = ((times[next_out] - t) / h).clamp(0.0, 1.0);
            st.dense(th, &mut ytmp);
            states.push(ytmp.clone());
            next_out += 1;
        }
        t = t_new;
        std::mem::swap(&mut y, &mut st.y_new);
        // FSAL: k7 of this step is f(t_new, y_new).
        let k7 = std::mem::take(&mut st.k[6]);
        st.k[6] = std::mem::replace(&mut st.k[0], k7);
        std::mem::swap(&mut g_prev, &mut g_new);
        h = (h * fac).min(opts.h_max);
    }

    Ok(PiecewiseSolution {
        states,
        events,
        t_final: t,
        y_final: y,
        mode_final: mode,
        stopped_by_event: stopped,
        accepted_steps: accepted,
        rejected_steps: rejected,
    })
}

/// Number of dense-output samples per step at which event functions are checked.
const EVENT_SAMPLES: usize = 4;

/// Locate the root of event `i` inside the bracket (θ, g) `lo`–`hi` of the last accepted step by
/// Illinois false position on the dense output; returns θ ∈ (0, 1] on the crossed side.
#[allow(clippy::too_many_arguments)]
fn locate_root<S: PiecewiseSystem>(
    sys: &S,
    mode: S::Mode,
    i: usize,
    t: f64,
    h: f64,
    st: &Stages,
    ytmp: &mut [f64],
    lo: (f64, f64),
    hi: (f64, f64),
) -> f64 {
    let (mut a, mut fa) = lo;
    let (mut b, mut fb) = hi;
    if fb == 0.0 {
        return b;
    }
    let mut side = 0i32;
    for _ in 0..200 {
        let c = (a * fb - b * fa) / (fb - fa);
        let c = if c.is_finite() && c > a && c < b {
            c
        } else {
            0.5 * (a + b)
        };
        st.dense(c, ytmp);
        let fc = sys.event(mode, i, t + c * h, ytmp);
        if fc == 0.0 {
            return c;
        }
        if (fc > 0.0) == (fb > 0.0) {
            b = c;
            fb = fc;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            fa = fc;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
        if b - a <= 1e-15 {
            break;
        }
    }
    // Return the end at which g has already crossed, so the event is not missed next step.
    b
}

fn initial_step(y: &[f64], f: &[f64], opts: &OdeOptions) -> f64 {
    let n = y.len() as f64;
    let mut d0 = 0.0;
    let mut d1 = 0.0;
    for i in 0..y.len() {
        let sc = opts.atol + opts.rtol * y[i].abs();
        d0 += (y[i] / sc).powi(2);
        d1 += (f[i] / sc).powi(2);
    }
    let (d0, d1) = ((d0 / n).sqrt(), (d1 / n).sqrt());
    let h = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    h.clamp(1e-12, 1e-2)
}

/// A smooth system wrapped as a piecewise system with one mode and no events.
struct Smooth<F> {
    dim: usize,
    f: F,
}

impl<F: Fn(f64, &[f64], &mut [f64])> PiecewiseSystem for Smooth<F> {
    type Mode = ();
    fn dim(&self) -> usize {
        self.dim
    }
    fn rhs(&self, _: (), t: f64, y: &[f64], dydt: &mut [f64]) {
        (self.f)(t, y, dydt)
    }
    fn event_count(&self, _: ()) -> usize {
        0
    }
    fn event_direction(&self, _: (), _: usize) -> Direction {
        Direction::Either
    }
    fn event(&self, _: (), _: usize, _: f64, _: &[f64]) -> f64 {
        0.0
    }
    fn transition(&self, _: (), _: usize, _: f64, _: &mut [f64]) -> Transition<()> {
        Transition::Stop
    }
}

/// Integrate a smooth system dy/dt = f(t, y) from (t0, y0) and return the state at each time of
/// the non-decreasing grid `times` (all ≥ t0).
pub fn solve_smooth<F>(
    f: F,
    t0: f64,
    y0: &[f64],
    times: &[f64],
    opts: &OdeOptions,
) -> Result<Vec<Vec<f64>>, OdeError>
where
    F: Fn(f64, &[f64], &mut [f64]),
{
    let sys = Smooth { dim: y0.len(), f };
    let t_end = times.last().copied().unwrap_or(t0);
    Ok(integrate_piecewise(&sys, (), t0, y0, t_end, times, opts)?.states)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_oscillator_grid_and_dense_output() {
        // y'' = -y, y(0) = 1, y'(0) = 0 → y = cos t. Output grid is denser than the steps,
        // so most values come from the dense polynomial.
        let times: Vec<f64> = (0..=1000).map(|i| i as f64 * 0.01).collect();
        let opts = OdeOptions::default();
        let ys = solve_smooth(
            |_, y, d| {
                d[0] = y[1];
                d[1] = -y[0];
            },
            0.0,
            &[1.0, 0.0],
            &times,
            &opts,
        )
        .unwrap();
        let max_err = times
            .iter()
            .zip(&ys)
            .map(|(t, y)| (y[0] - t.cos()).abs().max((y[1] + t.sin()).abs()))
            .fold(0.0, f64::max);
        // Tolerance 1e-9: global error of rtol = 1e-11 over ~1.6 periods, plus the 4th-order
        // dense interpolant; a wrong tableau or dense coefficient gives errors > 1e-4.
        assert!(max_err < 1e-9, "max error {max_err}");
    }

    /// Bouncing point mass: events with a state reset.
    struct Ball;
    impl PiecewiseSystem for Ball {
        type Mode = ();
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _: (), _: f64, y: &[f64], d: &mut [f64]) {
            d[0] = y[1];
            d[1] = -1.0;
        }
        fn event_count(&self, _: ()) -> usize {
            1
        }
        fn event_direction(&self, _: (), _: usize) -> Direction {
            Direction::Falling
        }
        fn event(&self, _: (), _: usize, _: f64, y: &[f64]) -> f64 {
            y[0]
        }
        fn transition(&self, _: (), _: usize, _: f64, y: &mut [f64]) -> Transition<()> {
            y[1] = -y[1];
            Transition::Switch(())
        }
    }

    #[test]
    fn event_location_is_exact() {
        // Drop from height 0.5 with g = 1: impact at t = 1, then period 2 bounces.
        let sol = integrate_piecewise(
            &Ball,
            (),
            0.0,
            &[0.5, 0.0],
            5.5,
            &[],
            &OdeOptions::default(),
        )
        .unwrap();
        let ts: Vec<f64> = sol.events.iter().map(|e| e.t).collect();
        assert_eq!(ts.len(), 3);
        for (k, t) in ts.iter().enumerate() {
            // Tolerance 1e-12 s: root located to 1e-15 of a step, state error ~ rtol.
            assert!(
                (t - (1.0 + 2.0 * k as f64)).abs() < 1e-12,
                "event {k} at {t}"
            );
        }
    }
}
