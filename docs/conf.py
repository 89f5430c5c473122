# Configuration file for the Sphinx documentation builder (`make docs`).
import importlib
import inspect
import re
from pathlib import Path

import sb3_rfpg

project = "sb3-rfpg"
author = "sb3-rfpg contributors"
copyright = "sb3-rfpg contributors"
version = release = sb3_rfpg.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.viewcode",
    "myst_parser",
]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_generated"]

# Links to headings in Markdown, `[text](algorithm.md#value-targets)`, as GitHub renders them
myst_heading_anchors = 3

# The docstrings follow SB3's: reST `:param:` fields, no Google or NumPy sections
autodoc_member_order = "bysource"
autodoc_typehints = "description"

html_theme = "sphinx_rtd_theme"
html_title = f"sb3-rfpg {release}"

# Environments document themselves as Gymnasium's do: the class docstring is Markdown (## Description,
# ## Observation Space, ...). Those docstrings are written to _generated/<name>.md for a MyST include, two heading
# levels down, and autodoc shows the rest of the class (signature and members' reST docstrings) without them.
MARKDOWN_DOCSTRINGS = [
    "sb3_rfpg_envs.continuous_frozen_lake.ContinuousFrozenLakeEnv",
    "sb3_rfpg_envs.goal_lake.GoalFrozenLakeEnv",
]


def _import(path: str) -> type:
    module, name = path.rsplit(".", 1)
    return getattr(importlib.import_module(module), name)


def write_markdown_docstrings(app) -> None:
    out = Path(app.srcdir) / "_generated"
    out.mkdir(exist_ok=True)
    for path in MARKDOWN_DOCSTRINGS:
        text = inspect.cleandoc(_import(path).__doc__ or "")
        text = re.sub(r"^(##+) ", r"\1## ", text, flags=re.MULTILINE) + "\n"
        target = out / f"{path.rsplit('.', 1)[1]}.md"
        if not target.exists() or target.read_text() != text:  # unchanged files keep the pages up to date
            target.write_text(text)


def drop_markdown_docstrings(app, what, name, obj, options, lines) -> None:
    if what == "class" and name in MARKDOWN_DOCSTRINGS:
        lines.clear()


def setup(app) -> None:
    app.connect("builder-inited", write_markdown_docstrings)
    app.connect("autodoc-process-docstring", drop_markdown_docstrings)
