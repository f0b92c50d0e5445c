"""A griffe extension for the docs site: ocgp's docstrings cross-reference in Sphinx's roles
(:class:`~ocgp.gp.OnlineGP`, :func:`check_pose`, :meth:`predict`), which mkdocstrings' Google
parser would print as they are written. Each role becomes an optional autorefs link: a link
where the site documents the target (the API pages), inline code where it does not (a private
module, scipy), never a warning. Names without a dot are resolved in the docstring's scope
(its class, then its module's imports), as Sphinx does.

Only the rendering of the site changes; the docstrings stay as they are for ``help()`` and IDEs.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

_ROLE = re.compile(r":(?:py:)?(class|func|meth|mod|attr|data|exc|obj):`(~?)([^`<>]+?)(\(\))?`")


def _target(obj: griffe.Object, name: str) -> str:
    """The dotted path ``name`` means in ``obj``'s scope (itself when it cannot be resolved)."""
    name = name.lstrip(".")
    head, _, rest = name.partition(".")
    for scope in (obj, obj.parent):
        if scope is None:
            continue
        try:
            resolved = scope.resolve(head)
        except (griffe.NameResolutionError, AttributeError, KeyError, ValueError):
            continue
        return f"{resolved}.{rest}" if rest else resolved
    return name


def _rewrite(obj: griffe.Object) -> None:
    docstring = obj.docstring
    if docstring is None or ":`" not in docstring.value:
        return

    def link(match: re.Match[str]) -> str:
        _role, short, name, call = match.groups()
        title = name.rsplit(".", 1)[-1] if short else name
        title = f"{title}{call or ''}"
        return (f'<autoref identifier="{_target(obj, name)}" optional>'
                f"<code>{title}</code></autoref>")

    docstring.value = _ROLE.sub(link, docstring.value)


def _walk(obj: griffe.Object, seen: set[int]) -> None:
    if id(obj) in seen:
        return
    seen.add(id(obj))
    _rewrite(obj)
    for member in obj.members.values():
        if isinstance(member, griffe.Alias):  # documented where it is defined
            continue
        _walk(member, seen)


class SphinxRoles(griffe.Extension):
    """Rewrite every docstring of a package once it is loaded (all its names resolvable)."""

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        _walk(pkg, set())
