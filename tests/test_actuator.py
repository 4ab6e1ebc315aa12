"""The pipeline object: ``rfsea_gen.load`` and ``Actuator``, on a shipped topology and
on a rotary joint written for this test (torques in N m, a joint angle in rad)."""

import numpy as np
import pytest

import rfsea_gen
from rfsea_gen.errors import DesignError, RfseaError, TopologyError

from topologies import ROTARY


@pytest.fixture(scope="module")
def rotary(tmp_path_factory):
    path = tmp_path_factory.mktemp("rotary") / "rotary_joint.toml"
    path.write_text(ROTARY)
    return rfsea_gen.load(path)


def test_load_carries_every_stage(rotary):
    assert rotary.name == "rotary_joint"
    assert rotary.derivation.topology is rotary.topology
    assert rotary.model.states == ("theta_m", "theta_l", "theta_m_dot", "theta_l_dot", "tau_ext")
    assert rotary.model.state_units == ("rad", "rad", "rad/s", "rad/s", "N*m")
    assert rotary.observers.model is rotary.model
    # no [control] table: the controller's impedance targets are scaled from the
    # joint itself, in its own units (kg*m^2, N*m*s/rad, N*m/rad), not the paper's
    assert rotary.controller is not None and rotary.controller_note is None
    assert rotary.controller.scaled
    assert rotary.controller.units.stiffness == "N*m/rad"


def test_overrides_replace_parameter_values(tmp_path):
    path = tmp_path / "rotary_joint.toml"
    path.write_text(ROTARY)
    stiff = rfsea_gen.load(path, K_t=600.0)
    assert stiff.model.parameters["K_t"] == 600.0
    with pytest.raises(TopologyError, match="parameters.K_x: no such parameter"):
        rfsea_gen.load(path, K_x=1.0)


def test_state_space_has_names_and_matches_the_model(rotary):
    control = pytest.importorskip("control")
    sys = rotary.state_space()
    assert isinstance(sys, control.StateSpace)
    assert sys.state_labels == list(rotary.model.states)
    assert sys.input_labels == ["tau_m"] and sys.output_labels == ["theta_m", "theta_l"]
    np.testing.assert_array_equal(sys.A, rotary.model.A)
    plant = rotary.state_space(augmented=False)
    assert plant.input_labels == ["tau_m", "tau_ext"]
    assert plant.output_labels == ["theta_m", "theta_l"]


def test_transfer_agrees_with_the_second_order_model(rotary):
    pytest.importorskip("control")
    g = rotary.transfer()
    s = 2j * np.pi * np.array([0.7, 3.0, 40.0])
    direct = rotary.model.transfer(s)
    for i in range(2):
        for j in range(2):
            np.testing.assert_allclose(g[i, j](s), direct[:, i, j], rtol=1e-8)
    np.testing.assert_allclose(rotary.transfer_matrix()(s), direct, rtol=1e-8)


def test_render_write_and_stale(rotary, tmp_path):
    rendered = rotary.render()
    assert sorted(rendered) == sorted([f"rotary_joint/rotary_joint_{k}" for k in
                                       ("observer.h", "observer.py", "observer_q.h",
                                        "control.h", "control.py", "context.json")]
                                      + ["rotary_joint/CMakeLists.txt",
                                         "rotary_joint/library.json"])
    assert rotary.stale(tmp_path)  # nothing written yet
    result = rotary.write(tmp_path)
    assert set(result.rewritten) == set(result.files) == {tmp_path / r for r in rendered}
    assert rotary.stale(tmp_path) == []
    assert rotary.write(tmp_path).rewritten == ()  # unchanged files are left alone


def test_derivation_needs_no_observer_section(tmp_path):
    text = ROTARY[:ROTARY.index("[observer]")]
    path = tmp_path / "no_observer.toml"
    path.write_text(text)
    act = rfsea_gen.load(path)
    assert act.model.A.shape == (5, 5)          # ss and tf work
    with pytest.raises(DesignError, match=r"no_observer.toml: observer: missing section"):
        act.observers


def test_no_known_input_means_no_controller_and_says_why(tmp_path):
    text = (ROTARY.replace('tau_m = { unit = "N*m", acts_on = "theta_m", description = '
                           '"motor torque" }\n', ""))
    path = tmp_path / "passive.toml"
    path.write_text(text)
    act = rfsea_gen.load(path)
    assert act.controller is None
    assert "known input" in act.controller_note
    assert "rotary_joint/rotary_joint_observer.h" in act.render()


def test_errors_are_one_hierarchy(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text(ROTARY.replace('value = 0.05', 'value = -0.05'))
    with pytest.raises(RfseaError) as err:
        rfsea_gen.load(path)
    assert isinstance(err.value, ValueError)
    assert err.value.path == str(path) and err.value.key == "parameters.J_l.value"
    assert str(err.value).count("\n") == 0


def test_plant_without_an_estimated_input_is_a_located_error(rotary, tmp_path):
    from rfsea_gen.plant import plant_io

    text = ROTARY.replace('tau_ext = { unit = "N*m", acts_on = "theta_l", estimated = true, '
                          'description = "external torque" }\n', "")
    text = text[:text.index("[observer]")]
    path = tmp_path / "no_force.toml"
    path.write_text(text)
    plant = rfsea_gen.load(path).model
    with pytest.raises(DesignError, match="no_force.toml: inputs: .* no estimated input"):
        plant_io(plant, rotary.model)
