"""The two-force links as distance constraints: a lever on the walk's cost, measured.

    python analyses/walk_distance_closure.py time --dt 2.5e-4 [--repeats 3]
    python analyses/walk_distance_closure.py forces --dt 2.5e-4 --out FILE.json

Each leg's three two-force links (rocker E-C, link7 H-I, link8 J-K) carry only an
axial force (a pin at each end, no load between).  Here each is replaced by a
Drake ``DistanceConstraint`` of its length between its two end pins, on the
bodies the link joined; six bodies, three tree joints (E, H, J) and three loop
cuts (C, I, K) per machine go, G stays a ball constraint.  Each removed link's
mass is split half and half onto its two end pins as point masses (a uniform bar:
total mass and static moment kept, its rotational inertia m L^2 / 12 about its
centre not).

``time`` steps the default walk (75 kg, 2 steps, no recorder: Simulator.AdvanceTo
alone) with ball closures and with distance closures, alternately, and prints the
ratio of the wall times.  ``forces`` runs the distance model with a per-step
monitor and writes every one of the 25 joints' per-step force magnitudes' raw
peak, 20 ms mean peak and 95th percentile: the tree joints (shaft_A, B, D, hip,
F6, knee) from Drake's reaction port; the rods' axial forces (E = C, H = I,
J = K) by Newton-Euler on the coupler (E-C, least squares of its two force
equations along the rod; the other component is the residual reported) and on
link6 (H-I and J-K, its two force equations); G by Newton-Euler on link4.  The
loop gap is the largest of G's ball gap and the rods' length errors.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import re
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

STEPS = 2
RODS = {  # rod -> (body at its first pin, first pin, body at its second pin, second pin)
    "rocker_EC": ("frame", "E", "coupler_BCD", "C"),
    "link7_HI": ("link4_DGH", "H", "link6_FIJ", "I"),
    "link8_JK": ("link6_FIJ", "J", "shank_LKM", "K"),
}
REMOVED_JOINTS = ("E", "H", "J")
REMOVED_CUTS = ("C", "I", "K")


def _point_W_frame(geometry, leg, point):
    """A pin on the frame (E) in the frame's body coordinates [m]."""
    from exodrake.model.plant import reference_poses
    pose = reference_poses(geometry)[leg]
    p = pose.p_W[point]
    return np.array([p[0], pose.y_m, p[1]])


def install(geometry):
    """Patch exodrake.model/walker so that build_walker builds the distance model."""
    import exodrake.model.plant as model
    import exodrake.walking.walker as walker
    from exodrake.machine.mass_properties import MassProperties, link_local_points

    local = link_local_points(geometry)
    orig_link_masses = model.link_mass_properties
    orig_frame_mass = model.frame_mass_properties
    orig_text = model.sdf_text
    orig_add = walker.add_machine

    def point_mass(m, uv):
        return MassProperties(m, np.array([uv[0], 0.0, uv[1]]), np.zeros((3, 3)))

    def link_masses(g):
        masses = orig_link_masses(g)
        out = dict(masses)
        for rod, (body_a, pa, body_b, pb) in RODS.items():
            m = masses[rod].mass_kg
            for body, p in ((body_a, pa), (body_b, pb)):
                if body != "frame":
                    out[body] = out[body].combined(point_mass(0.5 * m, local[body][p]))
        return out

    def frame_mass(g):
        masses = orig_link_masses(g)
        mp = orig_frame_mass(g)
        for leg in model.LEGS:
            p = _point_W_frame(g, leg, "E")
            mp = mp.combined(MassProperties(0.5 * masses["rocker_EC"].mass_kg, p, np.zeros((3, 3))))
        return mp

    def text(g, **kw):
        model.link_mass_properties, model.frame_mass_properties = link_masses, frame_mass
        try:
            s = orig_text(g, **kw)
        finally:
            model.link_mass_properties, model.frame_mass_properties = orig_link_masses, orig_frame_mass
        for leg in model.LEGS:
            for rod in RODS:
                s, n = re.subn(rf'    <link name="{leg}_{rod}">.*?    </link>\n', "", s, flags=re.S)
                assert n == 1, rod
            for j in REMOVED_JOINTS:
                s, n = re.subn(rf'    <joint name="{leg}_{j}" type="revolute">.*?    </joint>\n', "", s,
                               flags=re.S)
                assert n == 1, j
            for c in REMOVED_CUTS:
                s, n = re.subn(rf'    <!-- loop {leg}_{c}:.*?</drake:ball_constraint>\n', "", s, flags=re.S)
                assert n == 1, c
        return s

    def add(plant, g, **kw):
        model.sdf_text = text
        try:
            machine = orig_add(plant, g, **kw)
        finally:
            model.sdf_text = orig_text
        for leg in machine.legs:
            for rod, (body_a, pa, body_b, pb) in RODS.items():
                A = machine.body("frame" if body_a == "frame" else f"{leg}_{body_a}")
                B = machine.body(f"{leg}_{body_b}")
                p_AP = _point_W_frame(g, leg, pa) if body_a == "frame" else \
                    np.array([local[body_a][pa][0], 0.0, local[body_a][pa][1]])
                p_BQ = np.array([local[body_b][pb][0], 0.0, local[body_b][pb][1]])
                length = float(np.linalg.norm(local[rod][pb] - local[rod][pa]))
                plant.AddDistanceConstraint(A, p_AP, B, p_BQ, length)
        return machine

    walker.add_machine = add


