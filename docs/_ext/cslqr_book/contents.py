"""The book's table of contents, and the notebooks as the book reads them, applied as sources are
read.

Sphinx reads the landing page (``index``, a link to README.md) and every notebook through the
``source-read`` event; this module changes the text Sphinx parses, never the files.
"""
import json
import re
from pathlib import Path

# A notebook whose source imports a widget class (cslqr_lib/notebook/*_widget.py) is a widget
# notebook; the notebooks' back ends live in cslqr_lib/notebook/ too and do not count.
WIDGET_MARKER = r"cslqr_lib\.notebook\.\w+_widget\b"
DOCS_FIRST = ("errata", "architecture")  # docs/*.md in this order, then the others by name


def notebooks(srcdir):
    """Docnames of the notebooks in reading order: quickstart, then by name (00_..., 01_...)."""
    stems = sorted(p.stem for p in (Path(srcdir) / "notebooks").glob("*.ipynb"))
    return [f"notebooks/{s}" for s in sorted(stems, key=lambda s: (s != "quickstart", s))]


def references(srcdir):
    """Docnames of the reference pages that exist: REPRODUCTION, docs/*.md, the benchmarks'
    README, the API index."""
    src = Path(srcdir)
    docs = sorted((src / "docs").glob("*.md"),
                  key=lambda p: (DOCS_FIRST.index(p.stem) if p.stem in DOCS_FIRST
                                 else len(DOCS_FIRST), p.stem))
    pages = ["REPRODUCTION"] if (src / "REPRODUCTION.md").exists() else []
    pages += [f"docs/{p.stem}" for p in docs]
    pages += ["benchmarks/README"] if (src / "benchmarks" / "README.md").exists() else []
    return pages + ["api/index"]


def toctrees(srcdir):
    """MyST text of the book's hidden toctrees (the sidebar): notebooks, then reference."""
    def block(caption, entries):
        body = "\n".join(entries)
        return f"\n\n```{{toctree}}\n:hidden:\n:maxdepth: 2\n:caption: {caption}\n\n{body}\n```\n"
    return block("Notebooks", notebooks(srcdir)) + block("Reference", references(srcdir))


def link_notebook_map(text, srcdir):
    """Turn the README table's first-column notebook names (`00_overview`, `quickstart.ipynb`)
    into links to the notebook pages; other text is left as it is."""
    for docname in notebooks(srcdir):
        stem = docname.split("/")[1]
        pattern = re.compile(rf"^(\|\s*)`{re.escape(stem)}(?:\.ipynb)?`(\s*\|)", re.MULTILINE)
        text = pattern.sub(lambda m: f"{m[1]}[`{stem}`]({docname}.ipynb){m[2]}", text)
    return text


DISPLAY_MATH = re.compile(r"\$\$(.+?)\$\$", re.DOTALL)
FENCE = re.compile(r"(^```.*?^```[^\n]*$)", re.MULTILINE | re.DOTALL)


def one_line_math(markdown):
    """Each ``$$...$$`` on one line, outside code fences.

    JupyterLab takes math out before it parses Markdown; MyST parses Markdown first, so a line
    of a display formula that starts with ``+`` or ``-`` would open a list and break the
    formula. TeX ignores the line breaks (formulas with a ``%`` comment are left alone)."""
    parts = FENCE.split(markdown)
    for i in range(0, len(parts), 2):  # even items are outside fences
        parts[i] = DISPLAY_MATH.sub(
            lambda m: m[0] if "%" in m[1] else "$$" + " ".join(m[1].splitlines()) + "$$",
            parts[i])
    return "".join(parts)


def prepare_notebook(notebook_json):
    """The notebook as the book reads it: myst-nb's ``hide-input`` tag on check cells (tag
    ``check``, or source hidden in JupyterLab), ``hide-output`` on cells whose outputs Lab
    hides, display math of Markdown cells on one line (:func:`one_line_math`)."""
    nb = json.loads(notebook_json)
    for cell in nb.get("cells", []):
        if cell.get("cell_type") == "markdown":
            source = "".join(cell.get("source", []))
            cell["source"] = one_line_math(source)
        meta = cell.setdefault("metadata", {})
        tags = list(meta.get("tags", []))
        lab = meta.get("jupyter", {})
        if (lab.get("source_hidden") or "check" in tags) and "hide-input" not in tags:
            tags.append("hide-input")
        if lab.get("outputs_hidden") and "hide-output" not in tags:
            tags.append("hide-output")
        if tags:
            meta["tags"] = tags
    return json.dumps(nb)


def prepare_source(app, docname, source):
    """``source-read`` handler: contents on the landing page, folded cells in notebooks."""
    if docname == app.config.root_doc:
        source[0] = link_notebook_map(source[0], app.srcdir) + toctrees(app.srcdir)
    elif docname.startswith("notebooks/") and source[0].lstrip().startswith("{"):
        source[0] = prepare_notebook(source[0])
