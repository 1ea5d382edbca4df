"""The rows' kinematic read-outs of a walk from their states alone: the shank
points, slip speeds and energies, vectorised over the rows after the run
(:class:`RowKinematics`), for :class:`exodrake.walking.recorder.WalkRecorder`.

Stage 5 (simulation), read-out.
"""

from __future__ import annotations

import numpy as np


class RowKinematics:
    """The rows' kinematic read-outs from their states alone (numpy, vectorised
    over the rows after the run instead of Drake queries at each row): the
    shank points' positions and velocities, the slip speed at a contact
    centroid, kinetic and gravitational potential energy.  Planar tree
    kinematics of :mod:`exodrake.walking.joint_loads`; the frame and whatever moves
    with it (translating only) through their constant Jacobians.  Agrees with
    Drake's queries to rounding (tests/walking/test_joint_loads.py)."""

    def __init__(self, walker, ctx, model, ne, probe):
        from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable

        plant = walker.plant
        self.model, self.ne, self.nq = model, ne, plant.num_positions()
        self.g = model.gravity_m_s2
        col = {n: k for k, n in enumerate(model.body_names)}
        self.shank = {leg: col[f"{leg}_shank_LKM"] for leg in walker.machine.legs}
        #: Each leg's body carrying the sole (the shank, or a sprung ankle's sole).
        self.sole = {leg: col[f"{leg}_{probe.sole_carrier}"] for leg in walker.machine.legs}
        #: Each shank origin's (constant) y in W [m]: the legs' planes.
        self.shank_y_m = {leg: float(plant.EvalBodyPoseInWorld(
            ctx, walker.machine.body(f"{leg}_shank_LKM")).translation()[1])
            for leg in walker.machine.legs}
        #: The points read, each on its body: the foot point M on the shank, the
        #: sole's centre on the body carrying it; name -> leg -> body column, and
        #: name -> its position in that body's frame [m].
        self.point_body = {"M": self.shank, "sole": self.sole}
        self.p_B = {"M": probe.p_L9M, "sole": probe.p_BSo}
        moving = set(model.body_port_index)
        W, q0 = plant.world_frame(), plant.GetPositions(ctx)
        self.q0 = q0.copy()
        #: Bodies outside the 17 (the frame and what it carries): mass [kg],
        #: CoM Jacobian (3, nv), CoM position at q0 [m]; they only translate.
        self.others = []
        for i in range(1, plant.num_bodies()):
            body = plant.get_body(BodyIndex(i))
            if i in moving:
                continue
            M = body.CalcSpatialInertiaInBodyFrame(ctx)
            if M.get_mass() == 0.0:
                continue
            com = np.asarray(M.get_com()).reshape(3, 1)
            Jw = plant.CalcJacobianAngularVelocity(ctx, JacobianWrtVariable.kV,
                                                   body.body_frame(), W, W)
            if np.max(np.abs(Jw)) > 0.0:
                raise ValueError(f"body {body.name()}: rotates; the energy read-out "
                                 "assumes every body but the 17 only translates")
            Jv = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV,
                                                        body.body_frame(), com, W, W)
            p0 = plant.CalcPointsPositions(ctx, body.body_frame(), com, W)[:, 0]
            self.others.append((M.get_mass(), Jv, p0))
        self.I_y = ne.I_cm_y_kg_m2

    def _tree(self, q: np.ndarray, v: np.ndarray) -> dict:
        from exodrake.walking.joint_loads import tree_kinematics

        return tree_kinematics(self.model, q, v, np.zeros_like(v), self.ne.frame_q_index)

    def tree(self, x: np.ndarray) -> dict:
        """The tree's kinematics (:func:`exodrake.walking.joint_loads.tree_kinematics`,
        with origins and velocities) at the states x = [q; v] (n, nx)."""
        return self._tree(x[:, :self.nq], x[:, self.nq:])

    def points(self, q: np.ndarray, v: np.ndarray, k: dict | None = None) -> dict:
        """(leg, "M" | "sole") -> (p_WP (n, 3) [m], v_WP (n, 3) [m/s], p_BP in W
        (n, 3) [m], w_WB (n, 3) [rad/s]) at states (q, v) (n, nq / nv), B the
        point's body (:attr:`point_body`); ``k`` their :meth:`tree`, if already
        computed."""
        k = self._tree(q, v) if k is None else k
        out = {}
        for leg in self.shank:
            for name, p in self.p_B.items():
                b = self.point_body[name][leg]
                c, s_, w = k["cos"][b], k["sin"][b], k["w"][b]
                r = np.zeros((q.shape[0], 3))
                r[:, 0], r[:, 1], r[:, 2] = c * p[0] + s_ * p[2], p[1], -s_ * p[0] + c * p[2]
                pos, vel, omega = r.copy(), np.zeros_like(r), np.zeros_like(r)
                pos[:, 0] += k["ox"][b]
                pos[:, 1] += self.shank_y_m[leg]
                pos[:, 2] += k["oz"][b]
                vel[:, 0] = k["vx"][b] + w * r[:, 2]
                vel[:, 2] = k["vz"][b] - w * r[:, 0]
                omega[:, 1] = w
                out[(leg, name)] = (pos, vel, r, omega)
        return out

    def slip_speeds_m_s(self, k: dict, leg: str, p_W: np.ndarray) -> np.ndarray:
        """Horizontal speed [m/s] of the sole's points at ``p_W`` (m, 3) [m] in W,
        at the m states of :meth:`tree` ``k``: |(v_x, v_y)| of
        v_WBo + w x (p - p_WBo), B the body carrying the sole (v_y = 0: the machine
        moves in the x-z plane)."""
        b = self.sole[leg]
        return np.abs(k["vx"][b] + k["w"][b] * (p_W[:, 2] - k["oz"][b]))

    def energies_J(self, q: np.ndarray, v: np.ndarray, k: dict | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
        """(kinetic, gravitational potential with z = 0 at the ground) [J] at
        states (q, v): sum of 1/2 m |v_Bcm|^2 + 1/2 I_y w^2 and m g z_Bcm; ``k``
        their :meth:`tree`, if already computed."""
        k = self._tree(q, v) if k is None else k
        com = self.model.p_BoBcm_B_m
        rcx = k["cos"] * com[:, 0:1] + k["sin"] * com[:, 2:3]
        rcz = -k["sin"] * com[:, 0:1] + k["cos"] * com[:, 2:3]
        w = k["w"]
        vcx, vcz = k["vx"] + w * rcz, k["vz"] - w * rcx
        m = self.model.mass_kg[:, None]
        ke = np.sum(0.5 * m * (vcx ** 2 + vcz ** 2) + 0.5 * self.I_y[:, None] * w ** 2, axis=0)
        pe = np.sum(m * self.g * (k["oz"] + rcz), axis=0)
        for mass, Jv, p0 in self.others:
            vel = v @ Jv.T
            ke = ke + 0.5 * mass * np.sum(vel ** 2, axis=1)
            pe = pe + mass * self.g * (p0[2] + (q - self.q0) @ Jv[2])
        return ke, pe

    def step_energy_terms_J(self, x_before: np.ndarray, x_after: np.ndarray,
                            F_cut_W: np.ndarray, dt: float) -> dict:
        """Each time step's share, by cause, of the work-energy budget's residual
        (:func:`exodrake.walking.metrics.energy_budget`: the forces' work dt
        tau . v+ against the change of energy) [J], (n,) each, from the states
        [q; v] (n, nx) before and after the steps and the loop closures' forces
        F_cut_W (n, n_cut, 3) on their distal bodies in W (Newton-Euler) [N].
        The plant steps M(q0) (v+ - v0) = dt tau, q+ = q0 + dt v+, gravity at q0:

        * ``"dissipation"``: 1/2 dv^T M(q0) dv, dv = v+ - v0 (v+ . M dv = dKE +
          this): the kinetic energy implicit time stepping takes out by itself;
        * ``"gravity"``: dt dPE/dt(q0, v+) - (PE(q+) - PE(q0)), gravity at the
          step's start against the potential energy it changes;
        * ``"loop_constraints"``: -dt F . (v_Q - v_P) at (q0, v+), P on the
          closure's proximal body and Q on its distal one: less the work of SAP's
          compliant loop closures (exact closures would do none).

        Each falls as dt for a smooth motion.  The rest of the residual is a
        sprung ankle's spring at the step's start
        (:func:`exodrake.walking.sole_figures.spring_step_share_J`) and M(q)
        changing within the step."""
        nq, model, ne = self.nq, self.model, self.ne
        q0, v0, q1, v1 = (x_before[:, :nq], x_before[:, nq:], x_after[:, :nq],
                          x_after[:, nq:])
        k = self._tree(q0, v1)
        com = model.p_BoBcm_B_m
        rcx = k["cos"] * com[:, 0:1] + k["sin"] * com[:, 2:3]
        pe_rate = np.sum(model.mass_kg[:, None] * self.g * (k["vz"] - k["w"] * rcx), axis=0)
        for mass, Jv, _ in self.others:
            pe_rate = pe_rate + mass * self.g * (v1 @ Jv[2])
        work = np.zeros(q0.shape[0])
        for c, (j, p_AP, p_BQ) in enumerate(zip(ne.cut_joints, ne.p_AP_A_m, ne.p_BQ_B_m)):
            (vPx, vPz), (vQx, vQz) = (self._point_velocity(k, int(body), p) for body, p in
                                      ((model.proximal[j], p_AP), (model.distal[j], p_BQ)))
            work += dt * (F_cut_W[:, c, 0] * (vQx - vPx) + F_cut_W[:, c, 2] * (vQz - vPz))
        # PE at each step's end is the next step's start's (one more at the last).
        pe0 = self.energies_J(q0, v1, k)[1]
        pe1 = np.concatenate([pe0[1:], self.energies_J(q1[-1:], v1[-1:])[1]])
        return {"dissipation": self.energies_J(q0, v1 - v0)[0],
                "gravity": dt * pe_rate - (pe1 - pe0), "loop_constraints": -work}

    @staticmethod
    def _point_velocity(k: dict, b: int, p_B: np.ndarray) -> tuple:
        """(x, z) velocity in W of the point at p_B (in body b's frame) of the
        tree kinematics ``k``: v_WBo + w x r, (w x r) = (w r_z, -w r_x)."""
        c, s_ = k["cos"][b], k["sin"][b]
        r_x, r_z = c * p_B[0] + s_ * p_B[2], -s_ * p_B[0] + c * p_B[2]
        return k["vx"][b] + k["w"][b] * r_z, k["vz"][b] - k["w"][b] * r_x
