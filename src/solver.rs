//! A Dormand–Prince 8(5,3) integrator (DOP853) with error control, its 7th-order dense output
//! and event location by bracketed root finding (Illinois) on the dense output.
//!
//! Generic over a small [`System`]: a right-hand side and a set of event functions. The solver
//! knows nothing of the model: it produces [`Segment`]s, each one accepted step, cut short at
//! the first event function that crosses from `>= 0` to `< 0`; the caller handles the event
//! (mode change, state jump) and calls [`Integrator::restart`]. No allocation per step.
//!
//! What makes a step cheap:
//! - the dense output costs three more right-hand sides, so it is built only when it is used
//!   (an event inside the step, or the caller asking for it with
//!   [`Integrator::dense_output`]); the stage derivatives of the last step are kept for that;
//! - components `System::DYNAMIC..N` are quadratures (the right-hand side and the event
//!   functions do not read them), and the right-hand side may read even fewer
//!   ([`System::stage_components`]), so the stages compute only what it reads;
//! - the event functions at the end of an accepted step are kept as the next step's start values.

// The Runge-Kutta stage loops index several arrays in lockstep; index loops read best there.
#![allow(clippy::needless_range_loop)]

/// Maximum number of event functions a system may declare.
pub const MAX_EVENTS: usize = 16;

/// A continuous system y' = f(t, y) with event functions g_i(t, y).
pub trait System<const N: usize> {
    /// The components `0..DYNAMIC` are the dynamic states; the components `DYNAMIC..N` are
    /// quadratures: [`System::rhs`] and the event functions must not read them (the stages do
    /// not compute them).
    const DYNAMIC: usize = N;
    /// How many leading components the right-hand side reads (at most `DYNAMIC`); the stages
    /// compute only these (the others are needed at the step's end alone).
    fn stage_components(&self) -> usize {
        Self::DYNAMIC
    }
    /// The right-hand side f(t, y).
    fn rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]);
    /// The components `0..DYNAMIC` of f(t, y) (the others may be left as they are): used for
    /// the stages whose quadrature derivatives the method never reads.
    fn rhs_dynamic(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self.rhs(t, y, dy)
    }
    /// Fill `g` with the active event functions and return how many there are. A function is
    /// `>= 0` while the current mode is valid; an event is a crossing to `< 0`.
    fn events(&self, t: f64, y: &[f64; N], g: &mut [f64; MAX_EVENTS]) -> usize;
    /// Event function `i` alone (the root finder's call); the same value as `events` gives.
    fn event(&self, i: usize, t: f64, y: &[f64; N]) -> f64 {
        let mut g = [0.0; MAX_EVENTS];
        self.events(t, y, &mut g);
        g[i]
    }
}

