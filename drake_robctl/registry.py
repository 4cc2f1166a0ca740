"""One registry type for everything the package looks up by id.

Experiments, claims and studies are each a :class:`Registry`: an ordered mapping from id to
item whose :meth:`~Registry.get` raises an error that lists the valid ids, and whose
``add`` refuses a second item under the same id.  A registry can name a *loader* (a
function that imports the modules defining its items); the loader runs once, on first
look-up, and an error inside it (a catalog module that does not import) is raised, never
hidden.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

__all__ = ["Registry", "UnknownIdError"]

T = TypeVar("T")


class UnknownIdError(KeyError, ValueError):
    """An id that is not registered; the message lists the valid ids."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class Registry(Generic[T]):
    """An ordered, id-keyed collection of ``T`` with loud errors.

    Parameters
    ----------
    kind : str
        What the items are, for messages (``"experiment"``, ``"claim"``, ``"study"``).
    key : callable
        ``key(item) -> str``, the item's id (default: ``item.id``).
    loader : callable, optional
        Called once, before the first look-up, to import the modules that fill the registry.
    unknown_error : type
        Exception raised for an unknown id (a subclass of :class:`UnknownIdError`).
    """

    def __init__(self, kind: str, *, key: Callable[[T], str] = lambda item: item.id,
                 loader: Callable[[], None] | None = None,
                 unknown_error: type[UnknownIdError] = UnknownIdError):
        self.kind = kind
        self._key = key
        self._loader = loader
        self._loaded = loader is None
        self._loading = False
        self._items: dict[str, T] = {}
        self._unknown_error = unknown_error

    def add(self, item: T) -> T:
        """Register ``item``; a second, different item under the same id is a ``ValueError``."""
        ident = self._key(item)
        if ident in self._items and self._items[ident] is not item:
            raise ValueError(f"{self.kind} id {ident!r} is already registered")
        self._items[ident] = item
        return item

    def remove(self, ident: str) -> T | None:
        """Take ``ident`` out of the registry (if present) and return it."""
        return self._items.pop(ident, None)

    def _load(self) -> None:
        if self._loaded or self._loading:
            return
        self._loading = True
        try:
            self._loader()
            self._loaded = True
        finally:
            self._loading = False

    def get(self, ident: str) -> T:
        """The item ``ident``.

        Raises
        ------
        UnknownIdError
            (or the registry's subclass of it) naming the valid ids.
        """
        self._load()
        try:
            return self._items[ident]
        except KeyError:
            raise self._unknown_error(
                f"unknown {self.kind} id {ident!r}; valid ids: {', '.join(self._items)}") from None

    def ids(self) -> list[str]:
        self._load()
        return list(self._items)

    def items(self) -> list[T]:
        """Every item, in registration order."""
        self._load()
        return list(self._items.values())

    def __contains__(self, ident: object) -> bool:
        self._load()
        return ident in self._items

    def __iter__(self) -> Iterator[T]:
        return iter(self.items())

    def __len__(self) -> int:
        self._load()
        return len(self._items)