def set_initial_state(w, root, crank_speed_rad_s, frame_z_m=None):
    """exodrake.walking.walker.set_initial_state for a plant without the rods' joints."""
    from pydrake.multibody.tree import JointIndex
    from exodrake.model.loop_kinematics import LoopKinematics
    from exodrake.model.plant import build_plant, set_patient_masses
    from exodrake.walking.walker import patient_body_masses
    from exodrake.machine.gait import start_crank_angle_rad
    from exodrake.walking.recorder import Probe
    from exodrake.machine.anthropometry import PatientConfig
    import exodrake.walking.walker as walker

    plant, machine, geometry, config = w.plant, w.machine, w.geometry, w.config
    ctx = plant.GetMyMutableContextFromRoot(root)
    patient = PatientConfig(config.patient_mass_kg, config.patient_height_m, config.anthropometry)
    set_patient_masses(machine, ctx, patient_body_masses(patient, geometry, machine, ctx))
    import exodrake.model.plant as model
    fixed = model.build_plant(geometry)  # the full (ball) model for the loop solve
    sol = LoopKinematics(fixed, geometry).solve([start_crank_angle_rad(geometry)], crank_speed_rad_s, 0.0)
    for i in range(fixed.plant.num_joints()):
        joint = fixed.plant.get_joint(JointIndex(i))
        if joint.num_positions() != 1 or not plant.HasJointNamed(joint.name(), machine.model_instance):
            continue
        target = plant.GetJointByName(joint.name(), machine.model_instance)
        target.set_angle(ctx, sol.q[0][joint.position_start()])
        target.set_angular_rate(ctx, sol.v[0][joint.velocity_start()])
    from exodrake.machine.mass_properties import sole_pose, SOLE_LENGTH_M, SOLE_WIDTH_M, SOLE_THICKNESS_M
    from exodrake.machine.geometry import y_rotation
    p_L9So, pitch = sole_pose(geometry)
    R = y_rotation(pitch)
    hx, hy, hz = SOLE_LENGTH_M / 2, SOLE_WIDTH_M / 2, SOLE_THICKNESS_M / 2
    corners = np.array([p_L9So + R @ np.array([sx * hx, sy * hy, -hz]) for sx in (-1, 1) for sy in (-1, 1)])
    best = None
    for leg in machine.legs:
        X = plant.EvalBodyPoseInWorld(ctx, machine.body(f"{leg}_shank_LKM"))
        z = float(np.min((X.rotation().matrix() @ corners.T)[2] + X.translation()[2]))
        if best is None or z < best[1]:
            best = (leg, z)
    leg, z_low = best
    body = machine.body(f"{leg}_shank_LKM")
    X = plant.EvalBodyPoseInWorld(ctx, body)
    V = plant.EvalBodySpatialVelocityInWorld(ctx, body)
    # The sole's contact point C (its bottom face's centre) at rest, as in
    # exodrake.walking.walker.stance_contact_velocity_W.
    p_L9C = p_L9So + R @ np.array([0.0, 0.0, -hz])
    v_C = V.Shift(X.rotation().matrix() @ p_L9C).translational()
    plant.GetJointByName("frame_z").set_translation(ctx, -z_low if frame_z_m is None else frame_z_m)
    if not config.start_frame_at_rest:
        plant.GetJointByName("frame_x").set_translation_rate(ctx, -v_C[0])
        plant.GetJointByName("frame_z").set_translation_rate(ctx, -v_C[2])


