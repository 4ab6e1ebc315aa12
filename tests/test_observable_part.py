"""reduction.observable_part: the part of an observer model that reaches the
estimated inputs, on hand-made state spaces whose answer is known."""

import numpy as np
import pytest

from rfsea_gen.reduction import StateSpace, UndetectableError, observable_part


def _ss(states, A, B, C, estimated, units=None):
    A, B, C = (np.array(m, dtype=float) for m in (A, B, C))
    return StateSpace(states=tuple(states), state_units=tuple(units or ["1"] * len(states)),
                      inputs=("u",)[: B.shape[1]], estimated=tuple(estimated),
                      outputs=tuple(f"y{j}" for j in range(C.shape[0])), A=A, B=B, C=C,
                      D=np.zeros((C.shape[0], B.shape[1])), basis=np.eye(len(states)))


def _mass(measure, damping=0.0, m=2.0):
    """A mass (position p, velocity v) pushed by a known u and an estimated F."""
    A = [[0, 1, 0], [0, -damping / m, 1 / m], [0, 0, 0]]
    return _ss(["p", "v", "F"], A, [[0], [1 / m], [0]], [measure], ["F"],
               units=["m", "m/s", "N"])


def test_a_tachometer_alone_leaves_out_the_position():
    ss = observable_part(_mass([0, 1, 0], damping=3.0))
    assert ss.states == ("v", "F") and ss.state_units == ("m/s", "N")
    np.testing.assert_array_equal(ss.A, [[-1.5, 0.5], [0, 0]])
    np.testing.assert_array_equal(ss.B, [[0.5], [0]])
    np.testing.assert_array_equal(ss.C, [[1, 0]])
    np.testing.assert_array_equal(ss.basis, np.eye(3)[:, 1:])
    assert ss.notes == ("left out p: not observable from (y0) and it does not reach F",)


@pytest.mark.parametrize("C", [[[1, 0, 0]], [[1, 0, 0], [0, 1, 0]]])
def test_an_observable_model_is_left_as_it_is(C):
    full = _ss(["p", "v", "F"], [[0, 1, 0], [0, 0, 0.5], [0, 0, 0]], [[0], [0.5], [0]], C,
               ["F"])
    assert observable_part(full) is full


def test_a_decaying_unobservable_mode_stays():
    """An unmeasured first-order lag feeding nothing: invisible but decaying,
    so the filter keeps it (it forgets its own error)."""
    full = _ss(["p", "v", "z", "F"],
               [[0, 1, 0, 0], [0, 0, 0, 0.5], [0, 0, -4.0, 0], [0, 0, 0, 0]],
               [[0], [0.5], [1.0], [0]], [[1, 0, 0, 0]], ["F"])
    assert observable_part(full) is full


def _chain(estimated_on_both=False):
    """Two masses on a spring, only the deflection p1 - p2 measured: the common
    motion (a rigid body) is invisible. States p1, p2, v1, v2, F (on mass 2),
    and G (on mass 1) when ``estimated_on_both``."""
    k, m1, m2 = 100.0, 1.0, 4.0
    A = np.zeros((6, 6))
    A[0, 2] = A[1, 3] = 1
    A[2, :2] = [-k / m1, k / m1]
    A[3, :2] = [k / m2, -k / m2]
    A[3, 4] = 1 / m2
    A[2, 5] = 1 / m1
    B = np.zeros((6, 1))
    B[2, 0] = 1 / m1
    C = [[1, -1, 0, 0, 0, 0]]
    states = ["p1", "p2", "v1", "v2", "F", "G"]
    if estimated_on_both:
        return _ss(states, A, B, C, ["F", "G"])
    return _ss(states[:5], A[:5, :5], B[:5], [C[0][:5]], ["F"])


def test_a_rigid_body_of_several_states_is_counted_relative():
    """Only the deflection seen, no friction to ground: the common position and
    the common velocity are both left out; the kept position and velocity count
    relative to the dropped ones, named ``<name>_rel``, or after the
    coordinate they equal when the caller names it."""
    full = _chain()
    ss = observable_part(full)
    assert len(ss.states) == 3 and ss.states[-1] == "F"
    assert all(name.endswith("_rel") for name in ss.states[:2])
    assert ss.notes[0].startswith("left out ") and ss.notes[0].endswith("does not reach F")
    for name in ss.states[:2]:
        assert any(n.startswith(f"the filter's state {name} is ") for n in ss.notes), ss.notes
    # the quotient has the full model's transfer from u, and from the force state, to y
    e_full, e_red = np.eye(5)[:, [4]], np.eye(3)[:, [2]]
    for s in (0.3j, 2.0 + 7j):
        for B_full, B_red in ((full.B, ss.B), (e_full, e_red)):
            g_full = full.C @ np.linalg.solve(s * np.eye(5) - full.A, B_full)
            g_red = ss.C @ np.linalg.solve(s * np.eye(3) - ss.A, B_red)
            np.testing.assert_allclose(g_red, g_full, rtol=1e-12)
    rows = {"d": np.array([1.0, -1.0, 0, 0, 0]), "d_dot": np.array([0, 0, 1.0, -1.0, 0])}
    candidates = {**rows, **{f"{k}_neg": -v for k, v in rows.items()}}
    named = observable_part(full, named=candidates)
    assert {n.removesuffix("_neg") for n in named.states[:2]} == {"d", "d_dot"}, named.states


def test_an_undetectable_estimated_input_is_named():
    """Forces on both masses, only the deflection seen: their sum in proportion
    to the masses accelerates the pair unseen; the refusal names that combination."""
    with pytest.raises(UndetectableError) as info:
        observable_part(_chain(estimated_on_both=True))
    message = str(info.value)
    assert "in the direction" in message and "F" in message and "G" in message
    assert "\n" not in message


def test_two_forces_on_one_mass_name_their_difference():
    A = [[0, 1, 0, 0], [0, -1.0, 1.0, 1.0], [0, 0, 0, 0], [0, 0, 0, 0]]
    ss = _ss(["p", "v", "F_1", "F_2"], A, [[0], [1], [0], [0]], [[1, 0, 0, 0]],
             ["F_1", "F_2"])
    with pytest.raises(UndetectableError, match=r"in the direction F_1 - F_2, is invisible"):
        observable_part(ss)
