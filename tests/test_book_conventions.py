"""The book's conventions (docs/book_conventions.md), checked on the committed notebooks and the
reference pages without building anything: result boxes with the companion's and the source's
numbers, notation linked from every notebook, epsilon as ``\\varepsilon``, a caption and real alt
text on every figure cell, exercises with folded answers at the end, no truncated messages,
errata linked to anchors that exist, Markdown tables that survive ``|``, and the errata's
numbering table with the LaTeX source's numbers."""
import json
import re
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = REPO / "notebooks"
DOCS = REPO / "docs"
sys.path.insert(0, str(DOCS / "_ext"))
from cslqr_book.contents import RESULT, RESULT_KINDS, result_boxes  # noqa: E402

# Every notebook of the book is written to the conventions.
BOOK = ["quickstart", "00_overview", "01_sls_parametrisation", "02_robust_constraint_tightening",
        "03_fir_reduction", "04_suboptimality_bounds", "05_estimation_theorem",
        "06_double_integrator_figures", "07_additive_vs_system_response", "08_safe_learning_loop",
        "09_your_own_plant", "10_against_robust_mpc", "11_after_the_paper"]
# A code cell that draws: a plotting call, a widget shown, or a figure panel.
DRAWS = re.compile(r"\bplot_\w+\(|\bplt\.show\(\)|\.show\(\)\s*$|figures\.plot_panel\(", re.M)
TITLE = re.compile(r"^> \*\*(" + "|".join(RESULT_KINDS) + r") [^*]*\(source: [^)]*\)?[^*]*\*\*")


def cells(stem):
    return json.loads((NOTEBOOKS / f"{stem}.ipynb").read_text(encoding="utf-8"))["cells"]


def markdown(stem):
    return ["".join(c["source"]) for c in cells(stem) if c["cell_type"] == "markdown"]


@pytest.mark.parametrize("stem", BOOK)
def test_notation_linked_and_varepsilon(stem):
    md = markdown(stem)
    assert "../docs/notation.md" in md[0], f"{stem}: the first cell does not link the notation page"
    offenders = [m[:60] for m in md if "\\epsilon" in m]
    assert not offenders, f"{stem}: \\epsilon instead of \\varepsilon in {offenders}"
    # a delimiter glued to the next letter is an undefined macro (\\lVertw): MathJax prints it red
    glued = [g for m in md for g in re.findall(r"\\[lr][Vv]ert[A-Za-z]+", m)]
    assert not glued, f"{stem}: undefined macros {glued}; put a space after the delimiter"


@pytest.mark.parametrize("stem", BOOK)
def test_results_are_boxed_with_both_numbers(stem):
    for text in markdown(stem):
        for line in text.splitlines():
            if RESULT.match(line):
                assert TITLE.match(line), f"{stem}: a result title without its source number: {line[:90]}"
        boxed = result_boxes(text)
        assert boxed.count(":::{admonition}") == sum(1 for l in text.splitlines() if RESULT.match(l))
        # a display inside a box is one line: JupyterLab takes math out before Markdown, so a
        # '> ' inside a multi-line display would become part of the formula
        for line in text.splitlines():
            if line.startswith("> ") and line.count("$$") == 1:
                pytest.fail(f"{stem}: a display in a result box spans lines: {line[:80]}")


@pytest.mark.parametrize("stem", BOOK)
def test_every_figure_has_a_caption_and_alt_text(stem):
    for c in cells(stem):
        if c["cell_type"] != "code" or "check" in c.get("metadata", {}).get("tags", []):
            continue
        if not DRAWS.search("".join(c["source"])):
            continue
        meta = c.get("metadata", {}).get("mystnb", {})
        caption = meta.get("figure", {}).get("caption", "")
        alt = meta.get("image", {}).get("alt", "")
        assert re.match(r"\*\*Figure \d+\.\d+", caption), f"{stem} cell {c['id']}: no numbered caption"
        assert "Look at" in caption, f"{stem} cell {c['id']}: the caption does not say what to look at"
        assert len(alt) >= 60 and alt != caption and "<Figure" not in alt, \
            f"{stem} cell {c['id']}: no real alt text"
        for kind, text in (("caption", caption), ("alt text", alt)):   # true at both scales
            assert "fast mode" not in text or "paper scale" in text, \
                f"{stem} cell {c['id']}: the {kind} says what fast mode draws but not paper scale"


