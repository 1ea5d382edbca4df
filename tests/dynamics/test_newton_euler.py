"""The Drake-free planar Newton-Euler route: every body's equations, power
balance, static weight, virtual work, affinity in patient mass and left/right
symmetry, each with an explicit tolerance."""

import numpy as np
import pytest

from exodrake.dynamics import newton_euler as ne
from exodrake.machine import topology
from exodrake.machine.anthropometry import PatientConfig, human_segments
from exodrake.machine.geometry import LegGeometry, load_geometry
from exodrake.machine.kinematics import crank_samples, solve_leg
from exodrake.machine.mass_properties import (
    link_mass_properties, shaft_mass_properties, sole_mass_properties)
from tests.helpers import handmade_geometry


GEOMETRIES = ["hand", "reference"]
N_SAMPLES = 180
TOL = 1e-9  # relative tolerance of every check here [-]
G = 9.81


@pytest.fixture(scope="module", params=GEOMETRIES)
def geometry(request) -> LegGeometry:
    if request.param == "reference":
        return load_geometry()
    return handmade_geometry()


@pytest.fixture(scope="module")
def patient():
    return PatientConfig(75.0, 1.75)


@pytest.fixture(scope="module")
def bodies(geometry, patient):
    return ne.machine_mass_properties(geometry, patient)


def startup_motion(n=N_SAMPLES):
    """A smooth start-up (cubic rate ramp to 4 rad/s over 1 s) sampled over 2 s:
    phi, phi', phi'' consistent at every sample (integrated exactly)."""
    t = np.linspace(0.0, 2.0, n)
    s = np.clip(t, 0.0, 1.0)
    rate = 4.0 * (3 * s ** 2 - 2 * s ** 3)
    accel = np.where(t < 1.0, 4.0 * (6 * s - 6 * s ** 2), 0.0)
    angle = np.where(t < 1.0, 4.0 * (s ** 3 - s ** 4 / 2), 2.0 + 4.0 * (t - 1.0))
    return angle, rate, accel


def peak(result):
    return max(np.max(np.abs(result.crank_torque_Nm)),
               *(np.max(np.abs(f)) for f in result.joint_force_W_N.values()))


def test_model_has_17_bodies_25_joints_and_named_joints(geometry, bodies):
    assert len(topology.BODY_NAMES) == 17 and set(bodies) == set(topology.BODY_NAMES)
    names = [j[0] for j in topology.JOINTS]
    assert len(names) == 25 == len(set(names))
    for side in ("left", "right"):
        for letter in ("B", "E", "C", "D", "hip", "G", "H", "F6", "I", "J", "K", "knee"):
            assert f"{side}_{letter}" in names
    assert set(topology.FRAME_JOINTS) == {"shaft_A", "left_hip", "right_hip", "left_E", "right_E",
                                    "left_F6", "right_F6"}


def test_total_mass_is_exoskeleton_plus_two_human_legs(geometry, patient, bodies):
    exo_leg = sum(mp.mass_kg for mp in link_mass_properties(geometry).values())
    human = sum(s.mass_kg for s in human_segments(patient, geometry).values())
    expected = (shaft_mass_properties(geometry).mass_kg
                + 2 * (exo_leg + sole_mass_properties().mass_kg + human))
    assert sum(b.mass_kg for b in bodies.values()) == pytest.approx(expected, rel=1e-14)
    no_human = ne.machine_mass_properties(geometry, None)
    assert sum(b.mass_kg for b in no_human.values()) == pytest.approx(expected - 2 * human,
                                                                      rel=1e-14)


@pytest.mark.parametrize("motion", ["constant", "startup"])
def test_power_balance(geometry, bodies, motion):
    if motion == "constant":
        args = (crank_samples(N_SAMPLES), 4.0, 0.0)
    else:
        args = startup_motion()
    result = ne.planar_inverse_dynamics(geometry, bodies, *args)
    energy = ne.mechanical_energy(geometry, bodies, *args)
    balance = ne.power_balance(result, energy)
    assert balance.peak_power_W > 1.0
    assert balance.relative_residual <= TOL, balance.relative_residual


def test_solve_residual(geometry, bodies):
    result = ne.planar_inverse_dynamics(geometry, bodies, *startup_motion())
    assert result.solve_residual_rel <= TOL


def _planar_com(mp, theta, p_WO):
    uv = np.array([mp.p_BoBcm_B[0], mp.p_BoBcm_B[2]])
    c, s = np.cos(theta), np.sin(theta)
    return p_WO + np.stack([c * uv[0] - s * uv[1], s * uv[0] + c * uv[1]], axis=-1)


