"""A Griffe extension for the documentation site (mkdocs.yml): the package's docstrings cross-
reference with Sphinx roles (:func:`estimate`, :class:`Status`), which mkdocstrings' Google-style
parser shows verbatim; this turns each into inline code."""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:func|class|meth|attr|data|mod|exc|obj):`~?([^`]+)`")


def plain(text: str) -> str:
    """``:func:`~planecam.estimate``` -> ```planecam.estimate```."""
    return ROLE.sub(r"`\1`", text)


class SphinxRoles(griffe.Extension):
    """Rewrites the Sphinx roles of every docstring Griffe loads."""

    def on_object(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = plain(obj.docstring.value)
