"""MkDocs hook: Sphinx roles in the docstrings (``:func:`x```) shown as plain code.

The docstrings cite each other with Sphinx roles (``:class:``, ``:func:``, ``:meth:``, ``:attr:``,
``:data:``, ``:mod:``); Markdown renders them as the role's name before a code span. This hook
drops the role name, and a leading ``~`` (Sphinx's "last component only"), from the rendered page,
so no source file needs an edit while the modules move.
"""

from __future__ import annotations

import re
from typing import Any

ROLE = re.compile(r":(?:class|func|meth|attr|data|mod|exc|obj|const):<code>(~?)([^<]*)</code>")


def _show(match: re.Match[str]) -> str:
    tilde, target = match.groups()
    return f"<code>{target.rsplit('.', 1)[-1] if tilde else target}</code>"


def on_page_content(html: str, **kwargs: Any) -> str:
    """Replace every rendered Sphinx role by its code span."""
    return ROLE.sub(_show, html)
