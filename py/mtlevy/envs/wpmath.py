"""Reward building blocks on the device (Warp), after dm_control's `tolerance` as Meta-World uses it.

`tolerance(x, bounds=(lo, hi), margin, sigmoid)` is 1 inside [lo, hi] and falls off with the
distance d to the nearest bound, scaled by `margin`, to 0.1 at d == margin. A zero margin makes
it a step. Meta-World's v2 rewards use two fall-offs: "long_tail" 1 / ((3 d)^2 + 1) and
"gaussian" exp(-(d s)^2 / 2) with s = sqrt(-2 ln 0.1).
"""

from __future__ import annotations

import warp as wp

_LONG_TAIL_SCALE = 3.0  # sqrt(1 / 0.1 - 1)
_GAUSSIAN_SCALE = 2.1459660262893472  # sqrt(-2 ln 0.1)


@wp.func
def _outside(x: float, lo: float, hi: float, margin: float) -> float:
    # distance past the nearest bound, in units of the margin
    return wp.where(x < lo, lo - x, x - hi) / margin


@wp.func
def tol_long_tail(x: float, lo: float, hi: float, margin: float) -> float:
    if x >= lo and x <= hi:
        return 1.0
    if margin <= 0.0:
        return 0.0
    s = _outside(x, lo, hi, margin) * _LONG_TAIL_SCALE
    return 1.0 / (s * s + 1.0)


@wp.func
def tol_gaussian(x: float, lo: float, hi: float, margin: float) -> float:
    if x >= lo and x <= hi:
        return 1.0
    if margin <= 0.0:
        return 0.0
    s = _outside(x, lo, hi, margin) * _GAUSSIAN_SCALE
    return wp.exp(-0.5 * s * s)


@wp.func
def hamacher(a: float, b: float) -> float:
    """Hamacher t-norm a b / (a + b - a b), 0 when both are 0."""
    den = a + b - a * b
    if den > 0.0:
        return a * b / den
    return 0.0


@wp.func
def _in_range(a: float, b: float, c: float) -> bool:
    if c >= b:
        return b <= a and a <= c
    return c <= a and a <= b


@wp.func
def rect_prism_tolerance(curr: wp.vec3, zero: wp.vec3, one: wp.vec3) -> float:
    """Inside the box spanned by `zero`..`one`: product of the normalised coordinates; else 1."""
    if _in_range(curr[0], zero[0], one[0]) and _in_range(curr[1], zero[1], one[1]):
        if _in_range(curr[2], zero[2], one[2]):
            d = one - zero
            return (curr[0] - zero[0]) / d[0] * (curr[1] - zero[1]) / d[1] * (curr[2] - zero[2]) / d[2]
    return 1.0


@wp.func
def row3(a: wp.array2d[float], i: int, j: int) -> wp.vec3:
    return wp.vec3(a[i, j], a[i, j + 1], a[i, j + 2])


@wp.func
def clamp01(x: float) -> float:
    return wp.min(wp.max(x, 0.0), 1.0)


DENSITY_LOW, DENSITY_MEDIUM, DENSITY_HIGH = 0, 1, 2  # _gripper_caging_reward's density flags


