"""A basis that cannot be one is refused, naming what is wrong with it."""

import numpy as np
import pytest

from hexapod_envs.basis import Basis


def test_a_basis_with_no_action_is_refused_as_having_no_zone_indices():
    with pytest.raises(ValueError, match="next_zone entries must be zone indices in \\[0, 2\\)"):
        Basis("empty", np.zeros((2, 0), dtype=np.int64))


def test_the_zone_without_an_action_that_stays_is_named():
    with pytest.raises(ValueError, match="no action keeps a leg in zone 1 "):
        Basis("restless", [[0, 1], [0, 0], [2, 0]])
