"""Skid-steer vehicle dynamics (THESIS §1, eq. 3.57) coupled to two DC gear motors.

Frames and state
----------------
World frame: x east, y north, metres; heading θ counter-clockwise from +x, radians. Body frame:
origin at the drive-axle midpoint (the pose reference point), +x forward, +y left. The centre of
mass lies ``com_offset_m`` = a ahead of it on the body x axis. Kinematics of the reference
point: x' = v cos θ, y' = v sin θ, θ' = ω, with v the forward speed (m/s) and ω the yaw rate
(rad/s); the CoM then moves sideways at a ω, which is the thesis' no-slip constraint.

Wheels do not slip (the ``ideal`` profile): ωr = (v + L ω)/r, ωl = (v − L ω)/r (rad/s).
Eliminating the wheel torques between eq. 3.57 and the motor equations
(:mod:`hil_emulator.motor`, wheel-referred, one motor per side driving that side's wheels)
gives, with is = ir + il, id = ir − il, Es = Er + El, Ed = Er − El::

    La is' = Es − Ra is − 2 k v / r
    M  v'  = k is / r − 2 B v / r²        + m a ω²        M = m + 2 Ja / r²
    La id' = Ed − Ra id − 2 k L ω / r
    I  ω'  = L k id / r − 2 B L² ω / r²   − m a ω v       I = m a² + Ic + 2 Ja L² / r²

A consequence of a > 0 worth knowing: when spinning, the term m a ω² pushes the axle forward
(the CoM ahead of it is flung outward and only the motors' back-EMF holds it), so with ±12 V the
reference point runs at ≈0.6 m/s on a circle of ≈0.17 m radius while θ' ≈ 3.7 rad/s. The
vehicle still turns on the spot, about a world-fixed centre (the instantaneous centre of
rotation), which is what the spin-in-place test checks; with a = 0 the axle midpoint itself
stays put.

Skid-steer slip (the ``field`` profile, :class:`~hil_emulator.realism.SlipParams`)
-----------------------------------------------------------------------------------
Kinematic: the equations above still drive the treads, v and ω being the speed and the yaw rate
the wheels would give without slip (so the wheels turn as ωr, ωl above and the encoders count
them), but the body turns at ω/χ (χ ≥ 1 the ICR expansion factor) and slides sideways at
v_y = −k v ω/χ (body frame, outward in a curve). The dynamics are not changed by the slip
(departure: a skidding vehicle needs more torque to turn; the motors here do not feel it).
With χ = 1, k = 0 the pose is the no-slip one, bit for bit.

Integration
-----------
The two 2×2 linear blocks (sum: is, v; difference: id, ω) are discretised exactly for a held
input (zero-order hold in closed form, :func:`zoh_2x2`, once per step size and cached); the
small nonlinear a-terms (m a ω², −m a ω v) enter as a force/torque held over the step,
extrapolated to mid-step from the last two steps (second-order Adams–Bashforth), and the
pose is advanced along the arc using the step-mean v and ω. Default step ``step_s`` = 2 ms: the
linear part is exact for any step, so the step is not bound by the electrical time constant
La/Ra ≈ 7 ms for stability; it is chosen at ≈ La/Ra / 3.5 so that a command change takes effect
within 2 ms (a tenth of a 50 Hz servo frame) and the current transient after it is resolved in
the trace. Against a fine reference integration (:meth:`Vehicle.derivatives` with
``scipy.integrate.solve_ivp``, DOP853, rtol 1e-10) the position error over 7 s of mixed
commands is ≈ 0.01 mm at 2 ms and ≈ 0.2 mm at 10 ms (see
tests/emulator/test_drive.py). The hot loop is scalar pure Python: numpy's per-call overhead
would exceed the arithmetic of a 2×2 block.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hil_emulator.motor import MotorParams
from hil_emulator.params import check, param

_DISCRETISATION_CACHE_SIZE = 4096  # one per µs of partial step: all of them fit


@dataclass(frozen=True)
class VehicleParams:
    """Rigid-body and geometry parameters (THESIS §1 unless stated)."""

    wheel_radius_m: float = param(0.06, 0.01, 0.5, "m", "wheel radius r")
    half_track_m: float = param(0.20, 0.02, 2.0, "m", "L, wheel plane to axis of symmetry")
    mass_kg: float = param(5.0, 0.1, 500.0, "kg", "m, with wheels and motors")
    com_offset_m: float = param(0.10, 0.0, 1.0, "m", "a, centre of mass ahead of the drive axle")
    inertia_kgm2: float = param(0.0427, 1e-4, 100.0, "kg m²", "Ic, yaw inertia about the CoM")
    footprint_length_m: float = param(
        0.25, 0.05, 3.0, "m", "footprint along body x (body length; the wheels fit under it)"
    )
    footprint_width_m: float = param(
        0.45, 0.05, 3.0, "m", "footprint along body y: track 2L = 0.40 plus a 0.05 m wheel"
    )
    footprint_offset_m: float = param(
        0.0, -1.0, 1.0, "m", "footprint centre ahead of the drive-axle midpoint"
    )
    step_s: float = param(0.002, 1e-4, 0.02, "s", "fixed integration step")

    def __post_init__(self) -> None:
        check(self)


# The ch. 8 robot's body (THESIS §5, appendix): 25 cm long, 20 cm wide, 5 kg with everything.
_LAB_BODY_LENGTH_M = 0.25
_LAB_BODY_WIDTH_M = 0.20
_LAB_MASS_KG = 5.0
_WHEEL_WIDTH_M = 0.05  # not in the thesis; the width the ch. 3 footprint already allows

DEFAULT_VEHICLE_PROFILE = "ch3"

VEHICLE_PROFILES: dict[str, VehicleParams] = {
    # Table 3.1 as it stands, for chapters 3-7: L = 0.20 m, so a 0.40 m track under a 0.25 m
    # body and a 0.25 m x 0.45 m footprint (docs/DEVIATIONS.md §1.2).
    "ch3": VehicleParams(),
    # The robot of ch. 8 as the appendix describes it (docs/DEVIATIONS.md §1.8): the wheel
    # planes at the sides of the 20 cm body (L = 0.10 m), the 0.05 m wheels half outside it, so
    # the footprint is 2L + 0.05 = 0.25 m wide and the body's 0.25 m long, centred on the drive
    # axle (the rangers sit at its front corners, as in ch3); r, m and a as Table 3.1 and the
    # text; Ic by the thesis' own formula for a uniform box, m (l² + w²) / 12.
    "lab": VehicleParams(
        half_track_m=0.5 * _LAB_BODY_WIDTH_M,
        mass_kg=_LAB_MASS_KG,
        inertia_kgm2=_LAB_MASS_KG * (_LAB_BODY_LENGTH_M**2 + _LAB_BODY_WIDTH_M**2) / 12.0,
        footprint_length_m=_LAB_BODY_LENGTH_M,
        footprint_width_m=_LAB_BODY_WIDTH_M + _WHEEL_WIDTH_M,
    ),
}
"""Named vehicle parameter sets a scenario selects with ``[vehicle] profile = NAME``; its own
``[vehicle]`` keys then override the profile's values (hil_emulator/SCENARIOS.md)."""


