"""The derivation report: what a reviewer reads."""

import re
from html.parser import HTMLParser

import pytest
import sympy as sp

import rfsea_gen
from rfsea_gen.cli import main
from rfsea_gen.errors import TopologyError
from rfsea_gen.report import (CSP, Formula, Report, Section, _checked_tex, _checks_section,
                               _dotted, _latex, _MathML, _sympy_tex_commands,
                               _topology_section, build_report, to_html, to_markdown)

from harness import DERIVE, math_blocks
from topologies import (HOSTILE_ASSUMPTION, HOSTILE_DESCRIPTION, HOSTILE_LINE_ERRATUM,
                        HOSTILE_ONE_LINE, HOSTILE_PARAMETER)

pytestmark = pytest.mark.slow

@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["report", str(DERIVE / "rfsea.toml"), "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    """``(report, markdown, html)`` of the hostile topology."""
    path = tmp_path_factory.mktemp("hostile") / "hostile.toml"
    path.write_text(HOSTILE_ONE_LINE)
    report = build_report(rfsea_gen.load(path))
    return report, to_markdown(report), to_html(report)


def test_report_files(report_dir):
    names = {p.name for p in report_dir.iterdir()}
    assert {"report.html", "report.md", "frf.png", "frf.svg", "simulation.png",
            "simulation.svg"} <= names
    for png in report_dir.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for svg in report_dir.glob("*.svg"):
        assert b"<svg" in svg.read_bytes()[:2000]
    assert not [n for n in names if n.startswith(".")]  # no temporary files left


def test_report_reads_top_to_bottom(report_dir):
    md = (report_dir / "report.md").read_text()
    titles = [line for line in md.splitlines() if line.startswith("## ")]
    assert [t.split(". ", 1)[1] for t in titles] == [
        "Topology", "Derivation", "Checks against the reference equations",
        "Frequency responses", "Observer design", "Simulation of the paper's study",
        "Force and impedance control of the XY stage", "Generated files"]
    assert r"\lambda_{screw}" in md and r"\dot{\theta_{m}}" in md
    for erratum in ("| eq11 | erratum", "| a2 | erratum", "| a4 | erratum", "| a8 | erratum"):
        assert erratum in md
    assert "| a1 | agrees" in md
    assert "generated/rfsea/rfsea_observer.h" in md


def test_html_is_self_contained(report_dir):
    page = (report_dir / "report.html").read_text()
    assert page.count("data:image/png;base64,") >= 3
    assert 'src="frf.png"' not in page
    assert "<h2>3. Checks against the reference equations</h2>" in page
    assert 'class="erratum"' in page and 'class="agrees"' in page
    assert f'<meta http-equiv="Content-Security-Policy" content="{CSP}">' in page
    assert "<script" not in page and "http://" not in page and "https://" not in page


def test_html_formulas_are_mathml(report_dir):
    page = (report_dir / "report.html").read_text()
    md = (report_dir / "report.md").read_text()
    assert page.count('<math display="block">') == md.count("$$\n") // 2 > 10
    assert not re.search(r"\\(frac|dot|left|mathrm|lambda)\b|\\\[", page)
    # the multiplier, dotted and twice-dotted symbols, a fraction, a matrix
    assert "<msub><mi>&#955;</mi><mi>screw</mi></msub>" in page
    assert ('<msub><mover><mi>&#952;</mi><mo>&#729;</mo></mover><mi>m</mi>'
            "</msub>") in page
    assert '<msub><mover><mi>x</mi><mo>&#168;</mo></mover><mi>s</mi>' in page
    assert "<mfrac>" in page and "<mtable>" in page
    assert not [m for m in re.findall(r"<math.*?</math>", page) if "_dot" in m]


def test_mathml_is_checked():
    """sympy writes MathML token text unescaped; the report escapes it and lets
    only layout elements and attributes through."""
    printer = _MathML({})
    out = printer.formula(Formula(((sp.Symbol("<script>x&y</script>"), sp.Symbol("a") < 1),)))
    assert "<script" not in out and "&lt;script&gt;x&amp;y&lt;/script&gt;" in out
    assert "<mo>&lt;</mo>" in out
    with pytest.raises(ValueError, match="unexpected MathML"):
        printer._checked(printer._node("mi", href="javascript:alert(1)"))
    with pytest.raises(ValueError, match="unexpected MathML"):
        printer._checked(printer._node("a"))
    with pytest.raises(sp.SympifyError):  # a formula is made of sympy objects, not text
        Section("s").math((sp.Symbol("x"), "1"))


class _Tags(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tags, self.text = [], []

    @classmethod
    def of(cls, page):
        parsed = cls()
        parsed.feed(page)
        return parsed

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_data(self, data):
        self.text.append(data)


def test_html_prints_file_text_as_text(hostile):
    report, _, page = hostile
    parsed = _Tags()
    parsed.feed(page)
    tags = {tag for tag, _ in parsed.tags}
    assert not tags & {"script", "a", "iframe", "link", "base", "form", "object", "embed"}
    for tag, attrs in parsed.tags:
        assert not [a for a in attrs if a.startswith("on") or a in ("href", "xlink:href")]
        if tag == "img":
            assert attrs["src"].startswith("data:image/png;base64,")
    text = "".join(parsed.text)
    for hostile_text in (HOSTILE_DESCRIPTION, HOSTILE_PARAMETER, HOSTILE_ASSUMPTION):
        assert hostile_text in text
    assert HOSTILE_LINE_ERRATUM in text  # a table cell, where no math renderer looks
    assert page.count('<math display="block">') == math_blocks(report)


def test_markdown_prints_file_text_as_text(hostile):
    report, md, _ = hostile
    lines = md.splitlines()
    assert [line for line in lines if line.startswith("#")] == [
        "# rfsea-gen report: onemass"] + [f"## {s.title}" for s in report.sections]
    figures = re.compile(r"!\[[^\]]*\]\(\w+\.png\)|\*[^*]*\* \(\[SVG\]\(\w+\.svg\)\)")
    assert not re.search(r"(?<!\\)[<>`*]", figures.sub("", md))
    links = re.findall(r"(?<!\\)\[[^\]]*(?<!\\)\]\(([^)]*)\)", md)
    assert sorted(set(links)) == ["frf.png", "frf.svg", "simulation.png", "simulation.svg"]
    assert not re.search(r"(?<!\\)\[[^\]]*(?<!\\)\]:", md)  # no link definitions
    columns = None
    for line in lines:  # every row of a table has its header's cells
        if not line.startswith("|"):
            columns = None
            continue
        bars = len(re.findall(r"(?<!\\)\|", line))
        columns = columns or bars
        assert bars == columns, line
    erratum = next(line for line in lines if line.startswith("| hostile |"))
    assert erratum.startswith("| hostile | erratum |") and r"cell # heading \<iframe" in erratum
    assert md.count("$$\n") // 2 == math_blocks(report)


def test_progress_only_on_a_terminal(tmp_path, capsys, monkeypatch):
    """Steps show as a bar on a terminal; piped or captured, stderr stays empty."""
    import sys

    path = str(DERIVE / "rfsea_twomass.toml")
    assert main(["report", path, "--out", str(tmp_path / "quiet")]) == 0
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main(["report", path, "--out", str(tmp_path / "tty")]) == 0
    err = capsys.readouterr().err
    assert "report:" in err and "generated files" in err


def test_bad_topology_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text((DERIVE / "rfsea.toml").read_text().replace("value = 22.0", "value = -1.0"))
    out = tmp_path / "out"
    assert main(["report", str(bad), "--out", str(out)]) == 2
    assert "parameters.M_l.value" in capsys.readouterr().err
    assert not out.exists()


# --------------------------------------------------------------------------- file text as text

#: Markup a file might try in a free text: TeX for a math renderer, HTML, Markdown
#: links and autolinks.
MARKUP = ["\\href{javascript:alert(1)}{x}", "\\url{javascript:alert(1)}",
          "\\htmlClass{x}{y}", "$\\href{javascript:alert(1)}{x}$", "<script>alert(1)</script>",
          "[x](javascript:alert(1))", "<a href='javascript:alert(1)'>x</a>", "javascript:alert(1)",
          "<img src=x onerror=alert(1)>", "www.evil.example", "mail@evil.example",
          "http://127.0.0.1:9/x", "<http://127.0.0.1:9/x>", "[x]: javascript:alert(1)",
          "$x$ and $$y$$", "_em_ ~~del~~ `code` &lt;b&gt;"]

#: Where a file puts free text, as (the text to replace in ONE_MASS-based HOSTILE_ONE_LINE,
#: how to put the payload there as a TOML literal string).
FIELDS = {
    "topology.description": f"description = '{HOSTILE_DESCRIPTION}'",
    "topology.assumptions[0]": f"assumptions = ['{HOSTILE_ASSUMPTION}']",
    "parameters.M_1.description": f"description = '{HOSTILE_PARAMETER}'",
    "coordinates.x_p.description": 'description = "position"',
    "inputs.F_e.description": 'description = "external force"',
    "references.hostile.erratum": f"erratum = \'\'\'{HOSTILE_LINE_ERRATUM}\'\'\'",
    "references.hostile.printed": 'printed = "F_e = M_1*diff(x_p,2) + K_1*x_p"',
    "energy.kinetic": 'kinetic = "1/2*M_1*diff(x_p)^2"',
    "parameters.M_1.unit": 'M_1 = { value = 2.0, unit = "kg"',
}


def _with_payload(field, payload):
    old = FIELDS[field]
    assert HOSTILE_ONE_LINE.count(old) == 1, field
    key, _, _ = old.partition(" = ")
    if field == "parameters.M_1.unit":
        new = f"M_1 = {{ value = 2.0, unit = \'\'\'{payload}\'\'\'"
    elif field == "topology.assumptions[0]":
        new = f"assumptions = [\'\'\'{payload}\'\'\']"
    elif field.startswith(("references.hostile.printed", "energy.")) and "=" not in payload:
        new = f"{key} = \'\'\'{old.split('= ', 1)[1][1:-1]} + {payload}\'\'\'"
    else:
        new = f"{key} = \'\'\'{payload}\'\'\'"
    return HOSTILE_ONE_LINE.replace(old, new)


def _first_sections(path):
    """The report's topology and checks sections only: every free text of the
    file is there, and they need only the derivation."""
    act = rfsea_gen.load(path)
    report = Report("r", [_topology_section(act.derivation), _checks_section(act.checks())],
                    {}, _dotted(act.topology))
    return to_markdown(report), to_html(report)


def _active_html(page):
    parsed = _Tags()
    parsed.feed(page)
    return [(tag, attrs) for tag, attrs in parsed.tags
            if tag in ("script", "a", "iframe", "img", "link", "base", "form", "object", "embed",
                       "del", "code", "em", "strong")
            or [a for a in attrs if a.startswith("on") or a in ("href", "src", "xlink:href")]]


@pytest.mark.parametrize("payload", MARKUP)
@pytest.mark.parametrize("field", FIELDS)
def test_no_file_markup_becomes_a_link_or_a_script(tmp_path, field, payload):
    """In every free-text field and in expressions: the file is refused at that key
    (a backslash, for one, is never free text), or the markup prints as text, in
    the HTML and in the Markdown as GitHub's renderer reads it (cmark-gfm, with
    its autolinks, tables and raw HTML)."""
    path = tmp_path / "h.toml"
    path.write_text(_with_payload(field, payload))
    try:
        md, page = _first_sections(path)
    except TopologyError as err:
        assert err.key.startswith(field.replace("[0]", "")), err
        return
    assert _active_html(page) == []
    for block in re.findall(r"\$\$\n(.*?)\n\$\$", md, re.S):  # formulas are sympy's only
        assert _checked_tex(block) == block
    cmarkgfm = pytest.importorskip("cmarkgfm")
    from cmarkgfm.cmark import Options

    rendered = cmarkgfm.github_flavored_markdown_to_html(md, options=Options.CMARK_OPT_UNSAFE)
    assert _active_html(rendered) == [], rendered
    text = "".join(_Tags.of(rendered).text).replace("\u2060", "")
    if field not in ("coordinates.x_p.description", "inputs.F_e.description"):  # not printed
        assert " ".join(payload.split()) in " ".join(text.split())


def test_an_erratum_is_one_line_of_free_text(tmp_path):
    path = tmp_path / "h.toml"
    path.write_text(HOSTILE_ONE_LINE.replace(HOSTILE_LINE_ERRATUM, "two\nlines"))
    with pytest.raises(TopologyError, match="references.hostile.erratum: text must be one line"):
        rfsea_gen.load(path)


def test_markdown_tables_keep_their_shape_under_github_rendering(hostile):
    cmarkgfm = pytest.importorskip("cmarkgfm")
    report, md, _ = hostile
    page = cmarkgfm.github_flavored_markdown_to_html(md)
    tables = [s for s in report.sections for kind, _ in s.blocks if kind == "table"]
    assert page.count("<table>") == len(tables)
    parsed = _Tags.of(page)
    headings = [t for t, _ in parsed.tags if t in ("h1", "h2", "h3", "h4", "h5", "h6")]
    assert headings == ["h1"] + ["h2"] * len(report.sections)
    links = sorted(a["href"] for t, a in parsed.tags if t == "a")
    assert links == ["frf.svg", "simulation.svg"]


@pytest.mark.parametrize("command", ["href", "url", "htmlClass", "htmlId", "htmlStyle",
                                     "htmlData", "includegraphics", "class", "cssId", "style",
                                     "require", "def", "newcommand", "unicode", "mmlToken"])
def test_formulas_carry_only_the_tex_sympy_prints(command):
    """A formula is sympy's; a command that could link, load, style or define is
    refused before a math renderer sees it, whatever made it."""
    assert command not in _sympy_tex_commands()
    with pytest.raises(ValueError, match="unexpected TeX"):
        _latex(Report("r", [], {}))(Formula(((sp.Symbol(f"\\{command}{{javascript:x}}{{y}}"),
                                               1),)))


@pytest.mark.parametrize("name", sorted({"alpha", "Gamma", "hbar", "aleph", "x_1", "theta_m",
                                         "lambda_screw", "Delta", "varphi"}
                                        | {f"x{m}" for m in ("hat", "dot", "ddot", "bar", "vec",
                                                             "tilde", "prime", "bold", "cal",
                                                             "scr", "frak", "norm", "avg",
                                                             "abs", "mathring", "breve")}))
def test_every_identifier_prints_as_accepted_tex(name):
    x = sp.Symbol(name)
    tex = _latex(Report("r", [], {}))(Formula(((x, sp.sin(x) / sp.sqrt(x) + sp.exp(x)),)))
    assert tex
