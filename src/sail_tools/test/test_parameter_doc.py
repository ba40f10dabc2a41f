"""docs/parameters.md must say what the code declares (regenerate it if this fails:
``./sail node sail_tools parameter_table > docs/parameters.md``)."""

from pathlib import Path

from sail_tools.parameter_table import table


def test_parameter_doc_is_generated_from_the_declarations():
    doc = Path(__file__).resolve().parents[3] / "docs" / "parameters.md"
    assert doc.read_text(encoding="utf-8") == table()