def zoh_2x2(a: np.ndarray, b: np.ndarray, h: float) -> tuple[float, ...]:
    """Exact ZOH discretisation of x' = A x + B u over ``h`` seconds for a 2×2 A (invertible)
    and 2×2 B; returns Ad = e^(A h) and Bd = A⁻¹ (Ad − I) B, row-major.

    Closed form (Cayley–Hamilton): with s = tr A / 2 and N = A − s I, N² = q I where
    q = s² − det A, so e^(A h) = e^(s h) (c I + σ N) with c = cosh(√q h), σ = sinh(√q h)/√q
    (cos and sin of √−q h when q < 0). Equal to ``scipy.linalg.expm`` of the augmented matrix
    to rounding, at a few microseconds instead of a Padé evaluation per new step size.
    """
    (a11, a12), (a21, a22) = (float(v) for v in a[0]), (float(v) for v in a[1])
    s = 0.5 * (a11 + a22)
    det = a11 * a22 - a12 * a21
    q = s * s - det
    if q > 0.0:
        root = math.sqrt(q)
        c, sigma = math.cosh(root * h), math.sinh(root * h) / root
    elif q < 0.0:
        root = math.sqrt(-q)
        c, sigma = math.cos(root * h), math.sin(root * h) / root
    else:
        c, sigma = 1.0, h
    g = math.exp(s * h)
    e11, e12 = g * (c + sigma * (a11 - s)), g * sigma * a12
    e21, e22 = g * sigma * a21, g * (c + sigma * (a22 - s))
    # Φ = A⁻¹ (e^(A h) − I), A⁻¹ = adj(A) / det
    m11, m12, m21, m22 = e11 - 1.0, e12, e21, e22 - 1.0
    p11, p12 = (a22 * m11 - a12 * m21) / det, (a22 * m12 - a12 * m22) / det
    p21, p22 = (a11 * m21 - a21 * m11) / det, (a11 * m22 - a21 * m12) / det
    (b11, b12), (b21, b22) = (float(v) for v in b[0]), (float(v) for v in b[1])
    return (e11, e12, e21, e22,
            p11 * b11 + p12 * b21, p11 * b12 + p12 * b22,
            p21 * b11 + p22 * b21, p21 * b12 + p22 * b22)


