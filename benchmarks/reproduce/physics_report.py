"""The report's physics section: the MuJoCo body beside the kinematic model, in numbers, and in
words where the two disagree (every sentence is made from the stage's figures,
:mod:`benchmarks.reproduce.physics_files`)."""

from __future__ import annotations

from collections.abc import Sequence

from benchmarks.reproduce.markdown import percent, table
from benchmarks.reproduce.physics import BODY, FILES, MODEL, PLACES
from benchmarks.sweep.plots import learner_name
from hexapod_envs.physics.agreement import UNDEFINED_CORRELATION


def _mean(line: dict, scored: str, metric: str = "return_ratio") -> float:
    return line[scored][metric]["mean"]


def _learned(data: dict, where: str) -> list[dict]:
    return [line for line in data["lines"] if line["learned_on"] == where]


def _order(names: Sequence[str]) -> str:
    return " > ".join(learner_name(name) for name in names)


def _step(value: int | None) -> str:
    return "-" if value is None else f"step {value}"


def _settles(walk: dict, where: str) -> str:
    step = walk[where]["tripod_from"]
    if step is None:
        return f"it is not on the tripod at the end of {walk['steps']} steps on {PLACES[where]}"
    return f"it walks the tripod from step {step} on {PLACES[where]}"


def _settling(walk: dict) -> str:
    steps = {walk[where]["tripod_from"] for where in (MODEL, BODY)}
    if steps == {None}:
        return f"on neither is it on the tripod at the end of {walk['steps']} steps"
    if len(steps) == 1:
        return f"on both it walks the tripod from step {steps.pop()}"
    return f"{_settles(walk, BODY)} and {_settles(walk, MODEL)}"


def _ranking(ranking: dict) -> str:
    return (
        f"learned on {PLACES[ranking['learned_on']]} and scored on {PLACES[ranking['scored_on']]}: "
        f"{_order(ranking['order'])}"
    )


def _swap(swap: dict) -> str:
    first, second = (learner_name(name) for name in swap["learners"])
    noise = "within" if swap["intervals_overlap"] else "**beyond**"
    return f"{first} now above {second}, {noise} the seeds' intervals"


def tripods_table(data: dict) -> str:
    header = [
        "gait",
        "start",
        "speed (clicks/step): model",
        "body",
        "falls: model",
        "body",
        "10-step return / best: model",
        "body",
        "walks the tripod from: model",
        "body",
    ]
    rows = []
    for walk in data["tripods"]:
        model, on_body = walk[MODEL], walk[BODY]
        rows.append(
            [
                walk["name"],
                walk["start"],
                f"{model['speed']:.2f}",
                f"{on_body['speed']:.2f} ({percent(on_body['speed'] / model['speed'])})"
                if model["speed"] > 0
                else f"{on_body['speed']:.2f}",
                model["falls"],
                on_body["falls"],
                f"{model['return_ratio']:.3f}",
                f"{on_body['return_ratio']:.3f}",
                _step(model["tripod_from"]),
                _step(on_body["tripod_from"]),
            ]
        )
    return table(header, rows, align="llrrrrrrll")


def agreement_table(data: dict) -> str:
    names = {
        "fall_agreement": "the two agree on falling",
        "chance": "... as independent falls at these rates would",
        "kinematic_falls": "the model falls",
        "physics_falls": "the body falls",
        "missed_falls": "the model falls, the body stands",
        "extra_falls": "the body falls, the model stands",
        "next_state_agreement": "the body ends in the model's next joint state",
        "reward_correlation": "correlation of the rewards (falls penalised)",
        "clicks_correlation": "correlation of the distance, where neither falls",
    }
    variants = list(data["agreement"])
    rows = []
    for key, name in names.items():
        values = [data["agreement"][v][key] for v in variants]
        cells = [correlation(x) if key.endswith("correlation") else percent(x) for x in values]
        rows.append([name, *cells])
    pairs = data["agreement"][variants[0]]["pairs"]
    text = table(
        [f"of {pairs} random (joint state, joint action) pairs", *variants],
        rows,
        align="l" + "r" * len(variants),
    )
    undefined = any(
        data["agreement"][v][k] is None for v in variants for k in names if k.endswith("relation")
    )
    return text + (f"\nn/a: {UNDEFINED_CORRELATION}.\n" if undefined else "")


def correlation(value: float | None) -> str:
    """Return a correlation in the report; ``n/a`` where it is undefined (None)."""
    return "n/a" if value is None else f"{value:.2f}"


