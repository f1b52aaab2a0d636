"""Build the chapter notebooks from their percent-format sources.

Each ``notebooks/src/<stem>.py`` is a plain Python file whose cells are
separated by ``# %% [markdown]`` (markdown; each line starts with ``# ``),
``# %% parameters`` (the papermill parameters cell) and ``# %%`` (code).
This script writes ``notebooks/<stem>.ipynb`` without outputs, so sources
stay reviewable as text and the committed notebooks stay clean::

    .venv/bin/python tools/nbsource.py            # all notebooks
    .venv/bin/python tools/nbsource.py 05a_sdm_coupling
    .venv/bin/python tools/nbsource.py --check    # exit 1 if any .ipynb is stale

``tests/test_pipeline.py`` checks that every notebook matches its source.
"""
from __future__ import annotations

import sys
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "notebooks" / "src"
OUT = ROOT / "notebooks"


def _markdown(lines):
    out = []
    for line in lines:
        if line.startswith("# "):
            out.append(line[2:])
        elif line.startswith("#"):
            out.append(line[1:])
        else:
            out.append(line)
    return "\n".join(out).strip("\n")


def notebook_from_source(text):
    """Return a clean :class:`nbformat.NotebookNode` from percent-format text."""
    cells, kind, lines = [], None, []

    def flush():
        if kind is None:
            return
        body = "\n".join(lines).strip("\n")
        if kind == "markdown":
            cells.append(nbformat.v4.new_markdown_cell(_markdown(lines)))
        elif body:
            cell = nbformat.v4.new_code_cell(body)
            if kind == "parameters":
                cell.metadata["tags"] = ["parameters"]
            cells.append(cell)

    for line in text.split("\n"):
        if line.startswith("# %% [markdown]"):
            flush()
            kind, lines = "markdown", []
        elif line.startswith("# %% parameters"):
            flush()
            kind, lines = "parameters", []
        elif line.startswith("# %%"):
            flush()
            kind, lines = "code", []
        else:
            if kind is None:
                kind = "code"
            lines.append(line)
    flush()
    for i, cell in enumerate(cells):
        cell["id"] = f"cell-{i:03d}"
    nb = nbformat.v4.new_notebook(cells=cells)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    return nb


def render(stem):
    """The .ipynb text for ``notebooks/src/<stem>.py``."""
    nb = notebook_from_source((SRC / f"{stem}.py").read_text())
    return nbformat.writes(nb) + "\n"


def main(argv):
    check = "--check" in argv
    stems = [a for a in argv if not a.startswith("--")] or sorted(p.stem for p in SRC.glob("*.py"))
    stale = []
    for stem in stems:
        text = render(stem)
        target = OUT / f"{stem}.ipynb"
        if check:
            if not target.exists() or target.read_text() != text:
                stale.append(stem)
        else:
            target.write_text(text)
            print(f"wrote {target.relative_to(ROOT)}")
    if stale:
        print("stale notebooks (run tools/nbsource.py):", ", ".join(stale))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
