"""The docs' parameter tables are made from the declarations: a page that differs from the code fails."""

import shutil
from dataclasses import replace

from hairpass import doc
from hairpass.param import Param
from hairpass.scene import RenderSettings


def test_every_generated_table_in_docs_is_the_code():
    assert doc.stale() == [], "docs/ are stale: run `.venv/bin/python -m hairpass.doc --write`"


def test_every_declared_parameter_has_a_row(tmp_path):
    text = (doc.DOCS / "render.md").read_text()
    for p in RenderSettings.declared():
        assert f"| `{p.name}` |" in text, p.name


def test_a_changed_declaration_or_a_hand_edit_is_caught(tmp_path, monkeypatch):
    docs = tmp_path / "docs"
    shutil.copytree(doc.DOCS, docs)
    shutil.copy(doc.DOCS.parent / "README.md", tmp_path / "README.md")   # the limits' table is the README's
    assert doc.stale(docs) == []
    page = docs / "render.md"
    text = page.read_text()
    page.write_text(text.replace("| `batch` | int | `16` | [1, 64] |", "| `batch` | int | `8` | [1, 64] |"))
    assert doc.stale(docs) == ["render.md: " + doc.begin("[render]")]
    assert doc.write(docs) == ["render.md: " + doc.begin("[render]")] and doc.stale(docs) == []
    # a declaration the page does not show yet: the default moved in code
    original = RenderSettings.declared()
    moved = tuple(replace(p, default=32) if p.name == "batch" else p for p in original)
    monkeypatch.setattr(RenderSettings, "_param_list", moved)
    assert doc.stale(docs) == ["render.md: " + doc.begin("[render]")]
    assert isinstance(moved[0], Param)
