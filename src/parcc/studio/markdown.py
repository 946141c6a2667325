"""Safe Markdown for the texts a study operator configures (the consent text).

The text is parsed by markdown-it-py (CommonMark, raw HTML off, so ``<script>``
stays text) and turned into a small JSON tree that the page builds with
``document.createElement`` and ``textContent``, never as markup.  Only a few
elements come through: paragraphs, line breaks, emphasis, code, lists, block
quotes, headings (shifted below the page's own ``h1``), rules and links.
A link keeps only an ``http``, ``https`` or ``mailto`` address; any other
(``javascript:``, ``data:``, a relative path) leaves its text without a link.
An image is its alternative text.

A node is text (a string) or ``[tag, attributes, child, ...]``:

>>> markdown_tree("Read *this*.\\n\\nSee [the sheet](https://example.org/s).")  # doctest: +NORMALIZE_WHITESPACE
[['p', {}, 'Read ', ['em', {}, 'this'], '.'],
 ['p', {}, 'See ', ['a', {'href': 'https://example.org/s'}, 'the sheet'], '.']]
>>> markdown_tree("<b>bold?</b>")
[['p', {}, '<b>bold?</b>']]
"""

from __future__ import annotations

from typing import Any

from markdown_it import MarkdownIt
from markdown_it.tree import SyntaxTreeNode

__all__ = ["markdown_tree", "TAGS"]

#: The elements a tree may hold.
TAGS = frozenset({"p", "br", "em", "strong", "code", "pre", "ul", "ol", "li", "blockquote", "hr", "h2", "h3", "h4",
                  "a"})
_SCHEMES = ("http://", "https://", "mailto:")
_HEADING = {"h1": "h2", "h2": "h3", "h3": "h4", "h4": "h4", "h5": "h4", "h6": "h4"}

_MD = MarkdownIt("commonmark", {"html": False})

Node = str | list[Any]


def _children(node: SyntaxTreeNode) -> list[Node]:
    out: list[Node] = []
    for child in node.children:
        out.extend(_convert(child))
    return out


def _plain(node: SyntaxTreeNode) -> str:
    return node.content if node.type == "text" else "".join(_plain(c) for c in node.children)


def _convert(node: SyntaxTreeNode) -> list[Node]:
    t = node.type
    if t == "text":
        return [node.content]
    if t == "softbreak":
        return ["\n"]
    if t == "hardbreak":
        return [["br", {}]]
    if t == "code_inline":
        return [["code", {}, node.content]]
    if t in ("code_block", "fence"):
        return [["pre", {}, node.content]]
    if t == "hr":
        return [["hr", {}]]
    if t == "image":
        return [_plain(node)]
    if t == "inline":
        return _children(node)
    if t == "paragraph":
        # A tight list's paragraphs are hidden: their text goes straight into the item.
        return _children(node) if node.hidden else [["p", {}, *_children(node)]]
    if t == "link":
        href = str(node.attrs.get("href", ""))
        if not href.lower().startswith(_SCHEMES):
            return _children(node)
        return [["a", {"href": href}, *_children(node)]]
    if t == "heading":
        return [[_HEADING.get(node.tag, "h4"), {}, *_children(node)]]
    tag = {"em": "em", "strong": "strong", "bullet_list": "ul", "ordered_list": "ol", "list_item": "li",
           "blockquote": "blockquote"}.get(t)
    if tag is not None:
        attrs: dict[str, Any] = {}
        if tag == "ol" and node.attrs.get("start") not in (None, 1):
            attrs["start"] = int(node.attrs["start"])
        return [[tag, attrs, *_children(node)]]
    # Anything else (html_inline and html_block cannot occur with html off):
    # keep its text, drop the element.
    return _children(node) if node.children else ([node.content] if node.content else [])


def markdown_tree(text: str) -> list[Node]:
    """The blocks of ``text`` (Markdown) as a tree of allowed elements and text."""
    return _children(SyntaxTreeNode(_MD.parse(text)))
