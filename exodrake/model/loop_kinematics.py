"""The loop closures of the machine, solved by Drake alone: the cut points, their
gaps, and the position, velocity and acceleration level loop equations
(:class:`LoopKinematics`), with the check against the closed form
(:func:`drake_vs_closed_form`).

Stage 3 (model), loop solve.  Beside :mod:`exodrake.model.plant`: the
model builds the plant; this module solves its loops.  The gaps are the one
computation of the loop-closure residual that the loop solve, the dynamics'
forward-simulation check and the walk's recorder all use (:func:`loop_gaps_W`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from exodrake.machine.geometry import LegGeometry
from exodrake.machine.kinematics import solve_leg
from exodrake.machine.mass_properties import link_local_points
from exodrake.machine.topology import ANKLE_JOINT, LOOP_JOINTS, has_sole_body
from exodrake.model.plant import Machine, build_plant


@dataclasses.dataclass
class LoopSolution:
    """Tree coordinates satisfying the loop constraints at N crank samples."""

    q: np.ndarray  # (N, nq) [rad]
    v: np.ndarray  # (N, nv) [rad/s]
    vdot: np.ndarray  # (N, nv) [rad/s^2]
    max_gap_m: float  # largest loop-closure residual after Newton [m]


def loop_cut_points(machine: Machine, geometry: LegGeometry) -> list:
    """Every loop closure of ``machine`` (each leg's C, G, I, K) as (name, frame of
    body A, p_AP, frame of body B, p_BQ): the two body-fixed points [m] that the
    closure holds together (LOOP_JOINTS: point P of body A on body B)."""
    local = link_local_points(geometry)
    out = []
    for leg in machine.legs:
        for cname, (body_a, body_b, point) in LOOP_JOINTS.items():
            pa, pb = local[body_a][point], local[body_b][point]
            out.append((f"{leg}_{cname}", machine.body(f"{leg}_{body_a}").body_frame(),
                        np.array([pa[0], 0, pa[1]]),
                        machine.body(f"{leg}_{body_b}").body_frame(),
                        np.array([pb[0], 0, pb[1]])))
    return out


def loop_gap_queries(cuts) -> list:
    """The position queries :func:`loop_gaps_W` makes for ``cuts``: one per body
    frame for all of its cut points (a body carries one or two), as (frame,
    points (3, m) in the frame [m], their rows 2 cut + side in the result's
    point list, side 0 for P and 1 for Q).  Built once, they save the grouping
    at every query."""
    points = {}
    for k, (_, fa, pa, fb, pb) in enumerate(cuts):
        for side, frame, p in ((0, fa, pa), (1, fb, pb)):
            points.setdefault(int(frame.index()), (frame, []))[1].append((k, side, p))
    return [(frame, np.array([p for *_, p in entries]).T,
             np.array([2 * k + side for k, side, _ in entries]))
            for frame, entries in points.values()]


def loop_gaps_W(plant, ctx, cuts, queries=None) -> np.ndarray:
    """(n_cuts, 3) p_WP - p_WQ of every closure of ``cuts``
    (:func:`loop_cut_points`, frames of ``plant``) in W [m]: zero when closed.
    ``queries``: :func:`loop_gap_queries` of ``cuts``, if already built."""
    W = plant.world_frame()
    p_W = np.zeros((2 * len(cuts), 3))  # row 2 k: P of cut k, row 2 k + 1: its Q
    for frame, P_F, rows in (queries if queries is not None else loop_gap_queries(cuts)):
        p_W[rows] = plant.CalcPointsPositions(ctx, frame, P_F, W).T
    return p_W[0::2] - p_W[1::2]


class LoopKinematics:
    """Position, velocity and acceleration level loop equations of a machine, from
    Drake's kinematics (no closed form used): the gaps p_WP - p_WQ (x and z of
    each cut joint; y is identically zero for a planar chain and is dropped).

    A sprung ankle is in no loop: the frame-fixed solve holds it at its neutral
    angle (``ankle.neutral_angle_rad``), at rest, as the rigid ankle holds the sole;
    the torque that takes is what the spring must give."""

    def __init__(self, machine: Machine, geometry: LegGeometry):
        from pydrake.multibody.tree import JacobianWrtVariable

        self.m = machine
        self.plant = machine.plant
        self.wrt = JacobianWrtVariable.kV
        self.cuts = loop_cut_points(machine, geometry)
        crank = machine.joint("shaft_A")
        self.crank_q = crank.position_start()
        self.crank_v = crank.velocity_start()
        nq = self.plant.num_positions()
        #: The ankles' coordinates, held at the neutral angle (position, velocity index).
        self.held = [(j.position_start(), j.velocity_start()) for j in (
            machine.joint(f"{leg}_{ANKLE_JOINT[0]}") for leg in machine.legs)] \
            if has_sole_body(geometry.ankle.kind) else []
        self.held_angle_rad = geometry.ankle.neutral_angle_rad
        held_q, held_v = {h[0] for h in self.held}, {h[1] for h in self.held}
        self.dep_q = np.array([i for i in range(nq) if i != self.crank_q and i not in held_q])
        self.dep_v = np.array([i for i in range(self.plant.num_velocities())
                               if i != self.crank_v and i not in held_v])
        if machine.frame_free:
            raise ValueError("loop solve is for the fixed frame")
        # Built once: grouping the cut points by frame at every query cost more
        # than the position queries themselves.
        self.gap_queries = loop_gap_queries(self.cuts)

    def gaps(self, ctx) -> np.ndarray:
        """x and z of every closure's p_WP - p_WQ, closure by closure [m]."""
        return loop_gaps_W(self.plant, ctx, self.cuts, self.gap_queries)[:, [0, 2]].ravel()

    def jacobian(self, ctx) -> np.ndarray:
        W = self.plant.world_frame()
        rows = []
        for _, fa, pa, fb, pb in self.cuts:
            J = (self.plant.CalcJacobianTranslationalVelocity(ctx, self.wrt, fa, pa, W, W)
                 - self.plant.CalcJacobianTranslationalVelocity(ctx, self.wrt, fb, pb, W, W))
            rows.extend((J[0], J[2]))
        return np.array(rows)

    def bias(self, ctx) -> np.ndarray:
        W = self.plant.world_frame()
        out = []
        for _, fa, pa, fb, pb in self.cuts:
            b = (self.plant.CalcBiasTranslationalAcceleration(ctx, self.wrt, fa, pa, W, W)
                 - self.plant.CalcBiasTranslationalAcceleration(ctx, self.wrt, fb, pb, W, W)
                 ).ravel()
            out.extend((b[0], b[2]))
        return np.array(out)

    def solve(self, crank_angle_rad, crank_rate_rad_s, crank_accel_rad_s2, *,
              tol_m=1e-13, max_iter=30) -> LoopSolution:
        """Newton on the gaps, continued from the zero configuration (crank angle 0)
        along the given crank angles, then velocity and acceleration from the loop
        Jacobian: Jc v = 0, Jc vdot + Jcdot v = 0 with the crank's rate prescribed."""
        plant = self.plant
        ctx = plant.CreateDefaultContext()
        phi = np.atleast_1d(np.asarray(crank_angle_rad, float))
        n = phi.size
        w = np.broadcast_to(np.asarray(crank_rate_rad_s, float), (n,))
        al = np.broadcast_to(np.asarray(crank_accel_rad_s2, float), (n,))
        nq, nv = plant.num_positions(), plant.num_velocities()
        q = np.zeros(nq)
        for iq, _ in self.held:
            q[iq] = self.held_angle_rad
        Q, V, VD = np.zeros((n, nq)), np.zeros((n, nv)), np.zeros((n, nv))
        max_gap = 0.0
        # Continue from phi = 0 towards the first sample in small steps, then along.
        path = list(np.linspace(0.0, phi[0], max(2, int(abs(phi[0]) / 0.05) + 2))[1:]) \
            if phi[0] != 0.0 else []
        targets = [(p, None) for p in path] + [(p, i) for i, p in enumerate(phi)]
        prev = 0.0
        for p, i in targets:
            # Big jumps between samples are subdivided so Newton stays on the branch.
            steps = max(1, int(math.ceil(abs(p - prev) / 0.05)))
            for s in range(1, steps + 1):
                q[self.crank_q] = prev + (p - prev) * s / steps
                for _ in range(max_iter):
                    plant.SetPositions(ctx, q)
                    g = self.gaps(ctx)
                    if np.max(np.abs(g)) < tol_m:
                        break
                    J = self.jacobian(ctx)[:, self.dep_v]
                    q[self.dep_q] -= np.linalg.solve(J, g)
                else:
                    raise RuntimeError(
                        f"Drake loop solve did not converge at crank angle {q[self.crank_q]:.6f} rad "
                        f"(gap {np.max(np.abs(g)):.3e} m)")
            prev = p
            if i is None:
                continue
            plant.SetPositions(ctx, q)
            max_gap = max(max_gap, float(np.max(np.abs(self.gaps(ctx)))))
            J = self.jacobian(ctx)
            Jd, jc = J[:, self.dep_v], J[:, self.crank_v]
            v = np.zeros(nv)
            v[self.crank_v] = w[i]
            v[self.dep_v] = np.linalg.solve(Jd, -jc * w[i])
            plant.SetVelocities(ctx, v)
            vd = np.zeros(nv)
            vd[self.crank_v] = al[i]
            vd[self.dep_v] = np.linalg.solve(Jd, -jc * al[i] - self.bias(ctx))
            Q[i], V[i], VD[i] = q, v, vd
        return LoopSolution(Q, V, VD, max_gap)