def disagreements(data: dict) -> list[str]:
    """Where the body and the model disagree, a sentence each, from the figures."""
    out = []
    for variant, a in data["agreement"].items():
        most = (
            "steps the model calls unstable that the body stands through"
            if a["missed_falls"] >= a["extra_falls"]
            else "falls of the body that the model does not predict"
        )
        out.append(
            f"With {variant}, over {a['pairs']} random steps, the model falls on "
            f"{percent(a['kinematic_falls'])} and the body on {percent(a['physics_falls'])}; "
            f"they agree on {percent(a['fall_agreement'])} of them (independent falls at the "
            f"same rates would agree on {percent(a['chance'])}). The disagreements are mostly "
            f"{most} ({percent(a['missed_falls'])} of the steps, against "
            f"{percent(a['extra_falls'])} the other way). Their rewards correlate at "
            f"{correlation(a['reward_correlation'])} ({correlation(a['clicks_correlation'])} for "
            "the distance of "
            f"the steps where neither falls), and the body ends the step in the model's next "
            f"joint state on {percent(a['next_state_agreement'])} of them."
        )
    for walk in data["tripods"]:
        model, on_body = walk[MODEL], walk[BODY]
        if model["speed"] > 0:
            out.append(
                f"From {walk['start']}, {walk['name']} walks {on_body['speed']:.2f} clicks/step "
                f"on the body, {percent(on_body['speed'] / model['speed'])} of its "
                f"{model['speed']:.2f} on the model, with {on_body['falls']} falls in "
                f"{walk['steps']} steps (the model: {model['falls']}); {_settling(walk)}."
            )
    on_model, on_body = _learned(data, MODEL), _learned(data, BODY)
    if on_model:
        lower = [line for line in on_model if _mean(line, BODY) < _mean(line, MODEL)]
        scores = ", ".join(
            f"{learner_name(line['learner'])} {_mean(line, BODY):.2f} against "
            f"{_mean(line, MODEL):.2f}"
            for line in on_model
        )
        out.append(
            f"Tables learned on the model score lower on the body for {len(lower)} of the "
            f"{len(on_model)} learners (greedy 10-step return / optimum, on the body against on "
            f"the model): {scores}."
        )
    if on_model and on_body:
        model_tables = {line["learner"]: line for line in on_model}
        better = [
            learner_name(line["learner"])
            for line in on_body
            if _mean(line, BODY) > _mean(model_tables[line["learner"]], BODY)
        ]
        scores = ", ".join(
            f"{learner_name(line['learner'])} {_mean(line, BODY):.2f} against "
            f"{_mean(model_tables[line['learner']], BODY):.2f}"
            for line in on_body
        )
        back = ", ".join(
            f"{learner_name(line['learner'])} {_mean(line, MODEL):.2f}" for line in on_body
        )
        out.append(
            f"Learning on the body itself beats walking the model's tables there for "
            f"{', '.join(better) or 'none of the learners'} (greedy return / optimum on the "
            f"body, learned on the body against on the model: {scores}); on the model, the "
            f"tables learned on the body score {back}."
        )
    if len(data["rankings"]) > 1:
        out.append(ranking_sentence(data))
    return out


def ranking_sentence(data: dict) -> str:
    """Return the rankings by greedy return, the first in full, the others by their swaps."""
    first, *others = data["rankings"]
    text = f"Ranked by greedy return, {_ranking(first)}."
    for ranking in others:
        change = "; ".join(_swap(swap) for swap in ranking["swaps"]) or "the same order"
        words = _ranking(ranking)
        text += f" {words[0].upper()}{words[1:]} ({change})."
    return text