class Vehicle:
    """State of the vehicle and its two motors; advanced in fixed steps.

    Public state (SI): ``x``, ``y`` (m, world), ``theta`` (rad, unwrapped: it accumulates whole
    turns, see :attr:`heading`), ``v`` (m/s), ``omega`` (rad/s), ``distance`` (∫v dt, m), motor
    voltages ``e_left``/``e_right`` (V) and the current sum/difference ``i_sum``/``i_diff`` (A).
    """

    def __init__(
        self, params: VehicleParams, motor: MotorParams, x: float, y: float, theta: float,
        expansion_factor: float = 1.0, lateral_slip_s: float = 0.0,
    ) -> None:
        """``expansion_factor`` χ ≥ 1 and ``lateral_slip_s`` k ≥ 0 (s): skid-steer slip (see
        the module docstring); the defaults are no slip."""
        self.params = params
        self.motor = motor
        self.expansion_factor = expansion_factor
        self.lateral_slip_s = lateral_slip_s
        self.x, self.y, self.theta = x, y, theta
        self.theta0 = theta
        self.v = self.omega = self.i_sum = self.i_diff = self.distance = 0.0
        self.e_left = self.e_right = 0.0
        self._f_prev = self._g_prev = 0.0  # a-terms at the previous step, N and N m
        p, mo = params, motor
        r, half, k = p.wheel_radius_m, p.half_track_m, mo.k
        ra, la, bv, ja = mo.resistance_ohm, mo.inductance_h, mo.viscous_nms, mo.inertia_kgm2
        self.mass_eff = p.mass_kg + 2.0 * ja / r**2
        self.inertia_eff = (
            p.mass_kg * p.com_offset_m**2 + p.inertia_kgm2 + 2.0 * ja * half**2 / r**2
        )
        self._ma = p.mass_kg * p.com_offset_m
        m_eff, i_eff = self.mass_eff, self.inertia_eff
        self._sum_a = np.array(
            [[-ra / la, -2.0 * k / (r * la)], [k / (r * m_eff), -2.0 * bv / (r * r * m_eff)]]
        )
        self._sum_b = np.array([[1.0 / la, 0.0], [0.0, 1.0 / self.mass_eff]])
        self._diff_a = np.array(
            [
                [-ra / la, -2.0 * k * half / (r * la)],
                [half * k / (r * i_eff), -2.0 * bv * half**2 / (r * r * i_eff)],
            ]
        )
        self._diff_b = np.array([[1.0 / la, 0.0], [0.0, 1.0 / self.inertia_eff]])
        self._cache: dict[int, tuple[tuple[float, ...], tuple[float, ...]]] = {}
        self._full_step = self._discretisation(params.step_s)  # the one nearly every run uses

    # -- derived outputs -------------------------------------------------------------------
    @property
    def heading(self) -> float:
        """θ wrapped to (−π, π], radians."""
        return math.atan2(math.sin(self.theta), math.cos(self.theta))

    @property
    def wheel_speeds(self) -> tuple[float, float]:
        """(left, right) wheel speeds, rad/s, positive forward."""
        r, half = self.params.wheel_radius_m, self.params.half_track_m
        return (self.v - half * self.omega) / r, (self.v + half * self.omega) / r

    @property
    def currents(self) -> tuple[float, float]:
        """(left, right) armature currents, A."""
        return 0.5 * (self.i_sum - self.i_diff), 0.5 * (self.i_sum + self.i_diff)

    @property
    def wheel_angles(self) -> tuple[float, float]:
        """(left, right) total wheel rotation since the start, rad."""
        r, half = self.params.wheel_radius_m, self.params.half_track_m
        turned = half * (self.expansion_factor * (self.theta - self.theta0))
        return (self.distance - turned) / r, (self.distance + turned) / r

    @property
    def yaw_rate(self) -> float:
        """Body yaw rate θ', rad/s (ω/χ: below the treads' ω when the wheels skid)."""
        return self.omega / self.expansion_factor

    def set_voltages(self, left_v: float, right_v: float) -> None:
        """Motor terminal voltages (V), held until changed; positive drives that side forward."""
        self.e_left, self.e_right = left_v, right_v

    # -- integration -------------------------------------------------------------------------
    def _discretisation(self, h: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
        key = round(h * 1e9)
        found = self._cache.get(key)
        if found is None:
            if len(self._cache) >= _DISCRETISATION_CACHE_SIZE:
                self._cache.clear()
            found = (zoh_2x2(self._sum_a, self._sum_b, h), zoh_2x2(self._diff_a, self._diff_b, h))
            self._cache[key] = found
        return found

    def run(self, n: int, h: float | None = None) -> None:
        """Advance ``n`` steps of ``h`` seconds (default ``params.step_s``) at held voltages."""
        if h is None:
            h, found = self.params.step_s, self._full_step
        else:
            found = self._discretisation(h)
        (sa, sb, sc, sd, se, sf, sg, sh), (da, db, dc, dd, de, df, dg, dh) = found
        es, ed = self.e_right + self.e_left, self.e_right - self.e_left
        # Voltage contributions are constant over the run.
        s_e1, s_e2, d_e1, d_e2 = se * es, sg * es, de * ed, dg * ed
        ma, half_h = self._ma, 0.5 * h
        i_s, v, i_d, w = self.i_sum, self.v, self.i_diff, self.omega
        x, y, th, dist = self.x, self.y, self.theta, self.distance
        cos, sin = math.cos, math.sin
        turn_share = 1.0 / self.expansion_factor
        lateral = -self.lateral_slip_s / h  # sideways step per (forward step × turn step)
        f_prev, g_prev = self._f_prev, self._g_prev
        for _ in range(n):
            f_now = ma * w * w
            g_now = -ma * w * v
            # Adams-Bashforth 2: the a-terms extrapolated to the middle of the step.
            f = 1.5 * f_now - 0.5 * f_prev
            g = 1.5 * g_now - 0.5 * g_prev
            f_prev, g_prev = f_now, g_now
            i_s, v_new = sa * i_s + sb * v + s_e1 + sf * f, sc * i_s + sd * v + s_e2 + sh * f
            i_d, w_new = da * i_d + db * w + d_e1 + df * g, dc * i_d + dd * w + d_e2 + dh * g
            ds = (v + v_new) * half_h
            dth = (w + w_new) * half_h * turn_share
            dl = lateral * ds * dth
            mid = th + 0.5 * dth
            c, s = cos(mid), sin(mid)
            x += ds * c - dl * s
            y += ds * s + dl * c
            th += dth
            dist += ds
            v, w = v_new, w_new
        self.i_sum, self.v, self.i_diff, self.omega = i_s, v, i_d, w
        self._f_prev, self._g_prev = f_prev, g_prev
        self.x, self.y, self.theta, self.distance = x, y, th, dist

    # -- reference model -----------------------------------------------------------------------
    def state_vector(self) -> list[float]:
        """[i_left, i_right, v, ω, x, y, θ] for :meth:`derivatives`."""
        il, ir = self.currents
        return [il, ir, self.v, self.omega, self.x, self.y, self.theta]

    def reference_step(self, state: list[float], e_left: float, e_right: float,
                       duration_s: float, rtol: float = 1e-10, atol: float = 1e-12) -> list[float]:
        """``state`` after ``duration_s`` at held voltages (V), by scipy's DOP853 on
        :meth:`derivatives`: the fine reference the fixed-step scheme is checked against."""
        from scipy.integrate import solve_ivp  # only the tests and benchmarks need it

        sol = solve_ivp(lambda _t, s: self.derivatives(s, e_left, e_right), (0.0, duration_s),
                        state, method="DOP853", rtol=rtol, atol=atol)
        return list(sol.y[:, -1])

    def derivatives(self, state: list[float], e_left: float, e_right: float) -> list[float]:
        """Full nonlinear model, per-motor form, for a reference integrator (solve_ivp).

        ``state`` as :meth:`state_vector`; returns its time derivative at voltages (V).
        """
        il, ir, v, w, _x, _y, th = state
        p, mo = self.params, self.motor
        r, half = p.wheel_radius_m, p.half_track_m
        wl, wr = (v - half * w) / r, (v + half * w) / r
        tl, tr = mo.drive_torque(il, wl), mo.drive_torque(ir, wr)
        dv = ((tl + tr) / r + self._ma * w * w) / self.mass_eff
        dw = (half * (tr - tl) / r - self._ma * w * v) / self.inertia_eff
        return [
            mo.current_rate(e_left, il, wl),
            mo.current_rate(e_right, ir, wr),
            dv,
            dw,
            v * math.cos(th),
            v * math.sin(th),
            w,
        ]