@pytest.mark.parametrize("stem", BOOK)
def test_exercises_with_folded_answers_at_the_end(stem):
    last = markdown(stem)[-1]
    assert last.startswith("## Exercises"), f"{stem}: the last Markdown cell is not the exercises"
    n_questions = len(re.findall(r"^\d+\. \*\*", last, re.M))
    assert n_questions >= 2 and last.count("<details><summary>Answer</summary>") == n_questions
    assert last.count("</details>") == n_questions
    # the blank lines without which neither JupyterLab nor MyST renders Markdown inside <details>
    assert all(part.startswith("\n\n") for part in last.split("<summary>Answer</summary>")[1:])
    assert "Predict" in last and "Derive" in last


@pytest.mark.parametrize("stem", BOOK)
def test_no_truncated_messages(stem):
    for c in cells(stem):
        src = "".join(c["source"])
        if c["cell_type"] == "code":
            assert not re.search(r"\)\[:\d+\]", src), f"{stem}: a message cut with [:N]"


def _errata_anchors():
    text = (DOCS / "errata.md").read_text(encoding="utf-8")
    return {f"erratum-{n}" for n in re.findall(r"^### Erratum (\d+)$", text, re.M)}


def test_every_erratum_link_has_its_anchor():
    anchors = _errata_anchors()
    assert {f"erratum-{n}" for n in range(1, 10)} <= anchors
    sources = [p for p in NOTEBOOKS.glob("*.ipynb")] + list(DOCS.glob("*.md")) + \
        [REPO / "README.md", REPO / "REPRODUCTION.md"]
    missing = []
    for path in sources:
        for anchor in re.findall(r"errata\.md#(erratum-\d+)", path.read_text(encoding="utf-8")):
            if anchor not in anchors:
                missing.append(f"{path.name}: {anchor}")
    assert not missing, missing


def _table_problems(text, where):
    problems = []
    rows = []
    for line in text.splitlines() + [""]:
        if line.startswith("|"):
            rows.append(line)
            continue
        if rows:
            cols = [len(re.findall(r"(?<!\\)\|", r)) for r in rows]
            if len(set(cols)) != 1 or any("\\|" in r or "||" in r.replace("|---", "") for r in rows):
                problems.append(f"{where}: table starting {rows[0][:50]!r} has rows with {cols} bars")
            rows = []
    return problems


def test_tables_survive_bars():
    problems = []
    for path in [*DOCS.glob("*.md"), REPO / "REPRODUCTION.md"]:
        problems += _table_problems(path.read_text(encoding="utf-8"), path.name)
    for stem in BOOK:
        for i, text in enumerate(markdown(stem)):
            problems += _table_problems(text, f"{stem} markdown cell {i}")
    assert not problems, "\n".join(problems)


def test_errata_numbering_gives_the_source_numbers():
    text = (DOCS / "errata.md").read_text(encoding="utf-8")
    table = text[text.index("## Numbering"):text.index("## Conventions")]
    assert "| companion | what | LaTeX source | label |" in table
    for companion, source in [("Theorem 3.1", "Theorem 2.2"), ("Theorem 4.1", "Theorem 3.1"),
                              ("(3.6)", "(2.8)"), ("Theorem 5.1, (5.3)", "Theorem 4.1, (4.3)")]:
        row = next(l for l in table.splitlines() if l.startswith(f"| {companion} |"))
        assert f"| {source} |" in row, row


def test_links_to_result_boxes_have_their_box():
    """``[Theorem 3.1](02_robust_constraint_tightening.ipynb#theorem-3-1)``: the notebook named
    boxes that result (the book resolves the anchor on that page, cslqr_book.contents)."""
    from cslqr_book.contents import result_name
    boxes = {}
    for path in NOTEBOOKS.glob("*.ipynb"):
        for text in markdown(path.stem):
            for line in text.splitlines():
                m = RESULT.match(line)
                if m:
                    boxes.setdefault(path.name, set()).add(result_name(m[2], m[3]))
    kinds = "|".join(k.lower() for k in RESULT_KINDS)
    missing = []
    for path in NOTEBOOKS.glob("*.ipynb"):
        text = path.read_text(encoding="utf-8")
        for target, anchor in re.findall(rf"\(([\w.]+\.ipynb)#((?:{kinds})-[\w-]+)\)", text):
            if anchor not in boxes.get(target, set()):
                missing.append(f"{path.name} -> {target}#{anchor}")
    assert not missing, missing


def test_every_notebook_is_under_the_conventions():
    stems = {p.stem for p in NOTEBOOKS.glob("*.ipynb")}
    assert stems == set(BOOK), f"not under the conventions: {sorted(stems - set(BOOK))}"