// The DOP853 tableau of Dormand & Prince (Hairer, Norsett & Wanner, Solving Ordinary Differential
// Equations I, 2nd ed., 1993): nodes, stage rows (nonzero entries only), weights, the 5th- and
// 3rd-order error weights and the 7th-order dense-output rows.
const C: [f64; 16] = [
    0.0,
    0.05260015195876773,
    0.0789002279381516,
    0.1183503419072274,
    0.2816496580927726,
    0.3333333333333333,
    0.25,
    0.3076923076923077,
    0.6512820512820513,
    0.6,
    0.8571428571428571,
    1.0,
    1.0,
    0.1,
    0.2,
    0.7777777777777778,
];
const A1: [(usize, f64); 1] = [(0, 0.05260015195876773)];
const A2: [(usize, f64); 2] = [(0, 0.0197250569845379), (1, 0.0591751709536137)];
const A3: [(usize, f64); 2] = [(0, 0.02958758547680685), (2, 0.08876275643042054)];
const A4: [(usize, f64); 3] = [
    (0, 0.2413651341592667),
    (2, -0.8845494793282861),
    (3, 0.924834003261792),
];
const A5: [(usize, f64); 3] = [
    (0, 0.037037037037037035),
    (3, 0.17082860872947386),
    (4, 0.12546768756682242),
];
const A6: [(usize, f64); 4] = [
    (0, 0.037109375),
    (3, 0.17025221101954405),
    (4, 0.06021653898045596),
    (5, -0.017578125),
];
const A7: [(usize, f64); 5] = [
    (0, 0.03709200011850479),
    (3, 0.17038392571223998),
    (4, 0.10726203044637328),
    (5, -0.015319437748624402),
    (6, 0.008273789163814023),
];
const A8: [(usize, f64); 6] = [
    (0, 0.6241109587160757),
    (3, -3.3608926294469414),
    (4, -0.868219346841726),
    (5, 27.59209969944671),
    (6, 20.154067550477894),
    (7, -43.48988418106996),
];
const A9: [(usize, f64); 7] = [
    (0, 0.47766253643826434),
    (3, -2.4881146199716677),
    (4, -0.590290826836843),
    (5, 21.230051448181193),
    (6, 15.279233632882423),
    (7, -33.28821096898486),
    (8, -0.020331201708508627),
];
const A10: [(usize, f64); 8] = [
    (0, -0.9371424300859873),
    (3, 5.186372428844064),
    (4, 1.0914373489967295),
    (5, -8.149787010746927),
    (6, -18.52006565999696),
    (7, 22.739487099350505),
    (8, 2.4936055526796523),
    (9, -3.0467644718982196),
];
const A11: [(usize, f64); 9] = [
    (0, 2.273310147516538),
    (3, -10.53449546673725),
    (4, -2.0008720582248625),
    (5, -17.9589318631188),
    (6, 27.94888452941996),
    (7, -2.8589982771350235),
    (8, -8.87285693353063),
    (9, 12.360567175794303),
    (10, 0.6433927460157636),
];
const A13: [(usize, f64); 8] = [
    (0, 0.056167502283047954),
    (6, 0.25350021021662483),
    (7, -0.2462390374708025),
    (8, -0.12419142326381637),
    (9, 0.15329179827876568),
    (10, 0.00820105229563469),
    (11, 0.007567897660545699),
    (12, -0.008298),
];
const A14: [(usize, f64); 8] = [
    (0, 0.03183464816350214),
    (5, 0.028300909672366776),
    (6, 0.053541988307438566),
    (7, -0.05492374857139099),
    (10, -0.00010834732869724932),
    (11, 0.0003825710908356584),
    (12, -0.00034046500868740456),
    (13, 0.1413124436746325),
];
const A15: [(usize, f64); 8] = [
    (0, -0.42889630158379194),
    (5, -4.697621415361164),
    (6, 7.683421196062599),
    (7, 4.06898981839711),
    (8, 0.3567271874552811),
    (12, -0.0013990241651590145),
    (13, 2.9475147891527724),
    (14, -9.15095847217987),
];
const B: [(usize, f64); 8] = [
    (0, 0.054293734116568765),
    (5, 4.450312892752409),
    (6, 1.8915178993145003),
    (7, -5.801203960010585),
    (8, 0.3111643669578199),
    (9, -0.1521609496625161),
    (10, 0.20136540080403034),
    (11, 0.04471061572777259),
];
const E5: [(usize, f64); 8] = [
    (0, 0.01312004499419488),
    (5, -1.2251564463762044),
    (6, -0.4957589496572502),
    (7, 1.6643771824549864),
    (8, -0.35032884874997366),
    (9, 0.3341791187130175),
    (10, 0.08192320648511571),
    (11, -0.022355307863886294),
];
const E3: [(usize, f64); 8] = [
    (0, -0.18980075407240762),
    (5, 4.450312892752409),
    (6, 1.8915178993145003),
    (7, -5.801203960010585),
    (8, -0.4226823213237919),
    (9, -0.1521609496625161),
    (10, 0.20136540080403034),
    (11, 0.02265179219836082),
];
const D0: [(usize, f64); 12] = [
    (0, -8.428938276109013),
    (5, 0.5667149535193777),
    (6, -3.0689499459498917),
    (7, 2.38466765651207),
    (8, 2.117034582445028),
    (9, -0.871391583777973),
    (10, 2.2404374302607883),
    (11, 0.6315787787694688),
    (12, -0.08899033645133331),
    (13, 18.148505520854727),
    (14, -9.194632392478356),
    (15, -4.436036387594894),
];
const D1: [(usize, f64); 12] = [
    (0, 10.427508642579134),
    (5, 242.28349177525817),
    (6, 165.20045171727028),
    (7, -374.5467547226902),
    (8, -22.113666853125306),
    (9, 7.733432668472264),
    (10, -30.674084731089398),
    (11, -9.332130526430229),
    (12, 15.697238121770845),
    (13, -31.139403219565178),
    (14, -9.35292435884448),
    (15, 35.81684148639408),
];
const D2: [(usize, f64); 12] = [
    (0, 19.985053242002433),
    (5, -387.0373087493518),
    (6, -189.17813819516758),
    (7, 527.8081592054236),
    (8, -11.57390253995963),
    (9, 6.8812326946963),
    (10, -1.0006050966910838),
    (11, 0.7777137798053443),
    (12, -2.778205752353508),
    (13, -60.19669523126412),
    (14, 84.32040550667716),
    (15, 11.99229113618279),
];
const D3: [(usize, f64); 12] = [
    (0, -25.69393346270375),
    (5, -154.18974869023643),
    (6, -231.5293791760455),
    (7, 357.6391179106141),
    (8, 93.40532418362432),
    (9, -37.45832313645163),
    (10, 104.0996495089623),
    (11, 29.8402934266605),
    (12, -43.53345659001114),
    (13, 96.32455395918828),
    (14, -39.17726167561544),
    (15, -149.72683625798564),
];

/// Number of stages of one step (the twelfth is f(t + h, y1), first-same-as-last), and with the
/// three of the dense output.
const STAGES: usize = 13;
const STAGES_DENSE: usize = 16;

/// The continuous extension of one step: y(t0 + s h) = y0 + s (r0 + (1 - s) (r1 + s (r2 + ...)))
/// for s in \[0, 1\] (7th order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dense<const N: usize> {
    pub t0: f64,
    pub h: f64,
    pub y0: [f64; N],
    pub r: [[f64; N]; 7],
}

