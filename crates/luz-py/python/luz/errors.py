"""luz's exceptions: one root, ``LuzError``, and a class per kind of failure.

Every class also derives from the built-in exception that luz raised before the hierarchy
existed, so ``except ValueError`` and ``except OSError`` keep catching what they caught::

    LuzError(Exception)
    ├── InvalidArgument(LuzError, ValueError)       a bad value, option, name or array
    │   └── ArgumentTypeError(InvalidArgument, TypeError)   wrong type, dtype or ndim
    ├── FormatError(LuzError, ValueError)           a file's or scene's content is malformed
    ├── NoSurface(LuzError, ValueError)             the volume has no surface at the threshold
    ├── LimitExceeded(LuzError, ValueError)         over a documented limit (docs/python.md)
    │   └── MemoryLimit(LimitExceeded, MemoryError) needs more memory than is available
    └── FileError(LuzError, OSError)                a file cannot be opened, read or written

Every message names the argument (for arguments: ``luz.track: threshold = '0.5' (str):
expected ...``), the value and what is accepted. ``FileError`` carries the file in
``filename`` and the operating system's error number in ``errno`` when there is one.
"""

from __future__ import annotations

from typing import Optional

__all__ = [
    "LuzError",
    "InvalidArgument",
    "ArgumentTypeError",
    "FormatError",
    "NoSurface",
    "LimitExceeded",
    "MemoryLimit",
    "FileError",
]


class LuzError(Exception):
    """The root of every exception luz raises on purpose."""


class InvalidArgument(LuzError, ValueError):
    """An argument, option, scene field or array content breaks a rule: out of range, an
    unknown name, an option the method does not take, arrays that do not match."""


class ArgumentTypeError(InvalidArgument, TypeError):
    """An argument of the wrong type: a str where a number is needed, a float where an
    integer is, None or a bool where neither is accepted, an array of the wrong dtype or
    number of dimensions. Also a ``TypeError``, as Python raises for wrong types."""


class FormatError(LuzError, ValueError):
    """A file's or a scene's content is malformed or contradicts itself: a bad header,
    data shorter or longer than the header says, an unknown voxel type, a scene that does
    not parse."""


class NoSurface(LuzError, ValueError):
    """The volume has no surface: it is constant (give a threshold), holds no finite
    value, or the threshold selects no voxel."""


class LimitExceeded(LuzError, ValueError):
    """A size or count over one of luz's documented limits (a volume side, the chunks of
    a Dask array, a header field); the message gives the limit and why it exists."""


class MemoryLimit(LimitExceeded, MemoryError):
    """The work would need more memory than is available (checked before allocating)."""


class FileError(LuzError, OSError):
    """A file cannot be opened, read or written, or is not a regular file (a FIFO, a
    device, a directory where a file is needed), or is longer than its reader accepts.

    ``filename`` is the file, ``errno`` the operating system's error number (or None);
    ``str(error)`` is luz's message.
    """

    def __init__(
        self, message: str, filename: Optional[str] = None, errno: Optional[int] = None
    ) -> None:
        super().__init__(message)
        self.filename = filename
        self.errno = errno

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""

    def __reduce__(self):  # keeps filename and errno across processes (Dask workers)
        return (type(self), (str(self), self.filename, self.errno))
