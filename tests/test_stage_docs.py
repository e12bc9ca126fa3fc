"""Each stage's documentation lives in its module's docstring: `topgrasp stages show` and
docs/stages.md (`make docs`) give the same paragraph and options."""

from __future__ import annotations

import importlib

import pytest

from tests.helpers import REPO
from topgrasp.registry import STAGES
from topgrasp.stagedocs import markdown


def _words(text: str) -> str:
    return " ".join(text.split())


@pytest.mark.parametrize("name", list(STAGES))
def test_a_stages_doc_is_its_modules_paragraph_after_the_title(name):
    module = importlib.import_module(f"topgrasp.stages.{name}")
    title, *body = module.__doc__.strip().split("\n\n")
    assert title.startswith(f"{name}: ")
    assert STAGES[name].doc == (_words(body[0]) if body else "")


def test_stages_show_prints_the_stages_doc():
    from typer.testing import CliRunner

    from cli.main import app

    for name in ("table", "grasp"):
        out = CliRunner().invoke(app, ["stages", "show", name]).stdout
        assert STAGES[name].doc and STAGES[name].doc in _words(out)


def test_docs_stages_md_is_up_to_date():
    written = (REPO / "docs" / "stages.md").read_text()
    assert written == markdown(), "docs/stages.md is out of date: run `make docs`"


def test_docs_stages_md_has_a_section_and_every_option_of_each_stage():
    text = markdown()
    for name, info in STAGES.items():
        section = text.split(f"\n## {name}\n", 1)[1].split("\n## ", 1)[0]
        assert info.summary in section and info.doc in section
        for option in info.Config.__dataclass_fields__:
            assert f"| `{option}` |" in section, (name, option)
