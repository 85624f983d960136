from pathlib import Path

from comp.doc import node_reference

DOC = Path(__file__).resolve().parent.parent / "docs" / "comp.md"


def test_the_docs_node_tables_are_the_declarations():
    text = DOC.read_text()
    assert node_reference() in text, "docs/comp.md is stale: paste the output of `python -m comp.doc`"
