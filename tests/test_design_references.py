"""What the sources and documents cite exists (docs/design.md §1.1): every ``§N`` or ``§N.M``
is a heading of docs/design.md, every repository path in backticks in the design and the README
is a file or folder of the repository, and every dotted name there imports."""

import importlib
import re
import subprocess

import pytest
from test_import_graph import ROOT

DESIGN = ROOT / "docs" / "design.md"
DOCUMENTS = ("docs/design.md", "README.md")
PACKAGES = r"(?:hexapod_envs|agents|benchmarks)"
PATH = re.compile(
    rf"(?:{PACKAGES}|tests|docs)(?:/[a-z0-9_]+)*(?:/[a-z0-9_]+\.(?:py|md|json|gif|toml|png)|/)?"
)
"""A repository path: lower-case folders and a file with its suffix (an env id such as
``hexapod_envs/Kafka-v0`` is not one)."""
THIS_FILE = "tests/test_design_references.py"
DOTTED = re.compile(rf"\b{PACKAGES}(?:\.[A-Za-z_]\w*)+")


def sections(design: str) -> set[str]:
    """The section numbers of the design's headings (``## 2. ...``, ``### 2.1 ...``)."""
    return set(re.findall(r"^#{2,4} (\d+(?:\.\d+)*)\.? ", design, re.MULTILINE))


def cited_sections(text: str) -> list[str]:
    return re.findall(r"§ ?(\d+(?:\.\d+)*)", text)


def tracked_texts() -> dict[str, str]:
    """Every tracked source and document of the repository, by path."""
    listed = subprocess.run(
        ["git", "ls-files", "*.py", "*.md", "*.toml"], cwd=ROOT, capture_output=True, text=True
    )
    paths = listed.stdout.split() if listed.returncode == 0 else []
    if not paths:  # not a git checkout (an sdist): what is there
        paths = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*") if p.suffix in (".py", ".md")]
    return {
        path: (ROOT / path).read_text()
        for path in paths
        if (ROOT / path).is_file() and path != THIS_FILE  # its examples cite what is not there
    }


def backticked(document: str) -> list[str]:
    return re.findall(r"`([^`\n]+)`", (ROOT / document).read_text())


def resolves(dotted: str) -> bool:
    """Whether ``dotted`` is a module, or a module's attribute path, that imports."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            target = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for name in parts[cut:]:
                target = getattr(target, name)
        except AttributeError:
            return False
        return True
    return False


def test_the_checks_tell_a_reference_that_resolves_from_one_that_does_not():
    assert sections("## 2. Model\n### 2.1 Body\n## 10. Ten\n") == {"2", "2.1", "10"}
    assert cited_sections("see docs/design.md §2.1 and §10, §99") == ["2.1", "10", "99"]
    assert PATH.fullmatch("hexapod_envs/physics/envs.py")
    assert not PATH.fullmatch("hexapod_envs/Kafka-v0")
    assert resolves("hexapod_envs.zones.Discretization") and resolves("agents.registry")
    assert not resolves("hexapod_envs.zones.NoSuchThing")
    assert not resolves("hexapod_envs.no_such_module")


def test_every_cited_section_is_a_heading_of_the_design():
    headings = sections(DESIGN.read_text())
    unresolved = [
        f"{path}: §{number}"
        for path, text in tracked_texts().items()
        for number in cited_sections(text)
        if number not in headings
    ]
    assert unresolved == []


@pytest.mark.parametrize("document", DOCUMENTS)
def test_every_repository_path_in_backticks_exists(document):
    paths = [
        word
        for span in backticked(document)
        for word in re.split(r"[\s,()]+", span)
        if PATH.fullmatch(word)
    ]
    assert paths, f"{document} names no repository path"
    assert [path for path in paths if not (ROOT / path).exists()] == []


@pytest.mark.parametrize("document", DOCUMENTS)
def test_every_dotted_name_in_backticks_imports(document):
    names = [name for span in backticked(document) for name in DOTTED.findall(span)]
    assert names, f"{document} names no module"
    assert [name for name in names if not resolves(name)] == []


def test_no_source_or_document_cites_the_brief_or_an_issue():
    pattern = re.compile(r"\.\./shared|/work/shared|\bissue #?\d+|(?<![\w&])#\d{1,5}\b")
    cited = [
        f"{path}: {match.group(0)}"
        for path, text in tracked_texts().items()
        for match in pattern.finditer(text)
    ]
    assert cited == []


def test_sources_cite_the_design_by_its_path():
    bare = [
        f"{path}: {text[max(0, m.start() - 20) : m.end() + 4]!r}"
        for path, text in tracked_texts().items()
        if path.endswith(".py")
        for m in re.finditer(r"(?<!docs/design\.md )§", text)
    ]
    assert bare == []
