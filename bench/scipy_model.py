"""The arrest model of docs/MODEL.md written directly in SciPy, as an engineer would.

Four states (x, v, p, w), `solve_ivp` with terminal event functions for every stick/slip and
stop/release switch, the integration restarted after each event in the new mode. The rope's
"only pulls, bounded damping" law and slack rope are written inside the right-hand side
(max/clip), not as events, which is how one writes it in a script. Braking phase only: the
impact happens at t = 0 (start position 0, the default scenario), as in the paper's study.

Not used by the FMU; bench/compare.py times it against the FMU and the native library.
"""

import math
from dataclasses import dataclass, replace

from scipy.integrate import solve_ivp


@dataclass(frozen=True)
class Params:
    """docs/MODEL.md's default scenario (SI units, angle in degrees)."""

    mass: float = 3000.0
    initial_velocity: float = 5.0
    shaft_angle_deg: float = 20.0
    travel_resistance: float = 0.015
    gravity: float = 9.81
    door_mass: float = 200.0
    absorber_count: int = 2
    roller_radius: float = 0.20
    roller_inertia: float = 3.0
    friction_surfaces: int = 4
    friction_coefficient: float = 0.30
    static_friction_ratio: float = 1.2
    friction_radius: float = 0.10
    spring_preload: float = 23_700.0
    rope_preload: float = 1000.0
    rope_axial_stiffness: float = 12.75e6
    rope_free_length: float = 15.0
    rope_damping: float = 2000.0
    rope_linear_density: float = 1.2
    rope_reserve: float = 20.0
    rope_breaking_force: float = 180_000.0

    def with_(self, **kw):
        return replace(self, **kw)


STUCK = 0  # roller / car held by static friction


