"""What every experiment's section holds, checked the same way for each experiment's tests."""

import csv
import json
from types import ModuleType

from benchmarks.reproduce.experiment import Context, Section


def checked_table(experiment: ModuleType, ctx: Context, section: Section) -> list[dict[str, str]]:
    """Check that ``section`` is ``experiment``'s (its id, title and files) and its results are
    JSON without NaN; return the rows of the CSV table it wrote in ``ctx.out``."""
    assert section.id == experiment.ID and section.title == experiment.TITLE
    assert sorted(section.files) == sorted(experiment.FILES.values())
    json.dumps(section.results, allow_nan=False)
    with open(ctx.out / experiment.FILES["table"]) as file:
        return list(csv.DictReader(file))
