"""Names that become paths: a scenario's ``name`` is the directory ``results/<name>``."""

from __future__ import annotations

__all__ = ["MAX_NAME_BYTES", "name_problem"]

#: Longest valid name in UTF-8 bytes (a file name may have 255; the temporary siblings of a
#: run directory add a prefix and a suffix of their own).
MAX_NAME_BYTES = 200

_SEPARATORS = ("/", "\\", ":")


def name_problem(name: object) -> str | None:
    r"""Say why ``name`` cannot be one path component, or return None if it can.

    A valid name is a non-empty string of at most :data:`MAX_NAME_BYTES` UTF-8 bytes, not
    ``"."`` or ``".."``, that does not start with ``"."`` (hidden, and the prefix of temporary
    names), does not start or end with white space, and holds no path separator (``/``, ``\``,
    ``:``) and no control character (NUL included). So ``results/<name>`` is always a
    directory directly inside ``results``.

    Parameters
    ----------
    name : object
        The candidate.

    Returns
    -------
    str or None
        What is wrong (to follow ``key=value`` in an error message), or None.
    """
    if not isinstance(name, str):
        return "must be a string"
    if name == "":
        return "must not be empty (it names the results directory)"
    if name in (".", ".."):
        return "must name a directory, not '.' or '..'"
    bad = sorted({c for c in name if c in _SEPARATORS or ord(c) < 32 or ord(c) == 127})
    if bad:
        return (
            f"must be one path component: it holds {', '.join(repr(c) for c in bad)} "
            "(no '/', '\\', ':' or control characters)"
        )
    if name.startswith("."):
        return "must not start with '.' (hidden and temporary names start with '.')"
    if name != name.strip():
        return "must not start or end with white space"
    try:
        size = len(name.encode("utf-8"))
    except UnicodeEncodeError:
        return "must be valid Unicode text (it holds a lone surrogate)"
    if size > MAX_NAME_BYTES:
        return f"is {size} bytes long in UTF-8; at most {MAX_NAME_BYTES} are allowed"
    return None