impl<const N: usize> Dense<N> {
    pub const ZERO: Dense<N> = Dense {
        t0: 0.0,
        h: 0.0,
        y0: [0.0; N],
        r: [[0.0; N]; 7],
    };

    /// State at time `t` (meant for t in \[t0, t0 + h\]).
    pub fn eval(&self, t: f64, y: &mut [f64; N]) {
        self.eval_first(t, y, N);
    }

    /// The components `0..n` of the state at time `t`.
    #[inline]
    pub fn eval_first(&self, t: f64, y: &mut [f64; N], n: usize) {
        let s = (t - self.t0) / self.h;
        let s1 = 1.0 - s;
        let r = &self.r;
        for i in 0..n {
            let inner = r[4][i] + s1 * (r[5][i] + s * r[6][i]);
            y[i] = self.y0[i]
                + s * (r[0][i] + s1 * (r[1][i] + s * (r[2][i] + s1 * (r[3][i] + s * inner))));
        }
    }
}

/// One accepted piece of the solution on \[t0, t1\], ending either at the step's end or at the
/// first event (then `event` names the event function that fired at t1).
#[derive(Clone, Copy, Debug)]
pub struct Segment<const N: usize> {
    pub t0: f64,
    pub t1: f64,
    pub y0: [f64; N],
    pub y1: [f64; N],
    /// f(t0, y0) and f(t1, y1) in the segment's mode (at an event: before the switch).
    pub f0: [f64; N],
    pub f1: [f64; N],
    /// The dense output, valid when `has_dense` (see [`Integrator::dense_output`]).
    pub dense: Dense<N>,
    pub has_dense: bool,
    pub event: Option<usize>,
}

/// Equal pieces: the dense output counts only where it has been built.
impl<const N: usize> PartialEq for Segment<N> {
    fn eq(&self, o: &Self) -> bool {
        self.t0 == o.t0
            && self.t1 == o.t1
            && self.y0 == o.y0
            && self.y1 == o.y1
            && self.f0 == o.f0
            && self.f1 == o.f1
            && self.has_dense == o.has_dense
            && (!self.has_dense || self.dense == o.dense)
            && self.event == o.event
    }
}

impl<const N: usize> Segment<N> {
    pub const EMPTY: Segment<N> = Segment {
        t0: 0.0,
        t1: 0.0,
        y0: [0.0; N],
        y1: [0.0; N],
        f0: [0.0; N],
        f1: [0.0; N],
        dense: Dense::ZERO,
        has_dense: false,
        event: None,
    };

    /// State at `t` in \[t0, t1\]: the exact end points, the dense output in between (built by
    /// the run before it reads inside a segment). Never panics: a segment without its dense
    /// output (which no run reads, and a restored state cannot have) gives the cubic Hermite
    /// interpolant of its end points and end derivatives; a NaN `t` gives the start.
    pub fn state_at(&self, t: f64) -> [f64; N] {
        if t <= self.t0 || t.is_nan() {
            self.y0
        } else if t >= self.t1 {
            self.y1
        } else if self.has_dense {
            let mut y = [0.0; N];
            self.dense.eval(t, &mut y);
            y
        } else {
            let h = self.t1 - self.t0;
            let s = (t - self.t0) / h;
            let (h00, h10) = (
                (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s),
                s * (1.0 - s) * (1.0 - s),
            );
            let (h01, h11) = (s * s * (3.0 - 2.0 * s), s * s * (s - 1.0));
            let mut y = [0.0; N];
            for (i, yi) in y.iter_mut().enumerate() {
                *yi = h00 * self.y0[i]
                    + h10 * h * self.f0[i]
                    + h01 * self.y1[i]
                    + h11 * h * self.f1[i];
            }
            y
        }
    }
}

/// Work counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    pub rhs_evaluations: u64,
    pub accepted_steps: u64,
    pub rejected_steps: u64,
    pub events: u64,
    /// Pieces of the solution the caller computed in closed form instead of by steps.
    pub closed_form_segments: u64,
}

/// Why the integrator could not go on.
#[derive(Clone, Debug, PartialEq)]
pub enum SolverError {
    /// The step size fell below the round-off limit at time `t`.
    StepSizeTooSmall { t: f64 },
    /// The right-hand side or an event function returned a non-finite value at time `t`.
    NonFinite { t: f64 },
}

impl std::fmt::Display for SolverError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SolverError::StepSizeTooSmall { t } => {
                write!(f, "integrator step size underflow at t = {t} s")
            }
            SolverError::NonFinite { t } => {
                write!(f, "non-finite derivative or event function at t = {t} s")
            }
        }
    }
}

/// Working memory of the last step, derived from the integrator's state: the stage derivatives
/// (for a dense output asked for after the step) and the event functions at (t, y). Not part of
/// the state: it compares equal always and is not serialized; what it caches is recomputed
/// when it is not valid.
#[derive(Clone, Copy, Debug)]
pub struct Scratch<const N: usize> {
    k: [[f64; N]; STAGES_DENSE],
    /// t0 and h of the step whose stages `k` holds (h = 0: none).
    k_t0: f64,
    k_h: f64,
    g: [f64; MAX_EVENTS],
    ng: usize,
    g_valid: bool,
}

