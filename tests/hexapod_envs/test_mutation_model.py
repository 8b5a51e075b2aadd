"""The basis behaviour that makes a move (over whole tables; the move none makes refused), joint
tables stored past 2 ** 16 states and compiled on a progress bar, and the start asked for."""

import itertools

import numpy as np
import pytest
from tqdm import tqdm

from hexapod_envs import HexapodConfig, HexapodModel
from hexapod_envs.model import JointTables
from hexapod_envs.zones import Discretization


@pytest.mark.parametrize("basis", ["cyclic", "goto"])
def test_the_lowest_behaviour_that_makes_each_move_is_found_for_every_leg(basis):
    """Every leg, every zone, every zone some behaviour reaches (a stuck leg only its own): the
    behaviour found makes the move and no lower one does; a batch of several robots at once."""
    model = HexapodModel(HexapodConfig(zones=4, basis=basis, faults={"R2": "stuck"}))
    table = model.leg_next  # [L, Z, M]
    n_zones = model.discretization.n_zones
    for leg, zone in itertools.product(range(model.n_legs), range(n_zones)):
        for after in np.unique(table[leg, zone]):
            action = model.basis_actions(np.array([zone]), np.array([after]), np.array([leg]))[0]
            assert table[leg, zone, action] == after
            assert (table[leg, zone, :action] != after).all()
    rng = np.random.default_rng(0)
    zones = rng.integers(0, n_zones, size=(5, model.n_legs))
    actions = rng.integers(0, table.shape[2], size=zones.shape)
    after = table[np.arange(model.n_legs), zones, actions]
    found = model.basis_actions(zones, after)
    assert found.shape == zones.shape
    np.testing.assert_array_equal(table[np.arange(model.n_legs), zones, found], after)


def test_a_move_no_behaviour_makes_is_refused_naming_the_option_the_first_leg_and_its_zones():
    """Cyclic: from ``C`` a leg stays or moves on to ``A``; ``L3`` and ``R3`` asked to go back to
    ``B``, the error names ``L3``, the first."""
    model = HexapodModel(HexapodConfig(zones=3, basis="cyclic"))
    zones, after = np.array([0, 1, 2, 0, 1, 2]), np.array([1, 1, 1, 0, 2, 1])
    with pytest.raises(ValueError, match=r"^cycle: no basis behaviour moves L3 from zone C to B$"):
        model.basis_actions(zones, after, option="cycle")
    batch, batch_after = np.stack([zones, zones]), np.stack([(zones + 1) % 3, after])
    with pytest.raises(ValueError, match=r"^cycle: no basis behaviour moves L3 from zone C to B$"):
        model.basis_actions(batch, batch_after, option="cycle")  # robot 1 of a batch of 2


def many_zones(n_zones: int) -> Discretization:
    """A cycle of ``n_zones`` zones: one airborne, then the ground alternating front and back."""
    feet = (None, *(("front", "back") * n_zones)[: n_zones - 1])
    return Discretization("ABCDEFGHIJKLMNOPQRSTUVWXYZ"[:n_zones], feet)


@pytest.mark.parametrize(("n_zones", "dtype"), [(16, np.uint16), (17, np.int32)])
def test_next_states_fit_their_storage_on_either_side_of_two_to_the_sixteen(n_zones, dtype):
    """Four legs over 16 zones are 65536 states (the most uint16 numbers), over 17 zones 83521:
    the compiled next state of a sample of entries is the step's, in the documented type."""
    model = HexapodModel(HexapodConfig(n_pairs=2, zones=many_zones(n_zones)))
    tables = JointTables.compile(model)
    assert tables.next_state.dtype == dtype
    rng = np.random.default_rng(n_zones)
    states = np.concatenate([[model.n_states - 1], rng.integers(0, model.n_states, 300)])
    actions = rng.integers(0, model.n_joint_actions, len(states))
    next_zones, _, _ = model.step(model.decode_state(states), model.decode_action(actions))
    np.testing.assert_array_equal(
        tables.next_state[states, actions], model.encode_state(next_zones)
    )


def test_compiling_on_a_progress_bar_compiles_the_same_tables(monkeypatch):
    monkeypatch.setattr(tqdm, "monitor_interval", 0)
    model = HexapodModel(HexapodConfig(zones=3))
    plain, shown = JointTables.compile(model), JointTables.compile(model, progress_bar=True)
    for name in ("next_state", "outcome", "outcome_clicks", "outcome_fallen"):
        np.testing.assert_array_equal(getattr(plain, name), getattr(shown, name))


def test_a_start_given_is_the_start_parsed_and_none_is_the_configured_one():
    model = HexapodModel(HexapodConfig(zones=3, init="BCBCBC"))
    assert model.start("ABCABC").tolist() == [0, 1, 2, 0, 1, 2]
    assert model.start().tolist() == [1, 2, 1, 2, 1, 2]


def test_compiling_shows_a_bar_only_when_asked_and_clears_it(capsys, monkeypatch):
    monkeypatch.setattr(tqdm, "monitor_interval", 0)  # no monitor thread left to a fork
    model = HexapodModel(HexapodConfig(zones=3))
    JointTables.compile(model)
    assert capsys.readouterr().err == ""
    JointTables.compile(model, progress_bar=True)
    err = capsys.readouterr().err
    assert "joint tables" in err and "block" in err
    assert err.split("\r")[-1].strip() == ""  # left=False: the bar is erased when done


@pytest.mark.parametrize("coupling", ["sparse", "full"])
def test_each_legs_observation_index_encodes_itself_first_then_its_neighbours(coupling):
    """Over every joint state: a leg's index is the mixed-radix number of its own zone and its
    neighbours' (in :attr:`neighbours` order), a bijection onto ``[0, n_zones ** k)``."""
    model = HexapodModel(HexapodConfig(zones=3, coupling=coupling))
    zones = model.decode_state(np.arange(model.n_states))
    index = model.observe_index(zones)
    assert index.dtype == np.int64
    for leg, seen in enumerate(model.neighbours):
        digits = zones[:, seen]
        radix = model.n_zones ** np.arange(len(seen) - 1, -1, -1)
        np.testing.assert_array_equal(index[:, leg], digits @ radix)
        assert seen[0] == leg and len(np.unique(index[:, leg])) == model.n_zones ** len(seen)


def test_a_start_as_zone_indices_is_checked_and_errors_name_the_option():
    model = HexapodModel(HexapodConfig(zones=3))
    assert model.parse_init([0, 1, 2, 2, 1, 0]).tolist() == [0, 1, 2, 2, 1, 0]
    with pytest.raises(ValueError, match=r"^start: expected a zone string, 'random' or 6 zone"):
        model.parse_init([0, 1, 2], option="start")
    with pytest.raises(ValueError, match=r"^start: expected 6 zone letters"):
        model.parse_init("BCBCBX", option="start")
