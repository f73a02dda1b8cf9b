"""Atomic output folders.

A run writes its files into a fresh temporary folder next to the chosen output folder ``DIR``;
only when every file is written does :meth:`OutputFolder.commit` move them into ``DIR``, each by
an atomic rename. An interrupted or failed run therefore leaves no partial file in ``DIR``, and
files already in ``DIR`` that this run does not produce are never touched (``DIR`` is never
emptied). Paths are confined to the folder: a name with a separator or ``..`` is refused.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from types import TracebackType
from typing import Any

from nurbsplan.errors import InvalidInputError


class OutputFolder:
    """A staging workspace for one run's outputs (mutable by design; see module docstring).

    Use as a context manager: the staged files reach ``target`` only if the block ends
    without an exception and :meth:`commit` is called (the context manager calls it).
    """

    def __init__(self, target: str | Path) -> None:
        self.target = Path(target)
        if self.target.exists() and not self.target.is_dir():
            raise InvalidInputError(f"{self.target}: exists and is not a folder")
        parent = self.target.absolute().parent
        if not parent.is_dir():
            raise InvalidInputError(f"{self.target}: its parent folder {parent} does not exist")
        self._stage = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.partial-", dir=parent))
        self._names: list[str] = []
        self._done = False

    # -- writing -----------------------------------------------------------------------------
    def path(self, name: str) -> Path:
        """Where to write ``name`` (a plain file name) while staging."""
        if not name or Path(name).name != name or name in (".", ".."):
            raise InvalidInputError(f"output name {name!r}: expected a plain file name")
        if name not in self._names:
            self._names.append(name)
        return self._stage / name

    def write_text(self, name: str, text: str) -> Path:
        """Stage a text file (UTF-8)."""
        path = self.path(name)
        path.write_text(text, encoding="utf-8")
        return path

    def write_bytes(self, name: str, data: bytes) -> Path:
        """Stage a binary file."""
        path = self.path(name)
        path.write_bytes(data)
        return path

    def write_json(self, name: str, data: Any) -> Path:
        """Stage a JSON file (indented, keys in insertion order, NaN refused)."""
        return self.write_text(name, json.dumps(data, indent=2, allow_nan=False) + "\n")

    @property
    def names(self) -> tuple[str, ...]:
        """The staged file names, in the order they were first asked for."""
        return tuple(self._names)

    # -- finishing ---------------------------------------------------------------------------
    def commit(self) -> tuple[Path, ...]:
        """Move every staged file into the target folder; return their final paths."""
        self.target.mkdir(exist_ok=True)
        final = []
        for name in self._names:
            staged = self._stage / name
            if staged.exists():
                os.replace(staged, self.target / name)
                final.append(self.target / name)
        self._done = True
        self.discard()
        return tuple(final)

    def discard(self) -> None:
        """Remove the staging folder and whatever it holds."""
        shutil.rmtree(self._stage, ignore_errors=True)

    def __enter__(self) -> OutputFolder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None and not self._done:
            self.commit()
        else:
            self.discard()
