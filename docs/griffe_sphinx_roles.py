"""Griffe extension for the docs build: Sphinx cross-reference roles in docstrings.

The package's docstrings use Sphinx roles (``:func:`load```, ``:class:`~pfcs.io.TableSetting```)
that Markdown would show literally. This rewrites them to inline code (``load``,
``TableSetting``), and the reST literal-block marker ``text::`` to ``text:``, when
mkdocstrings collects the docstrings; the source files stay as they are.
"""

from __future__ import annotations

import re
from typing import Any

from griffe import Extension

_LITERAL_MARKER = re.compile(r"(?<=\S)::[ \t]*$", re.MULTILINE)  # "text::" before a literal block
_ROLE = re.compile(r":(?:py:)?(?:func|meth|class|mod|data|attr|exc|obj|const|term):`(~?)([^`]+)`")


def _replace(match: re.Match) -> str:
    tilde, target = match.groups()
    target = target.strip()
    if "<" in target and target.endswith(">"):  # :func:`text <target>`
        target = target.split("<", 1)[0].strip()
    elif tilde:
        target = target.rsplit(".", 1)[-1]
    return f"`{target}`"


class SphinxRoles(Extension):
    def on_instance(self, *, obj: Any, **kwargs: Any) -> None:
        doc = getattr(obj, "docstring", None)
        if doc is not None and ":`" in doc.value:
            doc.value = _ROLE.sub(_replace, doc.value)
        if doc is not None and "::" in doc.value:
            doc.value = _LITERAL_MARKER.sub(":", doc.value)
