"""A table filled by a decorator: control laws by strategy, target resolvers by target
kind, benchmarks by name. Registering a key twice is an error, never a silent override."""

from __future__ import annotations

from typing import Callable, Hashable, TypeVar

Entry = TypeVar("Entry")


class Registry(dict):
    """``{key: entry}``; ``what`` names the entries in errors ("law", "benchmark")."""

    def __init__(self, what: str):
        super().__init__()
        self.what = what

    def register(self, key: Hashable) -> Callable[[Entry], Entry]:
        """Decorator: add the decorated entry under ``key``; ValueError if taken."""
        def add(entry: Entry) -> Entry:
            if key in self:
                raise ValueError(f"a {self.what} is already registered for {key!r}")
            self[key] = entry
            return entry
        return add
