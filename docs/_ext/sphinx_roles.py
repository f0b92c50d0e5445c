"""A griffe extension for the docs site: ocgp's docstrings cross-reference in Sphinx's roles
(:class:`~ocgp.gp.OnlineGP`, :func:`check_pose`, :meth:`predict`), which mkdocstrings' Google
parser would print as they are written. Each role becomes an optional autorefs link: a link
where the site documents the target (the API pages), inline code where it does not (a private
module, scipy), never a warning. Names without a dot are resolved in the docstring's scope
(its class, then its module's imports), as Sphinx does.

It also joins the lines of a docstring's first paragraph into one: mkdocstrings' summary
tables (the exports at the top of each API page) show a docstring's first *line*, which cut
most summaries mid-sentence, while the paragraph itself renders the same either way (a line
break inside a Markdown paragraph is a space). A first paragraph that is not plain prose (a
list, a table, a section, a code example) is left as it is.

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


_NOT_PROSE = re.compile(r"^\s*([-*+|>]|\d+[.)]\s|[A-Z][A-Za-z ]*:\s*$)|::\s*$")


def _join_first_paragraph(value: str) -> str:
    """``value`` with its first paragraph on one line, when that paragraph is plain prose."""
    first, blank, rest = value.partition("\n\n")
    lines = first.split("\n")
    if len(lines) == 1 or any(_NOT_PROSE.search(line) for line in lines[1:]) \
            or _NOT_PROSE.search(lines[0]):
        return value
    joined = lines[0].strip()
    for line in lines[1:]:  # "Once-" + "differentiable": the hyphen of a word, kept whole
        joined += ("" if re.search(r"[A-Za-z]-$", joined) else " ") + line.strip()
    return joined + blank + rest


def _rewrite(obj: griffe.Object) -> None:
    docstring = obj.docstring
    if docstring is None:
        return
    docstring.value = _join_first_paragraph(docstring.value)
    if ":`" not in docstring.value:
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