def drake_vs_closed_form(geometry: LegGeometry, crank_angles_rad, crank_rate_rad_s=4.0,
                         crank_accel_rad_s2=0.0) -> dict:
    """Compare the Drake loop solve of the two-leg machine with the closed form.

    Returns the largest position error of any joint point of either leg [m] and the
    largest relative velocity and acceleration errors of the foot points M [-]."""
    from pydrake.multibody.tree import JacobianWrtVariable

    machine = build_plant(geometry)
    lk = LoopKinematics(machine, geometry)
    phi = np.atleast_1d(np.asarray(crank_angles_rad, float))
    sol = lk.solve(phi, crank_rate_rad_s, crank_accel_rad_s2)
    plant = machine.plant
    ctx = plant.CreateDefaultContext()
    W = plant.world_frame()
    local = link_local_points(geometry)
    # Every point, from the body that carries it (the first link listing it).
    carriers = {}
    for link, pts in local.items():
        for pname, uv in pts.items():
            carriers.setdefault(pname, (link, uv))
    pos_err, vel_err, acc_err = 0.0, 0.0, 0.0
    closed = {leg: solve_leg(geometry, phi + off, crank_rate_rad_s, crank_accel_rad_s2)
              for leg, off in (("left", 0.0), ("right", math.pi))}
    for i in range(phi.size):
        plant.SetPositions(ctx, sol.q[i])
        plant.SetVelocities(ctx, sol.v[i])
        for leg in machine.legs:
            kin = closed[leg]
            for pname, (link, uv) in carriers.items():
                if link == "crank_AB":
                    frame = machine.body("shaft").body_frame()
                    p_B = np.array([uv[0] * (1 if leg == "left" else -1), 0.0, 0.0])
                else:
                    frame = machine.body(f"{leg}_{link}").body_frame()
                    p_B = np.array([uv[0], 0.0, uv[1]])
                p = plant.CalcPointsPositions(ctx, frame, p_B, W).ravel()
                pos_err = max(pos_err, float(np.max(np.abs(p[[0, 2]] - kin.p_AoP_W[pname][i]))))
            frame = machine.body(f"{leg}_shank_LKM").body_frame()
            uv = local["shank_LKM"]["M"]
            pM = np.array([uv[0], 0.0, uv[1]])
            J = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, frame, pM,
                                                        W, W)
            b = plant.CalcBiasTranslationalAcceleration(ctx, JacobianWrtVariable.kV, frame, pM,
                                                        W, W).ravel()
            vM = (J @ sol.v[i])[[0, 2]]
            aM = (J @ sol.vdot[i] + b)[[0, 2]]
            vref, aref = kin.v_WP["M"][i], kin.a_WP["M"][i]
            vel_err = max(vel_err, float(np.linalg.norm(vM - vref) / max(np.linalg.norm(vref), 1e-12)))
            acc_err = max(acc_err, float(np.linalg.norm(aM - aref) / max(np.linalg.norm(aref), 1e-12)))
    return {"max_position_error_m": pos_err, "max_velocity_rel_error": vel_err,
            "max_acceleration_rel_error": acc_err, "max_loop_gap_m": sol.max_gap_m,
            "samples": int(phi.size)}
