"""Opening an input file: the checks every reader makes before it parses anything.

Each reader (jobs, limits files, curve files, DXF drawings, trajectory CSVs, URDFs) refuses a
folder, a missing file and a file over its size limit with the same one-line messages, and reads
text as UTF-8 only, so that a user sees one style of error whichever file was wrong
(docs/reliability.md, finding 16).
"""

from __future__ import annotations

from pathlib import Path

from nurbsplan.errors import InvalidInputError


def check_input_file(path: Path, noun: str, max_bytes: int) -> int:
    """Return the size (bytes) of the file at ``path``, or raise :class:`InvalidInputError`.

    ``noun`` names the kind of file in the messages ("job file", "DXF file", ...): "is a
    folder; expected a <noun>", "no such <noun>", "the file has N bytes; expected at most M".
    """
    if path.is_dir():
        raise InvalidInputError(f"{path}: is a folder; expected a {noun}")
    if not path.is_file():
        raise InvalidInputError(f"{path}: no such {noun}")
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise InvalidInputError(f"{path}: cannot read the file ({exc.strerror or exc})") from None
    if size > max_bytes:
        raise InvalidInputError(f"{path}: the file has {size} bytes; expected at most {max_bytes}")
    return size


def read_text_file(path: Path, noun: str, max_bytes: int) -> str:
    """The UTF-8 text of the file at ``path`` after :func:`check_input_file`.

    Raises :class:`InvalidInputError` naming the first byte that is not UTF-8, or the reason
    the file could not be read.
    """
    check_input_file(path, noun, max_bytes)
    try:
        with path.open("rb") as stream:  # at most one byte past the limit, whatever it has now
            raw = stream.read(max_bytes + 1)
    except OSError as exc:
        raise InvalidInputError(f"{path}: cannot read the file ({exc.strerror or exc})") from None
    if len(raw) > max_bytes:  # it grew since it was measured
        raise InvalidInputError(f"{path}: the file has more than {max_bytes} bytes; expected at "
                                f"most {max_bytes}")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InvalidInputError(f"{path}: not UTF-8 text (byte {exc.start})") from None
