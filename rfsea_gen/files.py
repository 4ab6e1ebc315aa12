"""The one bounded reader of input files.

Every file the tool reads (topology files, measured FRFs, profiles, logs,
the generated files ``generate --check`` compares) comes through here, so
none of them can make a read block or grow without bound: only a regular
file is read, it is opened non-blocking (a FIFO put in its place between
the check and the open cannot block the open), its size is checked before
reading, and never more than the limit plus one byte is read (a file that
grows while it is read, or a device that claims size 0, is still bounded).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from .errors import RfseaError

__all__ = ["NotRegular", "TooLarge", "read_at_most", "read_bytes_limited"]

_FLAGS = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)


class NotRegular(OSError):
    """The path names something other than a regular file (a FIFO, device, directory)."""


class TooLarge(OSError):
    """The file holds more bytes than the caller's limit."""


def read_at_most(path: str | Path, limit: int, *, follow_links: bool = True) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them.

    Parameters
    ----------
    path : str or Path
    limit : int
        The largest size the caller accepts; one byte more is read, to tell
        a file of exactly ``limit`` bytes from a longer one.
    follow_links : bool
        False refuses a symbolic link (``O_NOFOLLOW``) instead of reading its target.

    Raises
    ------
    NotRegular
        When ``path`` is not a regular file (checked before and after opening).
    TooLarge
        When it holds more than ``limit`` bytes (by its size, or by what is read).
    OSError
        When it cannot be opened or read.
    """
    path = Path(path)
    info = os.stat(path, follow_symlinks=follow_links)
    if not stat.S_ISREG(info.st_mode):
        raise NotRegular(path)
    if info.st_size > limit:   # refused without reading a byte
        raise TooLarge(path)
    flags = _FLAGS | (0 if follow_links else getattr(os, "O_NOFOLLOW", 0))
    fd = os.open(path, flags)
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):   # replaced since stat()
            raise NotRegular(path)
        data = f.read(limit + 1)
    if len(data) > limit:
        raise TooLarge(path)
    return data


def read_bytes_limited(path: str | Path, limit: int, key: str = "file",
                       error: type[RfseaError] = RfseaError) -> bytes:
    """The bytes of the regular file ``path``, refused when larger than ``limit``.

    Parameters
    ----------
    path : str or Path
    limit : int
        The largest size accepted, in bytes.
    key : str
        The key the error names (``file`` for the whole file).
    error : RfseaError subclass
        The error to raise: :class:`~rfsea_gen.errors.TopologyError` for a
        topology file, :class:`~rfsea_gen.errors.DataError` for a data file.

    Raises
    ------
    RfseaError
        Of class ``error``, naming ``path`` and ``key``: not a regular file,
        larger than ``limit`` bytes, or unreadable.
    """
    try:
        data = read_at_most(path, limit)
    except NotRegular:
        raise error(path, key, "not a regular file") from None
    except TooLarge:
        raise error(path, key, f"larger than {limit} bytes") from None
    except OSError as err:
        raise error(path, key, f"cannot read: {err.strerror or err}") from None
    return data