impl<const N: usize> PartialEq for Scratch<N> {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl<const N: usize> Scratch<N> {
    const EMPTY: Scratch<N> = Scratch {
        k: [[0.0; N]; STAGES_DENSE],
        k_t0: 0.0,
        k_h: 0.0,
        g: [0.0; MAX_EVENTS],
        ng: 0,
        g_valid: false,
    };
}

/// Integrator state: plain data, so that it can be saved, restored and serialized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Integrator<const N: usize> {
    pub t: f64,
    pub y: [f64; N],
    /// f(t, y) in the current mode (first-same-as-last).
    pub k1: [f64; N],
    /// Proposed next step size (0: to be chosen by the starting heuristic).
    pub h: f64,
    pub rtol: f64,
    pub atol: [f64; N],
    pub h_max: f64,
    pub stats: Stats,
    scratch: Scratch<N>,
}

/// x^(-1/8) for x > 0, to about 1e-5 relative: the step-size control's factor (multiplied by
/// a safety factor and clamped, so it needs no more), which lies on the path from one step to
/// the next. A first guess from the exponent bits, then two Newton steps on y^-8 = x.
fn inv_eighth_root(x: f64) -> f64 {
    if !(x > 0.0 && x.is_finite()) {
        return if x == 0.0 { f64::INFINITY } else { f64::NAN };
    }
    // bits(x) ~ 2^52 (log2 x + 1023): dividing the logarithm by -8 is linear in the bits
    const MAGIC: u64 = 1023 << 52;
    let guess = f64::from_bits(MAGIC + MAGIC / 8 - (x.to_bits() / 8));
    let newton = |y: f64| {
        let y2 = y * y;
        let y4 = y2 * y2;
        y * (9.0 - x * y4 * y4) * 0.125
    };
    newton(newton(newton(guess)))
}

/// `out[i] = y[i] + h * sum_j c_j k[j][i]` for the components `i < n`. The stages are a chain
/// of dependent computations and the last term of a row is the stage just computed, so that
/// term is added last, to a sum formed while it was being computed.
#[inline(always)]
fn combine<const N: usize, const M: usize>(
    out: &mut [f64; N],
    y: &[f64; N],
    h: f64,
    k: &[[f64; N]; STAGES_DENSE],
    c: &[(usize, f64); M],
    n: usize,
) {
    let mut acc = [0.0; N];
    for &(j, a) in &c[..M - 1] {
        for i in 0..n {
            acc[i] += a * k[j][i];
        }
    }
    let (last, a_last) = c[M - 1];
    let ha = h * a_last;
    for i in 0..n {
        out[i] = (y[i] + h * acc[i]) + ha * k[last][i];
    }
}

/// y1 = y + h sum b_j k_j and the two error estimates sum e5_j k_j, sum e3_j k_j, in one pass
/// over the stages they share (k1 and k6..k12).
#[inline(always)]
fn weights_and_errors<const N: usize>(
    y1: &mut [f64; N],
    e5: &mut [f64; N],
    e3: &mut [f64; N],
    y: &[f64; N],
    h: f64,
    k: &[[f64; N]; STAGES_DENSE],
) {
    let mut acc = [0.0; N];
    for m in 0..B.len() {
        let (j, b) = B[m];
        debug_assert!(E5[m].0 == j && E3[m].0 == j);
        let (a5, a3) = (E5[m].1, E3[m].1);
        for i in 0..N {
            let kj = k[j][i];
            acc[i] += b * kj;
            e5[i] += a5 * kj;
            e3[i] += a3 * kj;
        }
    }
    for i in 0..N {
        y1[i] = y[i] + h * acc[i];
    }
}

impl<const N: usize> Integrator<N> {
    pub fn new<S: System<N>>(
        sys: &S,
        t: f64,
        y: [f64; N],
        rtol: f64,
        atol: [f64; N],
        h_max: f64,
    ) -> Self {
        let mut it = Integrator {
            t,
            y,
            k1: [0.0; N],
            h: 0.0,
            rtol,
            atol,
            h_max,
            stats: Stats::default(),
            scratch: Scratch::EMPTY,
        };
        it.restart(sys, t, y);
        it
    }

    /// Continue from (t, y) in a (possibly new) mode of `sys`: re-evaluates f and bounds the
    /// step size by the starting heuristic (the old step may not suit the new dynamics).
    pub fn restart<S: System<N>>(&mut self, sys: &S, t: f64, y: [f64; N]) {
        self.t = t;
        self.y = y;
        self.forget();
        sys.rhs(t, &self.y, &mut self.k1);
        self.stats.rhs_evaluations += 1;
        let h0 = self.initial_step(sys);
        self.h = if self.h > 0.0 { self.h.min(h0) } else { h0 };
    }

    /// Drop what the scratch caches (call after changing `t`, `y` or the system directly).
    pub fn forget(&mut self) {
        self.scratch.g_valid = false;
        self.scratch.k_h = 0.0;
    }

