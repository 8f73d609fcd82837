"""report.html is report.md rendered as a document: headings, lists, bold, tables, links, images."""

import base64

import pytest

pytest.importorskip("markdown_it")

from tanglenet.study.report import _html  # noqa: E402

PNG = base64.b64decode("iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mNk+M9QDwADhgGAWjR9awAAAABJRU5ErkJggg==")


def test_markdown_structures_become_html(tmp_path):
    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "f.png").write_bytes(PNG)
    md = "\n".join([
        "# tanglenet reproduce — report", "",
        "- scale: **quick** — sizes", "- root entropy (seed): `123`", "",
        "## Comparison table", "",
        "| quantity | paper |", "|---|---|", "| eta_c <k> | 2.11 |", "",
        "### f", "", "![f](figures/f.png)", "([PDF](figures/f.pdf))", ""])
    html = _html(md, tmp_path)
    assert html.startswith("<!doctype html>") and html.rstrip().endswith("</html>")
    assert "<h1>tanglenet reproduce — report</h1>" in html and "<h2>Comparison table</h2>" in html
    assert "<ul>" in html and "<li>scale: <strong>quick</strong>" in html
    assert "<code>123</code>" in html and "`" not in html
    assert "<table>" in html and "<td>eta_c &lt;k&gt;</td>" in html  # text escaped, not raw HTML
    assert '<a href="figures/f.pdf">PDF</a>' in html
    assert html.count("data:image/png;base64,") == 1 and 'src="figures/f.png"' not in html


def test_a_missing_png_keeps_its_relative_link(tmp_path):
    html = _html("![g](figures/g.png)\n", tmp_path)
    assert 'src="figures/g.png"' in html