def test_every_body_balances_about_its_centre_of_mass(geometry, bodies):
    """Rebuild every body's three equations about its centre of mass (not about
    the frame origin, as the solver does), with the centre-of-mass acceleration
    from a finite difference of its position rather than the rigid-body formula."""
    angle, rate, accel = startup_motion()
    result = ne.planar_inverse_dynamics(geometry, bodies, angle, rate, accel)
    h = 1e-4  # time step of the central differences [s]
    samples = {}
    for k, dt in (("m", -h), ("0", 0.0), ("p", h)):
        # Second-order Taylor step of the prescribed motion (exact to O(h^3)).
        phi = angle + rate * dt + 0.5 * accel * dt ** 2
        w = rate + accel * dt
        samples[k] = {p: solve_leg(geometry, phi + off, w, accel)
                      for p, off in topology.LEG_CRANK_OFFSET_RAD.items()}
        samples[k]["shaft_phi"] = phi
    legs = samples["0"]
    forces = result.joint_force_W_N
    scale = peak(result)

    def pose(name, k):
        if name == "shaft":
            return samples[k]["shaft_phi"], np.zeros((angle.size, 2))
        prefix = "left_" if name.startswith("left_") else "right_"
        link = name[len(prefix):]
        kin = samples[k][prefix]
        return kin.phi[topology.LINK_ANGLE_INDEX[link]], kin.p_AoP_W[topology.LINK_POINTS[link][0]]

    for name in topology.BODY_NAMES:
        mp = bodies[name]
        c = {k: _planar_com(mp, *pose(name, k)) for k in samples}
        a_cm = (c["p"] - 2 * c["0"] + c["m"]) / h ** 2
        theta_dot_dot = accel if name == "shaft" else \
            legs["left_" if name.startswith("left_") else "right_"].phi_ddot[
                topology.LINK_ANGLE_INDEX[name.split("_", 1)[1]]]
        sum_F = np.zeros_like(a_cm)
        sum_M = np.zeros(angle.size)
        for jname, prox, dist, point, prefix in topology.JOINTS:
            if name not in (prox, dist):
                continue
            F = forces[jname] * (1.0 if name == dist else -1.0)
            r = legs[prefix].p_AoP_W[point] - c["0"]
            sum_F += F
            sum_M += r[:, 0] * F[:, 1] - r[:, 1] * F[:, 0]
        if name == "shaft":
            sum_M += result.crank_torque_Nm
        weight = np.array([0.0, -mp.mass_kg * G])
        # Finite differences: O(h^2) truncation and O(eps/h^2) rounding, about 1e-7.
        np.testing.assert_allclose(sum_F + weight, mp.mass_kg * a_cm, rtol=0,
                                   atol=1e-6 * scale, err_msg=name)
        np.testing.assert_allclose(sum_M, mp.I_planar_kg_m2 * theta_dot_dot, rtol=0,
                                   atol=TOL * scale, err_msg=name)


def test_static_frame_reactions_carry_the_weight(geometry, bodies):
    phi = crank_samples(N_SAMPLES)
    result = ne.planar_inverse_dynamics(geometry, bodies, phi, 0.0, 0.0)
    weight = G * sum(b.mass_kg for b in bodies.values())
    Fz = sum(result.joint_force_W_N[j][:, 1] for j in topology.FRAME_JOINTS)
    Fx = sum(result.joint_force_W_N[j][:, 0] for j in topology.FRAME_JOINTS)
    np.testing.assert_allclose(Fz, weight, rtol=TOL, atol=0)
    np.testing.assert_allclose(Fx, 0.0, rtol=0, atol=TOL * weight)


def test_static_torque_is_the_potential_energy_gradient(geometry, bodies):
    """Virtual work, which fixes the torque's sign: holding the machine still
    takes u = dPE/dphi (counter-clockwise positive, like phi)."""
    phi = crank_samples(N_SAMPLES)
    result = ne.planar_inverse_dynamics(geometry, bodies, phi, 0.0, 0.0)
    h = 1e-5
    pe = [ne.mechanical_energy(geometry, bodies, phi + d, 0.0, 0.0).potential_energy_J
          for d in (-h, h)]
    dpe = (pe[1] - pe[0]) / (2 * h)
    scale = np.max(np.abs(result.crank_torque_Nm))
    assert scale > 0.1
    np.testing.assert_allclose(result.crank_torque_Nm, dpe, rtol=0, atol=1e-7 * scale)


