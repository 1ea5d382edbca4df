"""The machine's topology: its bodies, links, legs and pins, by name, defined once.

Every module that names a body or a joint reads it here: the closed-form
kinematics (the link angles phi_i), the mass properties (each link's points), the
SDF model (which pins are tree joints and which are loop cuts), the Newton-Euler
and Drake inverse dynamics (the unknowns' order) and the walk's recorder.
"""

from __future__ import annotations

import math

#: The two bodies shared by both legs: the frame (the ground body of the
#: frame-fixed analyses) and the crank shaft, turning about A.
FRAME = "frame"
SHAFT = "shaft"

#: The legs, as named in the model, and the prefix of each leg's body names.
LEGS = ("left", "right")
LEG_PREFIXES = tuple(f"{leg}_" for leg in LEGS)
#: Crank-angle offset of each leg [rad]: the right crank is half a turn behind.
LEG_CRANK_OFFSET_RAD = {"left_": 0.0, "right_": math.pi}

#: Link name -> (base point, base-line end point, [other points]).
LINK_POINTS = {
    "coupler_BCD": ("B", "C", ["D"]),
    "rocker_EC": ("E", "C", []),
    "link4_DGH": ("D", "G", ["H"]),
    "thigh_FGL": ("F", "G", ["L"]),
    "link6_FIJ": ("F", "I", ["J"]),
    "link7_HI": ("H", "I", []),
    "link8_JK": ("J", "K", []),
    "shank_LKM": ("L", "K", ["M"]),
}
#: The links of one leg that move with respect to the crank, in equation order.
LINK_NAMES = tuple(LINK_POINTS)

#: Link name -> index i of its angle phi_i (exodrake.machine.kinematics).
LINK_ANGLE_INDEX = {"crank_AB": 1, "coupler_BCD": 2, "rocker_EC": 3, "link4_DGH": 4,
                    "thigh_FGL": 5, "link6_FIJ": 6, "link7_HI": 7, "link8_JK": 8,
                    "shank_LKM": 9}

#: Joints of one leg: (name, proximal body, distal body, point).  The hip F and
#: the knee L by name, the others by their letter (F6: link 6's pivot, coaxial
#: with F).  A joint's force is the force on the distal body from the proximal one.
LEG_JOINTS = (
    ("B", SHAFT, "coupler_BCD", "B"),
    ("E", FRAME, "rocker_EC", "E"),
    ("C", "coupler_BCD", "rocker_EC", "C"),
    ("D", "coupler_BCD", "link4_DGH", "D"),
    ("hip", FRAME, "thigh_FGL", "F"),
    ("G", "link4_DGH", "thigh_FGL", "G"),
    ("H", "link4_DGH", "link7_HI", "H"),
    ("F6", FRAME, "link6_FIJ", "F"),
    ("I", "link7_HI", "link6_FIJ", "I"),
    ("J", "link6_FIJ", "link8_JK", "J"),
    ("K", "link8_JK", "shank_LKM", "K"),
    ("knee", "thigh_FGL", "shank_LKM", "L"),
)

#: How the Drake model closes each leg's four loops: the spanning tree's
#: revolute joints, name -> (parent body, child body, point) ...
TREE_JOINTS = {
    "B": (SHAFT, "coupler_BCD", "B"),
    "E": (FRAME, "rocker_EC", "E"),
    "D": ("coupler_BCD", "link4_DGH", "D"),
    "hip": (FRAME, "thigh_FGL", "F"),
    "H": ("link4_DGH", "link7_HI", "H"),
    "F6": (FRAME, "link6_FIJ", "F"),
    "J": ("link6_FIJ", "link8_JK", "J"),
    "knee": ("thigh_FGL", "shank_LKM", "L"),
}
#: ... and the loop cuts, name -> (body A = proximal, body B = distal, point).
LOOP_JOINTS = {
    "C": ("coupler_BCD", "rocker_EC", "C"),
    "G": ("link4_DGH", "thigh_FGL", "G"),
    "I": ("link7_HI", "link6_FIJ", "I"),
    "K": ("link8_JK", "shank_LKM", "K"),
}


def leg_body(prefix: str, body: str) -> str:
    """A leg's name of ``body``: the frame and the shaft are shared by both legs."""
    return body if body in (FRAME, SHAFT) else prefix + body


#: The 17 bodies that move, in equation order.
BODY_NAMES = (SHAFT,) + tuple(p + link for p in LEG_PREFIXES for link in LINK_NAMES)
#: The 25 joints of the machine, (name, proximal, distal, point, leg prefix), in
#: the order of the Newton-Euler unknowns: the shaft bearing A, then each leg's.
JOINTS = (("shaft_A", FRAME, SHAFT, "A", "left_"),) + tuple(
    (p + name, leg_body(p, prox), leg_body(p, dist), point, p)
    for p in LEG_PREFIXES for name, prox, dist, point in LEG_JOINTS)
#: Joints whose proximal body is the frame: their forces are the frame reactions.
FRAME_JOINTS = tuple(j[0] for j in JOINTS if j[1] == FRAME)


#: A sprung ankle's sole body (exodrake.machine.geometry.Ankle) and its joint, as
#: LEG_JOINTS names joints: the revolute ``ankle`` at the foot point M, from the
#: shank to the sole.  A rigid ankle has neither: its sole plate is part of the
#: shank, and the names above are the whole machine.
SOLE = "sole"
ANKLE_JOINT = ("ankle", "shank_LKM", SOLE, "M")


def has_sole_body(ankle_kind: str) -> bool:
    """True when the sole is a body of its own (a ``sprung`` ankle)."""
    return ankle_kind == "sprung"


def sole_body(ankle_kind: str) -> str:
    """The leg's body that carries the sole plate: ``sole`` on a sprung ankle,
    else the shank."""
    return SOLE if has_sole_body(ankle_kind) else "shank_LKM"


def leg_joints(ankle_kind: str) -> tuple:
    """LEG_JOINTS, with the ankle last on a sprung ankle."""
    return LEG_JOINTS + ((ANKLE_JOINT,) if has_sole_body(ankle_kind) else ())


def body_names(ankle_kind: str) -> tuple:
    """BODY_NAMES, with each leg's sole (after its shank) on a sprung ankle."""
    if not has_sole_body(ankle_kind):
        return BODY_NAMES
    return (SHAFT,) + tuple(p + link for p in LEG_PREFIXES for link in LINK_NAMES + (SOLE,))


def machine_joints(ankle_kind: str) -> tuple:
    """JOINTS, with each leg's ankle after its knee on a sprung ankle."""
    if not has_sole_body(ankle_kind):
        return JOINTS
    return (("shaft_A", FRAME, SHAFT, "A", "left_"),) + tuple(
        (p + name, leg_body(p, prox), leg_body(p, dist), point, p)
        for p in LEG_PREFIXES for name, prox, dist, point in leg_joints(ankle_kind))
