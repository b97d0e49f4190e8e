"""Robots and their dynamics from Python, against independent truth: the mass matrix's
symmetry and definiteness, inverse vs forward dynamics, G as h at rest, the power balance
dE/dt = q̇ᵀτ by finite differences, and the errors of a bad robot file."""

import numpy as np
import pytest

import smc


def test_presets():
    assert {"pendulum1", "planar2", "cool3", "arm6"} <= set(smc.preset_names())


def test_robot_fields(cool3):
    assert cool3.dof == 3
    assert cool3.joint_names == ["base_yaw", "shoulder", "elbow"]
    assert cool3.home_rad.shape == (3,)
    assert np.all(cool3.lower_rad < cool3.upper_rad)
    assert np.all(cool3.stiffness_nm_per_rad > 0)
    assert cool3.content_hash.startswith("fnv1a64:")


def test_mass_matrix_symmetric_positive(cool3):
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform(cool3.lower_rad, cool3.upper_rad)
        m = cool3.mass_matrix_kg_m2(q)
        assert m.shape == (3, 3)
        np.testing.assert_allclose(m, m.T, atol=1e-14)
        assert np.all(np.linalg.eigvalsh(m) > 0)


def test_inverse_forward_dynamics_agree(cool3):
    rng = np.random.default_rng(2)
    q, qd, qdd = rng.normal(size=3) * 0.5, rng.normal(size=3), rng.normal(size=3) * 3
    tau = cool3.inverse_dynamics_nm(q, qd, qdd)
    np.testing.assert_allclose(tau, cool3.mass_matrix_kg_m2(q) @ qdd + cool3.bias_torque_nm(q, qd),
                               rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(cool3.forward_dynamics_rad_s2(q, qd, tau), qdd, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(cool3.bias_torque_nm(q, np.zeros(3)), cool3.gravity_torque_nm(q),
                               atol=1e-12)
    np.testing.assert_allclose(cool3.coriolis_torque_nm(q, qd) + cool3.gravity_torque_nm(q),
                               cool3.bias_torque_nm(q, qd), rtol=1e-10, atol=1e-12)


def test_power_balance(cool3):
    """d(KE + PE)/dt = q̇ᵀτ along q(t) = q0 + v t + a t²/2 (central differences)."""
    q0, v, a = np.array([0.2, -0.4, 0.7]), np.array([0.5, -0.3, 0.8]), np.array([1.0, 2.0, -1.5])
    t, h = 0.3, 1e-5

    def energy(s):
        q, qd = q0 + v * s + 0.5 * a * s * s, v + a * s
        return cool3.kinetic_energy_j(q, qd) + cool3.potential_energy_j(q)

    q, qd = q0 + v * t + 0.5 * a * t * t, v + a * t
    power = qd @ cool3.inverse_dynamics_nm(q, qd, a)
    assert (energy(t + h) - energy(t - h)) / (2 * h) == pytest.approx(power, rel=1e-6, abs=1e-9)


def test_wrong_shape_names_the_argument(cool3):
    with pytest.raises(ValueError, match=r"q_rad: 2 values, expected 3"):
        cool3.mass_matrix_kg_m2([0.0, 0.0])


def test_overrides_are_checked_naming_the_argument():
    assert smc.load_robot("pendulum1", kp=200, vin_v=7.4).name == "pendulum1"
    with pytest.raises(smc.InputError) as e:
        smc.load_robot("pendulum1", kp=20000)
    assert e.value.source == "kp"
    assert str(e.value) == "kp: 20000 is outside 0..16383"


def test_unknown_robot_is_an_input_error():
    with pytest.raises(smc.InputError) as e:
        smc.load_robot("no_such_robot")
    assert "no_such_robot" in str(e.value)
    assert isinstance(e.value, ValueError)


def test_bad_robot_file_names_line_and_field(tmp_path, source_dir):
    robots = source_dir / "plant" / "robots"
    lines = (robots / "cool3.yaml").read_text().splitlines()
    line = next(i for i, l in enumerate(lines) if "p_gain_raw: 800" in l)
    lines[line] = lines[line].replace("p_gain_raw: 800", "p_gain_raw: many")
    bad = tmp_path / "cool3.yaml"
    bad.write_text("\n".join(lines) + "\n")
    (tmp_path / "cool3.urdf").write_text((robots / "cool3.urdf").read_text())
    with pytest.raises(smc.InputError) as e:
        smc.load_robot(str(bad))
    assert e.value.source == str(bad)
    assert e.value.line == line + 1
    assert "p_gain_raw" in e.value.field
    assert str(e.value).startswith(f"{bad}:{line + 1}: ")


def test_excitation_and_samples(cool3):
    t = smc.excitation(cool3, "multisine", duration_s=2.0)
    assert t.dof == 3 and t.duration_s == pytest.approx(2.0)
    s = t.samples(0.01)
    assert s["position_rad"].shape == (201, 3)
    q, qd, qdd = t.sample(0.5)
    # The velocity is the derivative of the position (central differences).
    qp, _, _ = t.sample(0.5 + 1e-6)
    qm, _, _ = t.sample(0.5 - 1e-6)
    np.testing.assert_allclose((qp - qm) / 2e-6, qd, rtol=1e-5, atol=1e-7)
    with pytest.raises(ValueError, match="t_s: not a finite number"):
        t.sample(float("nan"))
    with pytest.raises(smc.InputError) as e:
        smc.excitation(cool3, "multisine", amplitude_rad=9.0)
    assert e.value.source == "amplitude_rad"


def test_trajectory_from_samples_interpolates():
    time = np.linspace(0.0, 1.0, 11)
    q = np.column_stack([np.sin(time), 2 * time])
    t = smc.trajectory_from_samples(time, q)
    np.testing.assert_allclose(t.sample(0.5)[0], [np.sin(0.5), 1.0], atol=1e-12)
    with pytest.raises(ValueError, match=r"time_s\[2\]"):
        smc.trajectory_from_samples(np.array([0.0, 0.1, 0.1]), np.zeros((3, 1)))
