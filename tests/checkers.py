"""PettingZoo's checkers as the env tests run them: the advice they give that the design answers,
and their probe of reset's keywords."""

import warnings

import pettingzoo.test as pzt

NAMING_ADVICE = (
    'We recommend agents to be named in the format <descriptor>_<number>, like "player_0"'
)
"""The agents keep the paper's leg names (see the README)."""
DESIGNED_ADVICE = {
    NAMING_ADVICE,
    "Agents have different observation space sizes",  # sparse coupling: 3 legs seen, or 4
    "Observations are different shapes",
    "Observation numpy array is all zeros.",  # zone 0 everywhere is a joint state like any other
}
"""The checkers' advisory warnings that the design answers; any other warning fails the test."""
CHECKERS_PROBE = {"options": 1}
"""What PettingZoo's API tests first pass to reset, to see that it takes the keywords."""


def answering_the_checkers_probe(env):
    """``env``, whose reset answers the API tests' probe ``reset(seed=0, options={"options": 1})``
    as a reset without options: the envs refuse unknown reset options
    (``test_reset_refuses_unknown_options``); the checkers check everything else as it is."""
    parallel = env.unwrapped
    reset = parallel.reset

    def reset_answering_the_probe(seed=None, options=None):
        return reset(seed=seed, options=None if options == CHECKERS_PROBE else options)

    parallel.reset = reset_answering_the_probe
    return env


def pettingzoo_checkers_advice(make_parallel, make_aec, cycles: int, render: bool) -> set[str]:
    """Run ``parallel_api_test`` over ``cycles`` cycles, ``api_test`` and ``seed_test`` over half
    as many (and ``render_test``, if ``render``) on the envs of ``make_parallel`` and
    ``make_aec``, answering the probe; the advisory warnings they gave."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pzt.parallel_api_test(answering_the_checkers_probe(make_parallel()), num_cycles=cycles)
        pzt.api_test(answering_the_checkers_probe(make_aec()), num_cycles=cycles // 2)
        pzt.seed_test(make_aec, num_cycles=cycles // 2)
        if render:
            pzt.render_test(make_aec)
    return {str(w.message) for w in caught}