def simulate(par: Params, rtol: float, atol: float | None = None, method: str = "RK45", t_end: float = 10.0):
    """One arrest from the impact at t = 0 to t_end.

    Returns braking distance (largest x), peak rope force (largest T at the solver's steps and
    events), arrest time (first stop of the car), number of right-hand-side evaluations, steps
    and events.
    """
    if atol is None:
        atol = rtol  # metres and m/s, as the FMU does for its kinematic states
    N = float(par.absorber_count)
    M = par.mass + par.door_mass
    a = math.radians(par.shaft_angle_deg)
    g_sin = par.gravity * math.sin(a)
    g_cos = par.gravity * math.cos(a)
    drive = M * g_sin
    track = par.travel_resistance * M * g_cos  # Coulomb track resistance magnitude
    Fk = par.friction_surfaces * par.friction_coefficient * par.spring_preload * par.friction_radius / par.roller_radius
    Fs = par.static_friction_ratio * Fk
    Jr = par.roller_inertia / par.roller_radius**2
    EA, l0, c, rho = par.rope_axial_stiffness, par.rope_free_length, par.rope_damping, par.rope_linear_density
    e0 = par.rope_preload * l0 / EA

    # discrete state
    mode = {"car": +1, "roller": STUCK, "broken": False, "exhausted": False}

    def tension(x, v, p, w):
        if mode["broken"]:
            return 0.0
        fc = EA / (l0 + p) * (x - p + e0)
        if fc <= 0.0:
            return 0.0  # slack: the rope only pulls
        return fc + min(max(c * (v - w), -fc), fc)  # damping bounded so that 0 <= T <= 2 fc

    def accel(x, v, p, w, car, roller):
        """(v', w') and the rope tension in the given mode."""
        T = tension(x, v, p, w)
        mr = 0.0 if mode["broken"] else rho * (l0 + p)
        mc = M + N * mr / 3.0
        mcr = N * mr / 6.0
        mw = N * (Jr + mr / 3.0)
        f1 = drive - (track * car if car != STUCK else 0.0) - N * T
        f2 = N * (T - Fk)
        if car != STUCK and roller != STUCK:
            det = mc * mw - mcr * mcr
            return (mw * f1 - mcr * f2) / det, (mc * f2 - mcr * f1) / det, T
        if car != STUCK:
            return f1 / mc, 0.0, T
        if roller != STUCK:
            return 0.0, f2 / mw, T
        return 0.0, 0.0, T

    def rhs(t, y):
        x, v, p, w = y
        car, roller = mode["car"], mode["roller"]
        dv, dw, _ = accel(x, v, p, w, car, roller)
        return [v if car != STUCK else 0.0, dv, w if roller != STUCK else 0.0, dw]

    def holding_force(y):
        """Force one stuck roller must hold: T - (m_r / 6) v'."""
        x, v, p, w = y
        dv, _, T = accel(x, v, p, 0.0, mode["car"], STUCK)
        mr = 0.0 if mode["broken"] else rho * (l0 + p)
        return T - mr / 6.0 * dv

    def car_force(y):
        """Force the track must hold on a car at rest (without track resistance)."""
        x, v, p, w = y
        _, dw, T = accel(x, 0.0, p, w, STUCK, mode["roller"])
        mr = 0.0 if mode["broken"] else rho * (l0 + p)
        return drive - N * T - N * mr / 6.0 * dw

    # event functions: >= 0 while the mode holds, terminal, crossing downward
    def ev_car_stop(t, y):
        return mode["car"] * y[1] if mode["car"] != STUCK else 1.0

    def ev_car_release(t, y):
        return track - abs(car_force(y)) if mode["car"] == STUCK else 1.0

    def ev_roller_stop(t, y):
        return y[3] if mode["roller"] != STUCK else 1.0

    def ev_break_away(t, y):
        return Fs - holding_force(y) if mode["roller"] == STUCK and not mode["exhausted"] else 1.0

    def ev_rope_break(t, y):
        return par.rope_breaking_force - tension(*y) if not mode["broken"] else 1.0

    def ev_reserve(t, y):
        return par.rope_reserve - y[2] if mode["roller"] != STUCK else 1.0

    events = [ev_car_stop, ev_car_release, ev_roller_stop, ev_break_away, ev_rope_break, ev_reserve]
    for e in events:
        e.terminal = True
        e.direction = -1

    # impact at t = 0: plastic, momentum kept; roller stuck, rope at its pretension
    v1 = par.mass * par.initial_velocity / M
    t, y = 0.0, [0.0, v1, 0.0, 0.0]
    x_max, T_max = 0.0, tension(*y)
    arrest_time = 0.0
    nfev = steps = n_events = 0
    while t < t_end:
        sol = solve_ivp(rhs, (t, t_end), y, method=method, rtol=rtol, atol=atol, events=events)
        nfev += sol.nfev
        steps += len(sol.t) - 1
        x_max = max(x_max, float(sol.y[0].max()))
        T_max = max(T_max, max(tension(*sol.y[:, k]) for k in range(sol.y.shape[1])))
        if sol.status != 1:  # reached t_end
            break
        which = next(i for i, te in enumerate(sol.t_events) if len(te))
        t = float(sol.t_events[which][0])
        y = [float(q) for q in sol.y_events[which][0]]
        n_events += 1
        x_max = max(x_max, y[0])
        fn = events[which]
        if fn is ev_car_stop:
            y[1] = 0.0
            if arrest_time == 0.0:
                arrest_time = t
            mode["car"] = STUCK
            F = car_force(y)
            if abs(F) > track:
                mode["car"] = 1 if F > 0 else -1
        elif fn is ev_car_release:
            mode["car"] = 1 if car_force(y) > 0 else -1
        elif fn is ev_roller_stop:
            y[3] = 0.0
            if holding_force(y) <= Fs:
                mode["roller"] = STUCK
        elif fn is ev_break_away:
            mode["roller"] = 1
        elif fn is ev_rope_break:
            mode["broken"] = True
        elif fn is ev_reserve:
            y[3] = 0.0
            mode["roller"] = STUCK
            mode["exhausted"] = True
        if n_events > 10_000:
            raise RuntimeError(f"event loop at t = {t}")
    return {
        "braking_distance": x_max,
        "peak_rope_force": T_max,
        "arrest_time": arrest_time,
        "nfev": nfev,
        "steps": steps,
        "events": n_events,
        "arrested": mode["car"] == STUCK and mode["roller"] == STUCK,
    }


if __name__ == "__main__":
    r = simulate(Params(), 1e-8)
    print(r)
