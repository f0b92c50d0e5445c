"""A named registry: the one list a family of choices (scene families, models, planners) is
kept in, so that the CLI's choices, the config's validation, the help text and the sweep's
pairs all read the same names.

A registry maps a name to an entry (any object with a one-line ``help`` attribute), keeps the
order of registration (the CLI lists choices in it) and answers an unknown name with one line
that names what it is and every valid choice::

    SCENE_FAMILIES.register("mine", SceneFamily(my_scene, help="my table"))
    SCENE_FAMILIES.get("mne", "scene")
    # InvalidInputError: scene='mne' is not a scene family; expected one of paper, ..., mine

Registering a name twice is an error unless ``replace=True``: a typo in a plug-in must not
silently hide a built-in. :meth:`Registry.registered` adds an entry for the length of a
``with`` block (what a test needs, and what it undoes).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import Generic, Protocol, TypeVar

from ocgp.errors import InvalidInputError

__all__ = ["Entry", "Registry"]


class Entry(Protocol):
    """What a registry holds: anything with a one-line ``help``."""

    @property
    def help(self) -> str: ...


E = TypeVar("E", bound=Entry)


class Registry(Mapping[str, E], Generic[E]):
    """Names -> entries, in registration order (see the module docstring).

    Args:
        what: what an entry is, for messages (``"scene family"``, ``"model"``).
    """

    def __init__(self, what: str) -> None:
        self.what = what
        self._entries: dict[str, E] = {}

    # Mapping
    def __getitem__(self, name: str) -> E:
        return self._entries[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.what!r}: {', '.join(self._entries)})"

    def names(self) -> tuple[str, ...]:
        """Every registered name, in registration order."""
        return tuple(self._entries)

    def register(self, name: str, entry: E, *, replace: bool = False) -> E:
        """Add ``entry`` under ``name`` (a non-empty word of letters, digits, ``_`` or ``-``)
        and return it; a name already taken is an error unless ``replace``."""
        if not isinstance(name, str) or not name or not name.replace("_", "").replace(
                "-", "").isalnum():
            raise InvalidInputError(f"a {self.what}'s name must be a word of letters, digits, "
                                    f"'_' or '-'; got {name!r}")
        if not isinstance(getattr(entry, "help", None), str):
            raise InvalidInputError(f"{self.what} {name!r} needs a one-line help string")
        if name in self._entries and not replace:
            raise InvalidInputError(f"{self.what} {name!r} is registered already; pass "
                                    "replace=True to replace it")
        self._entries[name] = entry
        return entry

    def unregister(self, name: str) -> None:
        """Remove ``name`` (an error when it is not registered)."""
        self.get(name)
        del self._entries[name]

    @contextmanager
    def registered(self, name: str, entry: E) -> Iterator[E]:
        """``entry`` registered under ``name`` inside the ``with`` block, removed after it."""
        self.register(name, entry)
        try:
            yield entry
        finally:
            self._entries.pop(name, None)

    def get(self, name: object, key: str | None = None) -> E:  # type: ignore[override]
        """The entry of ``name``; else one :class:`InvalidInputError` line naming ``key``
        (default: the registry's ``what``), the value and every valid name."""
        if isinstance(name, str) and name in self._entries:
            return self._entries[name]
        raise InvalidInputError(f"{key or self.what}={name!r} is not a {self.what}; "
                                f"expected one of {', '.join(self._entries)}")

    def modules(self) -> tuple[str, ...]:
        """The modules, outside ocgp, that hold the entries' functions (``draw``, ``build``,
        ...): what another process must import to see the same entries (a sweep's workers
        import them before they run an episode)."""
        found: dict[str, None] = {}
        for entry in self._entries.values():
            values = vars(entry).values() if hasattr(entry, "__dict__") else ()
            for value in values:
                module = getattr(value, "__module__", None) if callable(value) else None
                if module and module != "__main__" and module.split(".")[0] != "ocgp":
                    found[module] = None
        return tuple(found)

    def help_lines(self, indent: str = "  ") -> str:
        """``name: help`` per entry, one a line, the names aligned (for ``--help`` texts)."""
        width = max((len(n) for n in self._entries), default=0)
        return "\n".join(f"{indent}{n.ljust(width)}  {e.help}" for n, e in self._entries.items())
