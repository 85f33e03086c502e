"""Planar chains of slender rods in pymunk, shared by the link-chain envs (diver, double
pendulum): a rod body whose local +y axis runs along the rod, and a stiff pivot joint.

With the rod along local +y, pymunk's (counter-clockwise) body angle is the rod's absolute
angle measured from the upward vertical, the convention of ``models.diver`` and
``models.double_pendulum``: the rod points along ``(−sin α, cos α)``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pymunk

from uact_gym.envs.pymunk_base import apply_held_torques, chipmunk, cp_vect, set_torque  # re-exported for the link envs

#: Chipmunk's ``error_bias`` of the pivot joints: the fraction of a joint's separation left
#: uncorrected after one second. 0 removes the whole separation at every step; Chipmunk's
#: soft default (0.9⁶⁰ ≈ 0.002) lets the diver's pivots drift apart by ~1.6 mm under the
#: reference manoeuvre, and the constraint impulses, applied at separated points, then
#: change its angular momentum about the centre of mass by 0.7 % (measured; 1e-5 with 0)
JOINT_ERROR_BIAS = 0.0



def add_rod(space: pymunk.Space, mass: float, inertia: float, length: float, radius: float,
            colour: tuple[int, int, int], group: int) -> pymunk.Body:
    """Add a rod (mass in kg, central inertia in kg·m², length and drawn radius in m)
    centred on its body's origin. Its shape has no mass (the body's is given) and belongs
    to shape-filter ``group``: rods of one group never collide with each other."""
    body = pymunk.Body(float(mass), float(inertia))
    shape = pymunk.Segment(body, (0.0, -length / 2.0), (0.0, length / 2.0), radius)
    shape.filter = pymunk.ShapeFilter(group=group)
    shape.colour = colour
    space.add(body, shape)
    return body


def add_pivot(space: pymunk.Space, a: pymunk.Body, b: pymunk.Body, anchor_a, anchor_b) -> pymunk.PivotJoint:
    """Pin ``anchor_a`` of ``a`` to ``anchor_b`` of ``b`` (body-local points, m)."""
    joint = pymunk.PivotJoint(a, b, anchor_a, anchor_b)
    joint.collide_bodies = False
    joint.error_bias = JOINT_ERROR_BIAS
    space.add(joint)
    return joint


def joint_separation(joints) -> float:
    """Largest distance between the two anchors of any of ``joints`` (solver drift), m."""
    return anchor_separation(joint_anchors(joints))


def joint_anchors(joints) -> list[tuple[Any, Any, Any, Any]]:
    """``(a, anchor_a, b, anchor_b)`` of each pivot joint, as Chipmunk handles and ``cpVect``
    (fixed body-local points, the same doubles): read once, for :func:`anchor_separation` at
    every step."""
    return [(j.a._body, cp_vect(*j.anchor_a), j.b._body, cp_vect(*j.anchor_b)) for j in joints]


def anchor_separation(anchors) -> float:
    """:func:`joint_separation` from :func:`joint_anchors`, m: for each joint
    ``(a.local_to_world(anchor_a) - b.local_to_world(anchor_b)).length``, with the C call
    ``local_to_world`` makes (``cpBodyLocalToWorld``) and ``Vec2d.length``'s
    ``sqrt(x**2 + y**2)`` on its floats."""
    to_world, sqrt = chipmunk.cpBodyLocalToWorld, math.sqrt
    largest = None
    for a, anchor_a, b, anchor_b in anchors:
        pa, pb = to_world(a, anchor_a), to_world(b, anchor_b)
        gap = sqrt((pa.x - pb.x) ** 2 + (pa.y - pb.y) ** 2)
        if largest is None or gap > largest:  # max()'s rule: the first of equals, a later one only if greater
            largest = gap
    return 0.0 if largest is None else largest


def body_handles(bodies) -> tuple[Any, ...]:
    """The bodies' Chipmunk handles (``body._body``), taken once per scene for the C calls of
    every step."""
    return tuple(body._body for body in bodies)


def held_torques(handles, torques) -> list[tuple[Any, float]]:
    """What a link env's ``_hold`` returns: each body's Chipmunk handle (:func:`body_handles`)
    with its torque (N·m, counter-clockwise, a float), once per control period; its
    ``_apply_forces`` is :func:`~uact_gym.envs.pymunk_base.apply_held_torques`."""
    return list(zip(handles, torques))


def set_rod_state(space: pymunk.Space, body: pymunk.Body, position, velocity, angle: float, rate: float) -> None:
    """Place a rod's centre (m, m/s) and orientation (rad, rad/s, counter-clockwise)."""
    body.position = (float(position[0]), float(position[1]))
    body.velocity = (float(velocity[0]), float(velocity[1]))
    body.angle = float(angle)
    body.angular_velocity = float(rate)
    space.reindex_shapes_for_body(body)


def centre_of_mass(bodies) -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass position (m) and velocity (m/s) of ``bodies``."""
    masses = np.array([b.mass for b in bodies])
    r = np.array([tuple(b.position) for b in bodies])
    v = np.array([tuple(b.velocity) for b in bodies])
    return masses @ r / masses.sum(), masses @ v / masses.sum()


def angular_momentum(bodies, about=None) -> float:
    """Angular momentum (kg·m²/s, counter-clockwise) of ``bodies`` about the point ``about``
    (fixed, m), or about their centre of mass (then in its frame) when ``None``."""
    if about is None:
        rc, vc = centre_of_mass(bodies)
    else:
        rc, vc = np.asarray(about, dtype=np.float64), np.zeros(2)
    total = 0.0
    for b in bodies:
        r = np.array(tuple(b.position)) - rc
        v = np.array(tuple(b.velocity)) - vc
        total += b.mass * (r[0] * v[1] - r[1] * v[0]) + b.moment * b.angular_velocity
    return float(total)


__all__ = ["JOINT_ERROR_BIAS", "set_torque", "add_rod", "add_pivot", "joint_separation", "joint_anchors",
           "anchor_separation", "body_handles", "held_torques", "apply_held_torques", "set_rod_state", "centre_of_mass", "angular_momentum"]