def walk_config(dt):
    from exodrake.machine.anthropometry import PatientConfig
    from exodrake.stages.walk import make_config
    return dataclasses.replace(make_config(PatientConfig(75.0, 1.75), steps=STEPS), time_step_s=dt)


def stand_height(geometry, config, distance: bool):
    """The frame height after the standing run (crank held), as the walk finds it."""
    from pydrake.systems.analysis import Simulator
    from exodrake.walking.walker import build_walker
    import exodrake.walking.walker as walker
    from exodrake.walking.simulation import SETTLE_TIME_S
    cfg = dataclasses.replace(config, duration_s=SETTLE_TIME_S)
    w = build_walker(geometry, cfg, desired_crank_speed_rad_s=0.0)
    root = w.diagram.CreateDefaultContext()
    (set_initial_state if distance else walker.set_initial_state)(w, root, 0.0)
    sim = Simulator(w.diagram, root)
    sim.AdvanceTo(SETTLE_TIME_S)
    return w.plant.GetJointByName("frame_z").get_translation(w.plant.GetMyContextFromRoot(root))


def prepared(geometry, dt, distance: bool):
    from pydrake.systems.analysis import Simulator
    from exodrake.walking.walker import build_walker
    import exodrake.walking.walker as walker
    config = walk_config(dt)
    z = stand_height(geometry, config, distance)
    w = build_walker(geometry, config)
    root = w.diagram.CreateDefaultContext()
    (set_initial_state if distance else walker.set_initial_state)(w, root, config.crank_speed_rad_s,
                                                                  frame_z_m=z)
    return w, root, config


def time_runs(dt, repeats):
    from pydrake.systems.analysis import Simulator
    from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
    import exodrake.walking.walker as walker
    g = load_geometry(REFERENCE_GEOMETRY_FILE)
    orig = walker.add_machine
    install(g)
    dist_add = walker.add_machine
    out = {"ball": [], "distance": []}
    cpu_rtf = {"ball": [], "distance": []}
    for r in range(repeats):
        for kind in ("ball", "distance"):
            walker.add_machine = orig if kind == "ball" else dist_add
            w, root, config = prepared(g, dt, kind == "distance")
            sim = Simulator(w.diagram, root)
            sim.Initialize()
            t0, c0 = time.perf_counter(), time.process_time()
            sim.AdvanceTo(config.duration_s)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            out[kind].append(config.duration_s / wall)
            cpu_rtf[kind].append(config.duration_s / cpu)
            print(f"{kind} dt {dt:g}: stepping-only RTF {out[kind][-1]:.2f}", flush=True)
    ratio = [d / b for d, b in zip(out["distance"], out["ball"])]
    cpu_ratio = [d / b for d, b in zip(cpu_rtf["distance"], cpu_rtf["ball"])]
    print(json.dumps({"dt": dt, "rtf": out, "ratio_distance_over_ball": ratio,
                      "median_ratio": float(np.median(ratio)), "cpu_rtf": cpu_rtf,
                      "cpu_ratio_distance_over_ball": cpu_ratio,
                      "median_cpu_ratio": float(np.median(cpu_ratio))}))


