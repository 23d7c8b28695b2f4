"""Griffe extension: Sphinx roles in wigwag's docstrings (:class:`X`) read as code (`X`).

wigwag's docstrings name other objects with Sphinx roles, which Markdown would show as
literal ``:class:`` text. They become plain code spans rather than links: many name
objects that no API page renders (a submodule's helper, a stage's private base), and
in a strict build each such link would fail. Loaded by mkdocstrings (mkdocs.yml,
``extensions:``).
"""

from __future__ import annotations

import re
from typing import Any

import griffe

# :class:`wigwag.x.Y`, :meth:`~Y.read` (the ~ shows only the last name, as Sphinx does).
ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|attr|data|obj|exc|const):`(~?)([^`]+)`")


def plain(text: str) -> str:
    """``text`` with every Sphinx role replaced by a code span of the name it shows."""
    return ROLE.sub(lambda m: f"`{m.group(2).rsplit('.', 1)[-1] if m.group(1) else m.group(2)}`", text)


class SphinxRolesAsCode(griffe.Extension):
    """Rewrites each docstring's Sphinx roles as code spans before it is parsed."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        """Called by griffe for every object it loads."""
        if obj.docstring is not None:
            obj.docstring.value = plain(obj.docstring.value)