    fn scale(&self, i: usize, a: f64, b: f64) -> f64 {
        self.atol[i] + self.rtol * a.abs().max(b.abs())
    }

    /// Hairer's starting step heuristic (for a method of order 8).
    fn initial_step<S: System<N>>(&mut self, sys: &S) -> f64 {
        let (mut d0, mut d1) = (0.0f64, 0.0f64);
        let mut inv_scale = [0.0; N];
        for i in 0..N {
            inv_scale[i] = 1.0 / self.scale(i, self.y[i], self.y[i]);
            d0 += (self.y[i] * inv_scale[i]).powi(2);
            d1 += (self.k1[i] * inv_scale[i]).powi(2);
        }
        let (d0, d1) = ((d0 / N as f64).sqrt(), (d1 / N as f64).sqrt());
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(self.h_max);
        let mut y1 = [0.0; N];
        for i in 0..N {
            y1[i] = self.y[i] + h0 * self.k1[i];
        }
        let mut f1 = [0.0; N];
        sys.rhs(self.t + h0, &y1, &mut f1);
        self.stats.rhs_evaluations += 1;
        let mut d2 = 0.0f64;
        for i in 0..N {
            d2 += ((f1[i] - self.k1[i]) * inv_scale[i]).powi(2);
        }
        let d2 = (d2 / N as f64).sqrt() / h0;
        if d1 == 0.0 && d2 == 0.0 {
            // at rest (f = 0 here and a step ahead): the state is constant, any step is exact
            return self.h_max;
        }
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            1.0 / inv_eighth_root(0.01 / d1.max(d2))
        };
        (100.0 * h0).min(h1).min(self.h_max)
    }

    /// Take one accepted step (retrying with smaller steps as needed), cut at the first event,
    /// and write it to `seg` (its dense output is built only if an event needed it). The
    /// integrator's own time advances to the segment's end; the caller applies the event.
    pub fn next_segment<S: System<N>>(
        &mut self,
        sys: &S,
        seg: &mut Segment<N>,
    ) -> Result<(), SolverError> {
        if !self.scratch.g_valid {
            self.scratch.ng = sys.events(self.t, &self.y, &mut self.scratch.g);
            self.scratch.g_valid = true;
        }
        let mut rejected = false;
        let mut y1 = [0.0; N];
        loop {
            let h = self.h.min(self.h_max);
            if h < 1e-14 * self.t.abs().max(1.0) {
                return Err(SolverError::StepSizeTooSmall { t: self.t });
            }
            let err = self.try_step(sys, h, &mut y1);
            if !err.is_finite() {
                // A non-finite value inside the step: shrink, and give up at round-off.
                self.stats.rejected_steps += 1;
                self.h = h * 0.1;
                rejected = true;
                if self.h < 1e-14 * self.t.abs().max(1.0) {
                    return Err(SolverError::NonFinite { t: self.t });
                }
                continue;
            }
            if err > 1.0 {
                self.stats.rejected_steps += 1;
                self.h = h * (0.9 * inv_eighth_root(err)).max(1.0 / 3.0);
                rejected = true;
                continue;
            }
            self.stats.accepted_steps += 1;
            let t0 = self.t;
            let t1 = t0 + h;
            seg.t0 = t0;
            seg.t1 = t1;
            seg.y0 = self.y;
            seg.y1 = y1;
            seg.f0 = self.k1;
            seg.f1 = self.scratch.k[STAGES - 1];
            seg.has_dense = false;
            seg.event = None;
            // Events: the earliest g_i crossing from >= 0 to < 0 within the step.
            let mut g1 = [0.0; MAX_EVENTS];
            let ng1 = sys.events(t1, &y1, &mut g1).min(self.scratch.ng);
            let mut first: Option<(f64, usize)> = None;
            for i in 0..ng1 {
                let g0 = self.scratch.g[i];
                if g0 >= 0.0 && g1[i] < 0.0 {
                    if !seg.has_dense {
                        self.dense_output(sys, seg);
                    }
                    let te = locate(sys, &seg.dense, i, t0, t1, g0, g1[i]);
                    if first.is_none_or(|(tf, _)| te < tf) {
                        first = Some((te, i));
                    }
                }
            }
            let factor = if err == 0.0 {
                6.0
            } else {
                (0.9 * inv_eighth_root(err)).clamp(1.0 / 3.0, 6.0)
            };
            self.h = if rejected {
                h * factor.min(1.0)
            } else {
                h * factor
            };
            match first {
                Some((te, i)) => {
                    self.stats.events += 1;
                    seg.t1 = te;
                    seg.event = Some(i);
                    if te < t1 {
                        seg.dense.eval(te, &mut seg.y1);
                        sys.rhs(te, &seg.y1, &mut seg.f1);
                        self.stats.rhs_evaluations += 1;
                    }
                    self.t = te;
                    self.y = seg.y1;
                    // k1 and the event functions are re-evaluated by `restart` once the
                    // caller has handled the event.
                    self.scratch.g_valid = false;
                }
                None => {
                    self.t = t1;
                    self.y = y1;
                    self.k1 = seg.f1;
                    self.scratch.g = g1;
                    self.scratch.ng = ng1;
                }
            }
            return Ok(());
        }
    }

    /// Build the dense output of `seg`, which must be the last segment this integrator made
    /// (its stage derivatives are kept until the next step or restart). For any other segment
    /// (a caller's bug) it leaves `seg` without one (`has_dense` false; `Segment::state_at`
    /// then interpolates its end points) instead of panicking.
    pub fn dense_output<S: System<N>>(&mut self, sys: &S, seg: &mut Segment<N>) {
        let sc = &mut self.scratch;
        if !(sc.k_h > 0.0 && sc.k_t0 == seg.t0) {
            return;
        }
        let (t, h, y) = (seg.t0, sc.k_h, seg.y0);
        let d = S::DYNAMIC;
        let mut yt = y;
        combine(&mut yt, &y, h, &sc.k, &A13, d);
        sys.rhs(t + C[13] * h, &yt, &mut sc.k[13]);
        combine(&mut yt, &y, h, &sc.k, &A14, d);
        sys.rhs(t + C[14] * h, &yt, &mut sc.k[14]);
        combine(&mut yt, &y, h, &sc.k, &A15, d);
        sys.rhs(t + C[15] * h, &yt, &mut sc.k[15]);
        self.stats.rhs_evaluations += 3;
        let k = &self.scratch.k;
        // the step's end, y0 + h sum b_j k_j (seg.y1 may be cut short at an event)
        let mut y1 = [0.0; N];
        combine(&mut y1, &y, h, k, &B, N);
        let zero = [0.0; N];
        let dense = &mut seg.dense;
        dense.t0 = t;
        dense.h = h;
        dense.y0 = y;
        for i in 0..N {
            let dy = y1[i] - y[i];
            let bspl = h * k[0][i] - dy;
            dense.r[0][i] = dy;
            dense.r[1][i] = bspl;
            dense.r[2][i] = dy - h * k[STAGES - 1][i] - bspl;
        }
        combine(&mut dense.r[3], &zero, h, k, &D0, N);
        combine(&mut dense.r[4], &zero, h, k, &D1, N);
        combine(&mut dense.r[5], &zero, h, k, &D2, N);
        combine(&mut dense.r[6], &zero, h, k, &D3, N);
        seg.has_dense = true;
    }

    /// One DOP853 step of size h from (t, y): fills the stage derivatives (the last one is
    /// f(t + h, y1)), writes y1 and returns the error norm.
    fn try_step<S: System<N>>(&mut self, sys: &S, h: f64, y1: &mut [f64; N]) -> f64 {
        // the stage loops with their length known to the compiler
        match sys.stage_components() {
            4 => self.try_step_with::<S, 4>(sys, h, y1),
            5 => self.try_step_with::<S, 5>(sys, h, y1),
            6 => self.try_step_with::<S, 6>(sys, h, y1),
            _ => self.try_step_with::<S, N>(sys, h, y1),
        }
    }

    /// [`Integrator::try_step`] with stages of `D` components.
    #[inline(always)]
    fn try_step_with<S: System<N>, const D: usize>(
        &mut self,
        sys: &S,
        h: f64,
        y1: &mut [f64; N],
    ) -> f64 {
        let t = self.t;
        let y = self.y;
        let d = D.min(N);
        let sc = &mut self.scratch;
        sc.k[0] = self.k1;
        sc.k_t0 = t;
        sc.k_h = h;
        let mut yt = y;
        macro_rules! stage {
            ($s:expr, $a:expr) => {{
                combine(&mut yt, &y, h, &sc.k, &$a, d);
                sys.rhs(t + C[$s] * h, &yt, &mut sc.k[$s]);
            }};
        }
        // stages 2 to 5 enter only later stages (the weights, the error estimate and the
        // dense output give them 0): their quadrature derivatives are never read
        macro_rules! inner_stage {
            ($s:expr, $a:expr) => {{
                combine(&mut yt, &y, h, &sc.k, &$a, d);
                sys.rhs_dynamic(t + C[$s] * h, &yt, &mut sc.k[$s]);
            }};
        }
        inner_stage!(1, A1);
        inner_stage!(2, A2);
        inner_stage!(3, A3);
        inner_stage!(4, A4);
        stage!(5, A5);
        stage!(6, A6);
        stage!(7, A7);
        stage!(8, A8);
        stage!(9, A9);
        stage!(10, A10);
        stage!(11, A11);
        // the weights and both error estimates use the same stages: one pass over them
        let (mut e5, mut e3) = ([0.0; N], [0.0; N]);
        weights_and_errors(y1, &mut e5, &mut e3, &y, h, &sc.k);
        sys.rhs(t + h, y1, &mut sc.k[12]);
        self.stats.rhs_evaluations += 12;
        let (mut n5, mut n3) = (0.0, 0.0);
        for i in 0..N {
            let inv = 1.0 / (self.atol[i] + self.rtol * y[i].abs().max(y1[i].abs()));
            let (a, b) = (e5[i] * inv, e3[i] * inv);
            n5 += a * a;
            n3 += b * b;
        }
        if n5 == 0.0 && n3 == 0.0 {
            return if y1.iter().all(|v| v.is_finite()) {
                0.0
            } else {
                f64::NAN
            };
        }
        h.abs() * n5 / ((n5 + 0.01 * n3) * N as f64).sqrt()
    }
}