def forces(dt, out_file):
    from pydrake.systems.analysis import Simulator
    from exodrake.machine.geometry import REFERENCE_GEOMETRY_FILE, load_geometry
    from exodrake.dynamics.inverse_dynamics import JOINT_NAMES
    from exodrake.walking.joint_loads import MOVING_AVERAGE_WINDOW_S, robust_figures
    from exodrake.machine.mass_properties import link_local_points
    g = load_geometry(REFERENCE_GEOMETRY_FILE)
    install(g)
    w, root, config = prepared(g, dt, True)
    plant, machine = w.plant, w.machine
    ctx = plant.GetMyContextFromRoot(root)
    scratch = plant.CreateDefaultContext()
    local = link_local_points(g)
    legs = machine.legs
    tree = ["shaft_A"] + [f"{leg}_{j}" for leg in legs for j in ("B", "D", "hip", "F6", "knee")]
    joints = {n: plant.GetJointByName(n, machine.model_instance) for n in tree}
    body = {n: machine.body(n) for n in ["frame"] + [f"{leg}_{b}" for leg in legs for b in
                                                    ("coupler_BCD", "link4_DGH", "link6_FIJ", "shank_LKM")]}
    gvec = np.array([0.0, 0.0, -9.81])

    def p3(uv):
        return np.array([uv[0], 0.0, uv[1]])

    rec = {n: [] for n in JOINT_NAMES}
    gaps = []
    t_steps = []
    state = {"q": plant.GetPositions(ctx).copy(), "v": plant.GetVelocities(ctx).copy()}
    rod_len = {rod: float(np.linalg.norm(local[rod][RODS[rod][3]] - local[rod][RODS[rod][1]])) for rod in RODS}

    def monitor(root_ctx):
        c = plant.GetMyContextFromRoot(root_ctx)
        if c.get_time() <= 0.0:
            return None
        F = plant.get_reaction_forces_output_port().Eval(c)
        vdot = plant.get_generalized_acceleration_output_port().Eval(c)
        plant.SetPositions(scratch, state["q"])
        plant.SetVelocities(scratch, state["v"])
        # patient masses must be in scratch: copy parameters once (below)
        Fw = {}
        for n, j in joints.items():
            X = j.frame_on_child().CalcPoseInWorld(scratch)
            f = X.rotation().matrix() @ np.array(F[int(j.index())].translational())
            Fw[n] = f  # on the child from the parent
        acc = plant.CalcSpatialAccelerationsFromVdot(scratch, vdot)

        def inertia_force(b):
            bd = body[b]
            M = bd.CalcSpatialInertiaInBodyFrame(scratch)
            X = plant.EvalBodyPoseInWorld(scratch, bd)
            V = plant.EvalBodySpatialVelocityInWorld(scratch, bd)
            r = X.rotation().matrix() @ np.array(M.get_com())
            a = acc[int(bd.index())]
            w_ = np.array(V.rotational())
            a_cm = np.array(a.translational()) + np.cross(np.array(a.rotational()), r) + np.cross(w_, np.cross(w_, r))
            return M.get_mass() * (a_cm - gvec), X

        def pW(b, uv):
            X = plant.EvalBodyPoseInWorld(scratch, body[b])
            return X.multiply(p3(uv))

        for leg in legs:
            cb, l4, l6, sh = (f"{leg}_coupler_BCD", f"{leg}_link4_DGH", f"{leg}_link6_FIJ", f"{leg}_shank_LKM")
            # coupler: F_B (on coupler) - F_D (D's child is link4) + f_EC u_EC = m (a - g)
            mI, _ = inertia_force(cb)
            pE = plant.EvalBodyPoseInWorld(scratch, body["frame"]).multiply(_point_W_frame(g, leg, "E"))
            pC = pW(cb, local["coupler_BCD"]["C"])
            u = (pC - pE) / np.linalg.norm(pC - pE)  # force on the coupler at C along +u (tension pulls it to E: -u)
            rest = mI - Fw[f"{leg}_B"] + Fw[f"{leg}_D"]
            f_ec = float(rest @ u)
            # link6: F_F6 + f_HI u_IH... unknowns along u_HI (at I) and u_KJ (at J)
            mI6, _ = inertia_force(l6)
            pH = pW(l4, local["link4_DGH"]["H"]); pI = pW(l6, local["link6_FIJ"]["I"])
            pJ = pW(l6, local["link6_FIJ"]["J"]); pK = pW(sh, local["shank_LKM"]["K"])
            u_hi = (pI - pH) / np.linalg.norm(pI - pH)
            u_kj = (pJ - pK) / np.linalg.norm(pJ - pK)
            rest6 = mI6 - Fw[f"{leg}_F6"]
            S = np.array([[u_hi[0], u_kj[0]], [u_hi[2], u_kj[2]]])
            f_hi, f_jk = np.linalg.solve(S, rest6[[0, 2]])
            # link4: F_D (on link4) + F_G (on link4 from thigh? G: ball between link4 (A) and thigh) - f_hi u_hi (on link4 at H)
            mI4, _ = inertia_force(l4)
            F_G = mI4 - Fw[f"{leg}_D"] + f_hi * u_hi
            mag = lambda v: float(math.hypot(v[0], v[2]))
            for n, val in (("B", mag(Fw[f"{leg}_B"])), ("D", mag(Fw[f"{leg}_D"])),
                           ("hip", mag(Fw[f"{leg}_hip"])), ("F6", mag(Fw[f"{leg}_F6"])),
                           ("knee", mag(Fw[f"{leg}_knee"])), ("C", abs(f_ec)), ("E", abs(f_ec)),
                           ("H", abs(f_hi)), ("I", abs(f_hi)), ("J", abs(f_jk)), ("K", abs(f_jk)),
                           ("G", mag(F_G))):
                rec[f"{leg}_{n}"].append(val)
            gp = [abs(np.linalg.norm(pC - pE) - rod_len["rocker_EC"]),
                  abs(np.linalg.norm(pI - pH) - rod_len["link7_HI"]),
                  abs(np.linalg.norm(pK - pJ) - rod_len["link8_JK"])]
            pG4 = pW(l4, local["link4_DGH"]["G"]); pGt = plant.EvalBodyPoseInWorld(scratch, machine.body(f"{leg}_thigh_FGL")).multiply(p3(local["thigh_FGL"]["G"]))
            gp.append(float(np.linalg.norm(pG4 - pGt)))
            gaps.append(max(gp))
        rec["shaft_A"].append(mag(Fw["shaft_A"]))
        t_steps.append(c.get_time())
        state["q"] = plant.GetPositions(c).copy(); state["v"] = plant.GetVelocities(c).copy()
        return None

    # the scratch context needs the patient's masses (parameters): copy them
    scratch.SetTimeStateAndParametersFrom(ctx)
    from pydrake.systems.framework import EventStatus
    sim = Simulator(w.diagram, root)
    sim.set_monitor(lambda r: (monitor(r), EventStatus.Succeeded())[1])
    sim.Initialize()
    state["q"] = plant.GetPositions(ctx).copy(); state["v"] = plant.GetVelocities(ctx).copy()
    t0 = time.perf_counter()
    sim.AdvanceTo(config.duration_s)
    wall = time.perf_counter() - t0
    t = np.array(t_steps)
    window = max(1, int(round(MOVING_AVERAGE_WINDOW_S / dt)))
    joints_out = {}
    for n in JOINT_NAMES:
        m = np.array(rec[n])
        r = robust_figures(t, m, window)
        joints_out[n] = {"raw_N": float(m.max()), "mean_20ms_N": r["F_20ms_mean_peak_N"], "p95_N": r["F_p95_N"]}
    fx = plant.GetJointByName("frame_x")
    x_end = fx.get_translation(ctx)
    d = {"variant": f"distance_closure_dt_{dt * 1e3:g}ms", "time_step_s": dt,
         "real_time_factor": config.duration_s / wall, "wall_time_s": wall,
         "us_per_step": 1e6 * wall / len(t), "note": "RTF with a Python per-step monitor: not comparable",
         "max_loop_gap_m": float(max(gaps)), "distance_m": float(x_end), "joints": joints_out}
    Path(out_file).write_text(json.dumps(d, indent=1, sort_keys=True))
    print(d["variant"], "gap", d["max_loop_gap_m"], "hip", max(joints_out[f"{l}_hip"]["raw_N"] for l in legs),
          "knee", max(joints_out[f"{l}_knee"]["raw_N"] for l in legs), "distance", x_end)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("cmd", choices=("time", "forces"))
    ap.add_argument("--dt", type=float, default=2.5e-4)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path)
    a = ap.parse_args(argv)
    if a.cmd == "time":
        time_runs(a.dt, a.repeats)
    else:
        forces(a.dt, a.out)


if __name__ == "__main__":
    sys.exit(main())
