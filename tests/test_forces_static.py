"""Mount forces per mode and static deflection."""

import numpy as np

import mountopt
from mountopt.model.assembly import rotation_matrix


def test_mode_forces_largest_magnitude_is_one(v6):
    forces = mountopt.analyze(v6).mount_forces
    np.testing.assert_allclose(forces.abs().max(axis=0).to_numpy(), 1.0)
    assert list(forces.index.get_level_values("mount").unique()) == ["1", "2", "3", "4"]


def test_mode_forces_are_k_times_mount_deflection(v6):
    """F = K u (eq. 5): the mount forces, turned to body axes and summed, give K u."""
    r = mountopt.analyze(v6)
    u = r.mode_shapes.to_numpy()
    raw = r.local_mount_forces  # (mount, axis, mode), unscaled
    total_force = sum(
        rotation_matrix(np.asarray(m.orientation)) @ raw[i] for i, m in enumerate(v6.mounts)
    )
    np.testing.assert_allclose(total_force, (v6.stiffness_matrix() @ u)[:3], rtol=1e-9, atol=1e-6)


def test_force_share_sums_to_100(v6):
    share = mountopt.analyze(v6).mount_force_share
    np.testing.assert_allclose(share.sum(axis=0), 100.0)


def test_static_equilibrium(v6):
    """The mount forces carry the weight: sum R f = m g and sum r x (R f) = 0."""
    st = mountopt.analyze(v6).static
    rows = st.mounts
    force = np.zeros(3)
    moment = np.zeros(3)
    for m in v6.mounts:
        f_local = rows.loc[m.name, ["force_compression_N", "force_lateral_N", "force_fore_aft_N"]]
        f = rotation_matrix(np.asarray(m.orientation)) @ f_local.to_numpy(dtype=float)
        force += f
        moment += np.cross(np.asarray(m.position) - np.asarray(v6.body.cg), f)
    weight = v6.body.mass * np.array(v6.body.gravity)
    # round-off of a solve with cond(K) ~ 1e3: 1e-10 of the weight is ample
    np.testing.assert_allclose(force, weight, rtol=0, atol=1e-10 * np.linalg.norm(weight))
    np.testing.assert_allclose(moment, 0.0, atol=1e-10 * np.linalg.norm(weight))


def test_static_under_a_given_load(table):
    """A torque about z on the decoupled table turns it by M / k_rz and nothing else."""
    k_rz = 4 * (5e4 * 0.3**2 + 8e4 * 0.4**2)
    st = mountopt.static_deflection(table, force=[0, 0, 0], moment=[0, 0, 100.0], name="torque")
    np.testing.assert_allclose(
        st.cg_displacement.to_numpy(), [0, 0, 0, 0, 0, 100.0 / k_rz], atol=1e-15
    )