def test_affine_in_patient_mass(geometry):
    masses = (40.0, 75.0, 150.0)
    models = [ne.machine_mass_properties(geometry, PatientConfig(m, 1.75)) for m in masses]
    angle, rate, accel = startup_motion()
    r = ne.planar_inverse_dynamics_many(geometry, models, angle, rate, accel)
    t = (masses[1] - masses[0]) / (masses[2] - masses[0])
    scale = peak(r[2])

    def check(a, b, c):
        np.testing.assert_allclose(b, a + t * (c - a), rtol=0, atol=TOL * scale)

    check(*(x.crank_torque_Nm for x in r))
    for name in r[0].joint_force_W_N:
        check(*(x.joint_force_W_N[name] for x in r))
    # The batched solve is the single solve.
    single = ne.planar_inverse_dynamics(geometry, models[1], angle, rate, accel)
    np.testing.assert_allclose(single.crank_torque_Nm, r[1].crank_torque_Nm, rtol=0,
                               atol=1e-12 * scale)


def test_left_at_phi_is_right_at_phi_plus_pi(geometry, bodies):
    phi = crank_samples(N_SAMPLES)
    at_phi = ne.planar_inverse_dynamics(geometry, bodies, phi, 4.0, 1.5)
    at_phi_pi = ne.planar_inverse_dynamics(geometry, bodies, phi + np.pi, 4.0, 1.5)
    scale = peak(at_phi)
    for name, *_ in topology.LEG_JOINTS:
        np.testing.assert_allclose(at_phi_pi.joint_force_W_N["right_" + name],
                                   at_phi.joint_force_W_N["left_" + name], rtol=0,
                                   atol=TOL * scale, err_msg=name)


def test_applied_sole_force_does_its_virtual_work_and_is_carried_by_the_frame(geometry,
                                                                              bodies):
    """A force F pushing on each sole at M (the stance load case of the synthesis):
    the crank power balance becomes u phi' + sum F . v_M = dE/dt, and the frame
    reactions carry the weight less the applied vertical forces."""
    args = startup_motion()
    kin = ne.machine_kinematics(geometry, *args)
    n = args[0].size
    F = {"left_": np.stack([np.full(n, 30.0), np.full(n, 400.0)], -1),
         "right_": np.stack([np.full(n, -20.0), np.linspace(0.0, 250.0, n)], -1)}
    applied = {p + "shank_LKM": (kin.legs[p].p_AoP_W["M"], F[p]) for p in topology.LEG_PREFIXES}
    loaded = ne.planar_inverse_dynamics(geometry, bodies, *args, external_forces=applied)
    energy = ne.mechanical_energy(geometry, bodies, *args)
    applied_power = sum(np.sum(F[p] * kin.legs[p].v_WP["M"], axis=1) for p in topology.LEG_PREFIXES)
    power = loaded.crank_torque_Nm * loaded.crank_rate_rad_s + applied_power
    scale = np.max(np.abs(energy.energy_rate_W)) + np.max(np.abs(applied_power))
    assert np.max(np.abs(power - energy.energy_rate_W)) <= TOL * scale
    frame = sum(loaded.joint_force_W_N[j] for j in topology.FRAME_JOINTS)  # on the machine
    # Frame + applied forces = total weight + total m a_cm (momentum balance), so the
    # difference to the unloaded solve is exactly the applied force.
    free = ne.planar_inverse_dynamics(geometry, bodies, *args)
    frame_free = sum(free.joint_force_W_N[j] for j in topology.FRAME_JOINTS)
    np.testing.assert_allclose(frame - frame_free, -(F["left_"] + F["right_"]),
                               atol=TOL * 1e3)


def test_dyad_by_dyad_solve_is_the_dense_solve(geometry, bodies):
    """The closed-form dyad route solves the same 51 equations: same torque and
    joint forces as the dense batched solve, with and without applied forces."""
    args = startup_motion()
    kin = ne.machine_kinematics(geometry, *args)
    n = args[0].size
    applied = {"left_shank_LKM": (kin.legs["left_"].p_AoP_W["M"],
                                  np.stack([np.full(n, 50.0), np.full(n, 600.0)], -1))}
    for forces in (None, applied):
        dense = ne.planar_inverse_dynamics(geometry, bodies, *args, external_forces=forces)
        dyad = ne.dyad_inverse_dynamics(geometry, bodies, *args, external_forces=forces)
        scale = peak(dense)
        assert np.max(np.abs(dyad.crank_torque_Nm - dense.crank_torque_Nm)) <= TOL * scale
        for name, F in dense.joint_force_W_N.items():
            assert np.max(np.abs(dyad.joint_force_W_N[name] - F)) <= TOL * scale, name
        assert dyad.solve_residual_rel <= TOL
