"""PettingZoo's checkers, called as PettingZoo's docs call them, and the advice they give that the
design answers (any other warning fails the test)."""

import warnings

import pettingzoo.test as pzt

NAMING_ADVICE = (
    'We recommend agents to be named in the format <descriptor>_<number>, like "player_0"'
)
"""The agents keep the paper's leg names (see the README)."""
PROBE_ADVICE = "options: unknown key(s) ['options'] ignored; the keys are ['init']"
"""The envs' answer to the API tests' probe ``reset(seed=0, options={"options": 1})``: an unknown
reset-option key is ignored with a warning (docs/design.md §4)."""
DESIGNED_ADVICE = {
    NAMING_ADVICE,
    PROBE_ADVICE,
    "Agents have different observation space sizes",  # sparse coupling: 3 legs seen, or 4
    "Observations are different shapes",
    "Observation numpy array is all zeros.",  # zone 0 everywhere is a joint state like any other
}
"""The checkers' advisory warnings that the design answers."""


def pettingzoo_checkers_advice(make_parallel, make_aec, render: bool = True) -> set[str]:
    """Run ``parallel_api_test``, ``parallel_seed_test``, ``api_test``, ``seed_test`` (and
    ``render_test``, if ``render``) on the envs of ``make_parallel`` and ``make_aec``, with the
    arguments of PettingZoo's docs; the warnings they gave."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pzt.parallel_api_test(make_parallel(), num_cycles=1000)
        pzt.parallel_seed_test(make_parallel, num_cycles=10)
        pzt.api_test(make_aec(), num_cycles=1000, verbose_progress=False)
        pzt.seed_test(make_aec, num_cycles=10)
        if render:
            pzt.render_test(make_aec)
    return {str(w.message) for w in caught}