def section(data: dict) -> str:
    """Return the section's body (below its heading): the tripods, the learners, the agreement, and
    where the two disagree."""
    rollouts = (
        "With the defaults (Kafka: no action failures, the start BCBCBC; the body: no reset "
        "noise, `reset_noise_scale=0`) the body draws no random number, so the physics is "
        "deterministic and one walk per controller is its score."
        if data["deterministic"]
        else f"The body draws random numbers here, so every score is the mean of "
        f"{data['rollouts']} seeded walks."
    )
    parts = [
        f"""\
Every number above is the kinematic model's. Here the same controllers and learners run on the
MuJoCo body (the README's "Physics", docs/design.md §8): a box torso on twelve servoed hinges
above an unmotorised belt, each zone a posture, a decision step 75 physics substeps, each leg's
zone measured from its joint angles afterwards, and the reward the belt's travel in the model's
clicks, so that the model's DP optimum (60 clicks in 10 steps, 6 clicks/step with 3 zones) is the
reference on the body too. {rollouts} Walks are {data["body_steps"]} steps long.

### The tripods on the body

{tripods_table(data)}
![the DP tripod on the model and on the body](physics_gait_kafka.png)

![φ_tripod on the model and on the body](physics_gait_cruse.png)
"""
    ]
    if FILES["gif"] in data["files"]:
        parts.append(f"![the DP tripod walking the belt]({FILES['gif']})\n")
    if data["lines"]:
        on_body = _learned(data, BODY)
        learned = (
            f"The paper's Kafka experiment (cooperative Q-learning, 300 episodes of 10 steps "
            f"from BCBCBC, one table per leg role, the paper's linear p_explore) learned "
            f"directly on the body, beside the other tabular learners, {on_body[0]['seeds']} "
            "seeds each, batched over seeds on the physics env: the runs of the baselines' "
            "first seeds (the same learner seeds and options), on the body. "
            if on_body
            else ""
        )
        parts.append(
            f"""### Learned on the body, and the model's tables on the body

{learned}Rows "learned on the model" are the baselines' tables (the same seeds give the same
tables) walked on the body. Every controller is scored on both: its greedy 10-step return from
BCBCBC, and its speed over {data["body_steps"]} steps (on the model too, so that both see the
same stretch of walking; the baselines' long runs are longer).

{data["markdown"]}
![scores on the model and on the body](physics_scores.png)
"""
        )
        if FILES["curves"] in data["files"]:
            parts.append("![learning curves on the body](physics_curves.png)\n")
    else:
        parts.append(
            "\nThis effort learns nothing on the body and walks no learned table there; the full "
            "run does.\n"
        )
    if data["agreement"]:
        parts.append(
            f"""### How far the body and the model agree

Each pair: a robot reset to a random joint state, settled, then one random joint action on the
body, against the model's compiled step (`hexapod_envs.physics.measure_agreement`).

{agreement_table(data)}"""
        )
    parts.append("### Where they disagree\n\n" + "\n".join(f"- {s}" for s in disagreements(data)))
    return "\n".join(parts) + "\n"


def claims(data: dict) -> list[list[str]]:
    """Return the section's rows of the report's summary table (claim, paper, this reproduction)."""
    walks = data["tripods"]
    rows = [
        [
            f"the DP tripod and φ_tripod on the MuJoCo body ({data['body_steps']} steps)",
            "-",
            " and ".join(f"{w[BODY]['speed']:.2f}" for w in walks)
            + " clicks/step (on the model "
            + " and ".join(f"{w[MODEL]['speed']:.2f}" for w in walks)
            + "), "
            + " and ".join(str(w[BODY]["falls"]) for w in walks)
            + " falls",
        ]
    ]
    on_body = _learned(data, BODY)
    if on_body:
        scores = ", ".join(
            f"{learner_name(line['learner'])} {_mean(line, BODY):.2f}" for line in on_body
        )
        rows.append(
            [
                f"the paper's Kafka experiment learned on the body ({on_body[0]['seeds']} seeds "
                "per tabular learner), greedy return / optimum there",
                "-",
                f"{scores} (the DP tripod's policy: {walks[0][BODY]['return_ratio']:.2f})",
            ]
        )
    on_model = _learned(data, MODEL)
    if on_model:
        kept = ", ".join(
            f"{learner_name(line['learner'])} {_mean(line, BODY):.2f} (model "
            f"{_mean(line, MODEL):.2f})"
            for line in on_model
        )
        rows.append(
            [
                f"the baselines' tables walked on the body ({on_model[0]['seeds']} seeds each), "
                "greedy return / optimum",
                "-",
                kept,
            ]
        )
    if data["agreement"]:
        agreement = data["agreement"]
        names = " / ".join(agreement)
        rows.append(
            [
                f"the model against the body on {next(iter(agreement.values()))['pairs']} random "
                f"steps ({names})",
                "-",
                "agree on falling "
                + " / ".join(percent(a["fall_agreement"]) for a in agreement.values())
                + " (chance "
                + " / ".join(percent(a["chance"]) for a in agreement.values())
                + "), rewards correlate at "
                + " / ".join(correlation(a["reward_correlation"]) for a in agreement.values()),
            ]
        )
    return rows