@wp.func
def gripper_caging_reward(
    grip: float,
    obj: wp.vec3,
    obj_init: wp.vec3,
    tcp: wp.vec3,
    init_tcp: wp.vec3,
    lpad_y: float,
    rpad_y: float,
    obj_radius: float,
    pad_success_thresh: float,
    object_reach_radius: float,
    xz_thresh: float,
    desired_gripper_effort: float,
    density: int,
) -> float:
    """SawyerXYZEnv._gripper_caging_reward (density: DENSITY_LOW, _MEDIUM or _HIGH).

    The y part rewards each finger pad sitting between the object's radius and the success
    threshold from the object, with a margin that grows as the object leaves its start; the
    xz part rewards the tool centre point over the object; closing the gripper only counts
    once the object is caged. High density averages that with the caging alone, medium density
    with reaching the object.
    """
    l_to_obj = wp.abs(lpad_y - obj[1])
    r_to_obj = wp.abs(rpad_y - obj[1])
    l_margin = wp.abs(wp.abs(lpad_y - obj_init[1]) - pad_success_thresh)
    r_margin = wp.abs(wp.abs(rpad_y - obj_init[1]) - pad_success_thresh)
    cage_l = tol_long_tail(l_to_obj, obj_radius, pad_success_thresh, l_margin)
    cage_r = tol_long_tail(r_to_obj, obj_radius, pad_success_thresh, r_margin)
    cage_y = hamacher(cage_l, cage_r)

    xz_margin = wp.length(wp.vec2(obj_init[0] - init_tcp[0], obj_init[2] - init_tcp[2])) - xz_thresh
    xz_dist = wp.length(wp.vec2(tcp[0] - obj[0], tcp[2] - obj[2]))
    cage_xz = tol_long_tail(xz_dist, 0.0, xz_thresh, xz_margin)

    closed = wp.min(wp.max(grip, 0.0), desired_gripper_effort) / desired_gripper_effort
    caging = hamacher(cage_y, cage_xz)
    gripping = wp.where(caging > 0.97, closed, 0.0)
    both = hamacher(caging, gripping)
    if density == DENSITY_HIGH:
        both = (both + caging) / 2.0
    elif density == DENSITY_MEDIUM:
        reach_margin = wp.abs(wp.length(obj_init - init_tcp) - object_reach_radius)
        reach = tol_long_tail(wp.length(obj - tcp), 0.0, object_reach_radius, reach_margin)
        both = (both + reach) / 2.0
    return both


@wp.func
def caging_reward_high_density(
    grip: float,
    obj: wp.vec3,
    obj_init: wp.vec3,
    tcp: wp.vec3,
    init_tcp: wp.vec3,
    lpad_y: float,
    rpad_y: float,
    obj_radius: float,
    pad_success_thresh: float,
    xz_thresh: float,
) -> float:
    """gripper_caging_reward with high density and full effort (push, peg-insert-side)."""
    return gripper_caging_reward(
        grip, obj, obj_init, tcp, init_tcp, lpad_y, rpad_y, obj_radius, pad_success_thresh, 0.0, xz_thresh,
        1.0, DENSITY_HIGH,
    )  # fmt: skip


def as_float32(v: tuple[float, ...]) -> tuple[float, ...]:
    """Round to float32 and back, for constants Meta-World keeps in float32 arrays."""
    import numpy as np

    return tuple(float(x) for x in np.asarray(v, dtype=np.float32))


@wp.func
def caging_reward_pads(
    obj: wp.vec3,
    obj_init: wp.vec3,
    tcp: wp.vec3,
    init_tcp: wp.vec3,
    lpad_y: float,
    rpad_y: float,
    obj_radius: float,
    grip_margin: float,
    xz_thresh: float,
) -> float:
    """The `_gripper_caging_reward` that soccer, push-back, sweep and sweep-into define for themselves.

    Each pad is rewarded for sitting on its own side of the object between `obj_radius` and 0.05
    (caging) or `grip_margin` (gripping). The margins measure from Meta-World's `init_left_pad` /
    `init_right_pad`, which are live views of the pads' current positions (`get_body_com` returns
    `data.body(..).xpos`), so they follow the pads. Gripping counts once caged (> 0.95); the
    gripper effort is not used.
    """
    pad_margin = 0.05
    r_delta = obj[1] - rpad_y
    l_delta = lpad_y - obj[1]
    r_margin = wp.abs(wp.abs(r_delta) - pad_margin)
    l_margin = wp.abs(wp.abs(l_delta) - pad_margin)
    y_caging = hamacher(
        tol_long_tail(r_delta, obj_radius, pad_margin, r_margin),
        tol_long_tail(l_delta, obj_radius, pad_margin, l_margin),
    )
    y_gripping = hamacher(
        tol_long_tail(r_delta, obj_radius, grip_margin, r_margin),
        tol_long_tail(l_delta, obj_radius, grip_margin, l_margin),
    )
    xz_margin = wp.length(wp.vec2(obj_init[0] - init_tcp[0], obj_init[2] - init_tcp[2])) - xz_thresh
    xz_dist = wp.length(wp.vec2(tcp[0] - obj[0], tcp[2] - obj[2]))
    caging = hamacher(y_caging, tol_long_tail(xz_dist, 0.0, xz_thresh, xz_margin))
    gripping = wp.where(caging > 0.95, y_gripping, 0.0)
    return (caging + gripping) / 2.0
