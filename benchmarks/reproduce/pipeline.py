"""The reproduction's stages, in order, with a progress bar over them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from benchmarks.reproduce import baselines, figure3, figure5, figure6, kafka_run, report
from benchmarks.reproduce.budgets import Budget

STAGES = (
    "Figure 3: the GA on Cruse",
    "Figure 5: cooperative Q-learning on Kafka",
    "Figure 6: gait windows",
    "baselines",
    "report",
)


def reproduce(out: Path, budget: Budget, seed: int, seeds: int, workers: int) -> dict[str, Any]:
    """Run every stage into ``out``; returns the headline results (results.json).

    Everything random derives from ``seed``: the GA's seed and the random initial condition of
    its gait diagram, the Kafka run (the sweep run of ``cooperative_q`` with that seed), and the
    baselines' seeds ``seed .. seed + seeds - 1``. ``workers`` only sets how many processes the
    baselines use; it changes no result.
    """
    from tqdm.auto import tqdm

    files: list[str] = []
    with tqdm(total=len(STAGES), desc="reproduce", unit="stage") as bar:

        def stage(index: int) -> None:
            bar.set_postfix_str(STAGES[index], refresh=True)

        stage(0)
        fig3 = figure3.evolve(seed, budget.generations)
        files.extend(figure3.write(fig3, out))
        bar.update()
        stage(1)
        run = kafka_run.run_kafka(seed, budget.eval_steps)
        files.extend(figure5.write(run, out))
        bar.update()
        stage(2)
        files.extend(figure6.write(run, out))
        bar.update()
        stage(3)
        runs = baselines.specs(budget, seed, seeds)
        with tqdm(total=len(runs), desc="baselines", unit="run", leave=False) as inner:
            metrics = baselines.execute(runs, workers, inner.update)
        random = baselines.random_tables(seed, seeds, budget.eval_steps)
        rows = baselines.summarise(runs, metrics, random, seed)
        files.extend(baselines.write(rows, runs, metrics, out))
        bar.update()
        stage(4)
        settings = report.config(budget, seed, seeds)
        data = report.write(out, settings, fig3, run, rows, files)
        bar.update()
    return data
