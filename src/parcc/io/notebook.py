"""Notebook display: pictures of scenes and tables of specifications.

Jupyter shows an object through its ``_repr_svg_``/``_repr_html_`` methods.
:class:`~parcc.scene.Scene` and :class:`~parcc.logic.ast.Spec` sit in layers
below ``parcc.io`` and cannot import its drawing code, so they look up a hook
that this module sets; ``import parcc`` imports this module, so the hooks are
always in place.  :class:`SceneList` shows several scenes as one grid.
"""

from __future__ import annotations

from html import escape

from ..logic.ast import Spec
from ..logic.nl import describe
from ..scene import Scene
from .render import scene_svg, scenes_svg

__all__ = ["SceneList", "spec_html"]


def spec_html(spec: Spec) -> str:
    """A specification as an HTML table: each clause beside its English."""
    rows = "".join(
        f"<tr><td><code>{escape(str(c))}</code></td><td>{escape(describe(c))}</td></tr>" for c in spec.clauses
    )
    return f"<table><tr><th>clause</th><th>meaning</th></tr>{rows}</table>"


class SceneList(list[Scene]):
    """A list of scenes that notebooks show as a grid of pictures."""

    def _repr_svg_(self) -> str | None:
        if not self or not all(isinstance(s, Scene) for s in self):
            return None
        return scenes_svg(self)

    def _repr_html_(self) -> str | None:
        svg = self._repr_svg_()
        if svg is None:
            return None
        n = len(self)
        return f'<figure class="parcc-scenes">{svg}<figcaption>{n} scene{"s" if n != 1 else ""}</figcaption></figure>'


Scene.notebook_svg = scene_svg
Spec.notebook_html = spec_html