/// Root of event function `i` in (a, b] with g(a) >= 0 > g(b), on the dense output (see
/// [`bracketed_root`]).
fn locate<const N: usize, S: System<N>>(
    sys: &S,
    dense: &Dense<N>,
    i: usize,
    a: f64,
    b: f64,
    ga: f64,
    gb: f64,
) -> f64 {
    let mut y = [0.0; N];
    bracketed_root(
        |t| {
            dense.eval_first(t, &mut y, S::DYNAMIC);
            sys.event(i, t, &y)
        },
        a,
        b,
        ga,
        gb,
    )
}

/// Root of `g` in (a, b] with g(a) >= 0 > g(b), by regula falsi with the Anderson–Björck
/// modification; every trial point keeps at least a quarter of the tolerance from the bracket's
/// ends, so the bracket closes once the secant has converged. Returns the right end of the final
/// bracket (where g < 0), within about 1e-13 s (relative to max(1, |t|)).
pub fn bracketed_root(
    mut g: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut ga: f64,
    mut gb: f64,
) -> f64 {
    let tol = 1e-13 * a.abs().max(1.0);
    let mut side = 0i8;
    for _ in 0..200 {
        if b - a <= tol {
            break;
        }
        let mut t = if ga - gb != 0.0 {
            b - gb * (b - a) / (gb - ga)
        } else {
            0.5 * (a + b)
        };
        if !t.is_finite() {
            t = 0.5 * (a + b);
        }
        let margin = 0.25 * tol;
        t = t.clamp(a + margin, b - margin);
        let gt = g(t);
        if gt >= 0.0 {
            // the root is in (t, b]: scale the retained end's value when it is kept twice
            if side == -1 {
                let m = 1.0 - gt / ga;
                gb *= if m > 0.0 { m } else { 0.5 };
            }
            a = t;
            ga = gt;
            side = -1;
        } else {
            if side == 1 {
                let m = 1.0 - gt / gb;
                ga *= if m > 0.0 { m } else { 0.5 };
            }
            b = t;
            gb = gt;
            side = 1;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator x'' = -x with an event at x = 0 (crossing downward) and the
    /// quadrature q' = x^2 (a component the right-hand side does not read).
    struct Osc;
    impl System<3> for Osc {
        const DYNAMIC: usize = 2;
        fn rhs(&self, _t: f64, y: &[f64; 3], dy: &mut [f64; 3]) {
            dy[0] = y[1];
            dy[1] = -y[0];
            dy[2] = y[0] * y[0];
        }
        fn events(&self, _t: f64, y: &[f64; 3], g: &mut [f64; MAX_EVENTS]) -> usize {
            g[0] = y[0];
            1
        }
    }

    /// The same oscillator without events.
    struct Free;
    impl System<3> for Free {
        const DYNAMIC: usize = 2;
        fn rhs(&self, t: f64, y: &[f64; 3], dy: &mut [f64; 3]) {
            Osc.rhs(t, y, dy)
        }
        fn events(&self, _t: f64, _y: &[f64; 3], _g: &mut [f64; MAX_EVENTS]) -> usize {
            0
        }
    }

    /// q(t) = int_0^t cos^2 = t/2 + sin(2t)/4
    fn q_exact(t: f64) -> f64 {
        0.5 * t + 0.25 * (2.0 * t).sin()
    }

    #[test]
    fn oscillator_is_accurate_and_the_event_is_located() {
        let mut it = Integrator::new(&Osc, 0.0, [1.0, 0.0, 0.0], 1e-10, [1e-12; 3], 1.0);
        let mut seg = Segment::EMPTY;
        loop {
            it.next_segment(&Osc, &mut seg).unwrap();
            if seg.event.is_some() {
                break;
            }
            assert!(
                !seg.has_dense,
                "no dense output is built for a step without event"
            );
        }
        let half_pi = std::f64::consts::FRAC_PI_2;
        assert!(seg.has_dense);
        assert!((seg.t1 - half_pi).abs() < 1e-9, "event at {}", seg.t1);
        assert!((seg.y1[1] + 1.0).abs() < 1e-9);
        assert!((seg.y1[2] - q_exact(half_pi)).abs() < 1e-9, "{}", seg.y1[2]);
        // f at the event is the right-hand side there
        let mut f = [0.0; 3];
        Osc.rhs(seg.t1, &seg.y1, &mut f);
        assert_eq!(f, seg.f1);
        // the dense output is accurate inside the segment, quadrature included
        for s in [0.1, 0.37, 0.5, 0.81, 0.99] {
            let tm = seg.t0 + s * (seg.t1 - seg.t0);
            let y = seg.state_at(tm);
            assert!((y[0] - tm.cos()).abs() < 1e-9, "{s}: {}", y[0] - tm.cos());
            assert!((y[1] + tm.sin()).abs() < 1e-9);
            assert!((y[2] - q_exact(tm)).abs() < 1e-9);
        }
    }

    #[test]
    fn a_dense_output_asked_for_later_is_accurate_and_ends_at_the_step_end() {
        let mut it = Integrator::new(&Free, 0.0, [1.0, 0.0, 0.0], 1e-10, [1e-12; 3], 1.0);
        let mut seg = Segment::EMPTY;
        for _ in 0..5 {
            it.next_segment(&Free, &mut seg).unwrap();
        }
        assert!(!seg.has_dense);
        it.dense_output(&Free, &mut seg);
        assert!(seg.has_dense);
        let mut end = [0.0; 3];
        seg.dense.eval(seg.t1, &mut end);
        for i in 0..3 {
            assert!(
                (end[i] - seg.y1[i]).abs() < 1e-14,
                "{i}: {end:?} vs {:?}",
                seg.y1
            );
        }
        for s in [0.2, 0.5, 0.9] {
            let tm = seg.t0 + s * (seg.t1 - seg.t0);
            let y = seg.state_at(tm);
            assert!((y[0] - tm.cos()).abs() < 1e-9);
            assert!((y[2] - q_exact(tm)).abs() < 1e-9);
        }
    }

    /// The dense output of an older step is refused without a panic (it is not built), and
    /// such a segment still reads: its end points exactly, the cubic Hermite interpolant in
    /// between (close to the solution, NaN-free).
    #[test]
    fn the_dense_output_of_an_older_step_is_refused() {
        let mut it = Integrator::new(&Free, 0.0, [1.0, 0.0, 0.0], 1e-10, [1e-12; 3], 1.0);
        let mut old = Segment::EMPTY;
        let mut seg = Segment::EMPTY;
        it.next_segment(&Free, &mut old).unwrap();
        it.next_segment(&Free, &mut seg).unwrap();
        it.dense_output(&Free, &mut old);
        assert!(!old.has_dense);
        assert_eq!(old.state_at(old.t0), old.y0);
        assert_eq!(old.state_at(old.t1), old.y1);
        assert_eq!(old.state_at(f64::NAN), old.y0);
        let tm = 0.5 * (old.t0 + old.t1);
        let y = old.state_at(tm);
        assert!((y[0] - tm.cos()).abs() < 1e-6, "{y:?}");
    }

    #[test]
    fn tighter_tolerance_means_more_steps_and_less_error() {
        let mut errs = vec![];
        let mut steps = vec![];
        for rtol in [1e-6, 1e-9] {
            let mut it = Integrator::new(&Free, 0.0, [1.0, 0.0, 0.0], rtol, [rtol; 3], 10.0);
            let mut seg = Segment::EMPTY;
            it.next_segment(&Free, &mut seg).unwrap();
            while seg.t1 < 10.0 {
                it.next_segment(&Free, &mut seg).unwrap();
            }
            it.dense_output(&Free, &mut seg);
            let y = seg.state_at(10.0);
            errs.push((y[0] - 10f64.cos()).abs().max((y[2] - q_exact(10.0)).abs()));
            steps.push(it.stats.accepted_steps);
        }
        assert!(errs[1] < errs[0] * 1e-2, "{errs:?}");
        assert!(steps[1] > steps[0]);
        assert!(errs[1] < 1e-7);
    }
}

#[cfg(test)]
mod method_tests {
    use super::*;

    #[test]
    fn the_step_factor_root_is_accurate_and_monotone() {
        let mut last = f64::INFINITY;
        for k in -400..=400 {
            let x = 10f64.powf(k as f64 / 20.0);
            let got = inv_eighth_root(x);
            let exact = x.powf(-0.125);
            assert!(
                ((got - exact) / exact).abs() < 1e-4,
                "{x}: {got} vs {exact}"
            );
            assert!(got <= last, "not monotone at {x}");
            last = got;
        }
        assert_eq!(inv_eighth_root(0.0), f64::INFINITY);
        assert!(inv_eighth_root(f64::NAN).is_nan());
    }

    #[test]
    fn the_weights_and_both_error_estimates_share_their_stages() {
        assert_eq!(B.len(), E5.len());
        assert_eq!(B.len(), E3.len());
        for m in 0..B.len() {
            assert_eq!(B[m].0, E5[m].0);
            assert_eq!(B[m].0, E3[m].0);
        }
        // order conditions of the tableau as stored: the weights sum to 1, the nodes are the
        // row sums, the error weights sum to 0
        let sum = |row: &[(usize, f64)]| row.iter().map(|&(_, a)| a).sum::<f64>();
        assert!((sum(&B) - 1.0).abs() < 1e-14);
        assert!(sum(&E5).abs() < 1e-14 && sum(&E3).abs() < 1e-12);
        let rows: [&[(usize, f64)]; 14] = [
            &A1, &A2, &A3, &A4, &A5, &A6, &A7, &A8, &A9, &A10, &A11, &A13, &A14, &A15,
        ];
        let nodes = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 14, 15];
        for (row, &s) in rows.iter().zip(&nodes) {
            assert!((sum(row) - C[s]).abs() < 1e-13, "stage {s}");
        }
    }
}
