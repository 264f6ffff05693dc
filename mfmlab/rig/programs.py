"""The rig's servo geometry and precession programs 1 and 2 (thesis section 9.2.2, Appendix E).

The same numbers are compiled into the firmware (``firmware/src/rig.h``); the conformance tests
check both against these functions.

* Servo pulse: 1000-2000 us, linear in the servo angle over +-2.7 rad, 1500 us at neutral.
* Linkage: the gimbal precesses at 2.87 rad/s when the servo turns at 6.43 rad/s (section 9.2.2),
  so ``gimbal angle = GEAR_RATIO * servo angle``.
* Program 1: hold the start angle 0.5 s, then one 0.8 s sweep at 6.43 rad/s (-2.572 -> +2.572 rad
  at the servo), then hold the end angle.
* Program 2: wait 2 s at -1.286 rad, sweep 0.4 s to +1.286 rad, wait 2 s, sweep 0.4 s back;
  repeated (period 4.8 s) until stopped.
The firmware updates the angle once per 20 ms servo frame, so its profile is this one sampled
at t = 0, 0.02, 0.04, ... s after RUN.
"""
from __future__ import annotations

import numpy as np

from mfmlab.control import PRECESSION_RATE, SERVO_RATE  # rad/s, servo slew and gimbal precession (thesis 9.2.2)

__all__ = [
    "SERVO_RATE", "PRECESSION_RATE", "GEAR_RATIO", "SERVO_LIMIT", "FRAME_PERIOD",
    "P1_HOLD", "P1_SWEEP", "P2_WAIT", "P2_SWEEP", "P2_PERIOD",
    "pulse_width_us", "angle_from_pulse", "program_angle", "program_rate", "gimbal_angle",
    "gyroscopic_roll_moment",
]

GEAR_RATIO = PRECESSION_RATE / SERVO_RATE  # gimbal angle per servo angle (-)
SERVO_LIMIT = 2.7        # rad, servo angle at 1000 / 2000 us
FRAME_PERIOD = 0.020     # s, 50 Hz servo frame
P1_HOLD = 0.5            # s, program 1 settles at its start angle
P1_SWEEP = 0.8           # s, program 1 sweep (thesis 9.2.2)
P2_WAIT = 2.0            # s, program 2 wait (thesis 9.2.2)
P2_SWEEP = 0.4           # s, program 2 sweep (thesis 9.2.2)
P2_PERIOD = 2 * (P2_WAIT + P2_SWEEP)  # s
_P1_START = -SERVO_RATE * P1_SWEEP / 2  # rad
_P2_LOW = -SERVO_RATE * P2_SWEEP / 2    # rad


def pulse_width_us(angle):
    """Servo pulse width (us) for a servo ``angle`` (rad): 1500 + 500 * angle / 2.7.

    Raises ``ValueError`` when the angle is outside +-2.7 rad (the firmware answers ``ERR RANGE``).
    """
    a = np.asarray(angle, dtype=float)
    if np.any(np.abs(a) > SERVO_LIMIT + 1e-9):
        raise ValueError(f"angle {angle!r} rad is outside the servo range +-{SERVO_LIMIT} rad")
    out = 1500.0 + 500.0 * a / SERVO_LIMIT  # us
    return float(out) if out.ndim == 0 else out


def angle_from_pulse(width_us):
    """Servo angle (rad) from a pulse width (us); the inverse of :func:`pulse_width_us`."""
    out = (np.asarray(width_us, dtype=float) - 1500.0) / 500.0 * SERVO_LIMIT
    return float(out) if out.ndim == 0 else out


def program_angle(program: int, t):
    """Servo angle (rad) of ``program`` 1 or 2 at time ``t`` (s) after RUN (exact, unsampled).

    Raises ``ValueError`` for another program number.
    """
    t = np.asarray(t, dtype=float)
    if program == 1:
        u = np.clip(t - P1_HOLD, 0.0, P1_SWEEP)
        out = _P1_START + SERVO_RATE * u  # angle = start + 6.43 rad/s * time in sweep
    elif program == 2:
        u = np.mod(t, P2_PERIOD)
        up = np.clip(u - P2_WAIT, 0.0, P2_SWEEP)
        down = np.clip(u - (2 * P2_WAIT + P2_SWEEP), 0.0, P2_SWEEP)
        out = _P2_LOW + SERVO_RATE * (up - down)
    else:
        raise ValueError(f"program={program!r}: the rig has programs 1 and 2")
    return float(out) if out.ndim == 0 else out


def program_rate(program: int, t):
    """Servo angular velocity (rad/s) of ``program`` at ``t`` (s): +-6.43 rad/s in a sweep, else 0."""
    t = np.asarray(t, dtype=float)
    if program == 1:
        out = np.where((t >= P1_HOLD) & (t < P1_HOLD + P1_SWEEP), SERVO_RATE, 0.0)
    elif program == 2:
        u = np.mod(t, P2_PERIOD)
        out = np.where((u >= P2_WAIT) & (u < P2_WAIT + P2_SWEEP), SERVO_RATE, 0.0)
        out = np.where((u >= 2 * P2_WAIT + P2_SWEEP), -SERVO_RATE, out)
    else:
        raise ValueError(f"program={program!r}: the rig has programs 1 and 2")
    return float(out) if out.ndim == 0 else out


def gimbal_angle(servo_angle):
    """Gimbal (precession) angle (rad) for a servo angle (rad): the 2.87/6.43 linkage."""
    return np.asarray(servo_angle, dtype=float) * GEAR_RATIO


def gyroscopic_roll_moment(servo_angle, servo_rate, *, rotor_axial_inertia: float,  # kg m^2
                           rotor_speed: float):  # rad/s
    """Roll moment (N m) the two mirrored gyros put on the barge for a servo angle/rate (rad, rad/s).

    With the rotor spin momentum h = J3 * psi_dot and the gimbal angle phi = GEAR_RATIO * servo
    angle, the roll component of the gyros' momentum is 2 h sin(phi) (gyro 2 mirrors gyro 1,
    docs/conventions.md), so the moment on the barge is its negative rate of change,
    M1 = -2 h cos(phi) phi_dot (the gyroscopic term of eqs 100-102 about e1).
    """
    phi = GEAR_RATIO * np.asarray(servo_angle, dtype=float)
    phi_dot = GEAR_RATIO * np.asarray(servo_rate, dtype=float)
    h = rotor_axial_inertia * rotor_speed  # kg m^2/s
    out = -2.0 * h * np.cos(phi) * phi_dot  # M1 = -2 h cos(phi) phi_dot
    return float(out) if out.ndim == 0 else out
