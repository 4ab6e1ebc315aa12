"""Write files: the one place that writes them.

Two kinds of output, two kinds of atomicity:

- **Single files** (``identify --write``, plots, the report's pages):
  ``write_files`` writes each to a temporary file beside its target and
  renames them into place only when all are ready, so a failure leaves every
  target as it was.
- **Output trees** (``generate``: one directory per topology,
  ``<out>/<name>/``): ``write`` builds a complete new tree beside the old one
  (``<out>/.<name>.new-XXXXXXXX/``) and swaps it in with one atomic rename
  (Linux ``renameat2(RENAME_EXCHANGE)``), so a reader, or a run killed at any
  moment, sees the whole old tree or the whole new one, never a mix. Where
  the exchange is unavailable, the old tree is first renamed aside
  (``.<name>.old-XXXXXXXX``) and the next run puts it back if the run was
  killed between the two renames. ``stale`` diffs a tree against what is
  rendered, and reports what the tool did not write as well (a foreign
  file, a temporary left by an interrupted run).

Only a regular file or a missing path is ever replaced: a device, a FIFO, a
directory or a symbolic link (even one to a regular file, whose target lies
outside the directory asked for) is refused. Each run first removes the
temporaries an interrupted run left, recognised by their names only, and
holds an advisory lock on the directory it writes in, so concurrent runs
never remove each other's temporaries.

``figure_bytes`` and ``save_figure`` render matplotlib figures without
creation dates, so they are byte-identical on every run.
"""

from __future__ import annotations

import contextlib
import ctypes
import difflib
import errno
import functools
import io
import os
import re
import secrets
import shutil
import stat
import tempfile
from pathlib import Path

from .errors import OutputError

try:
    import fcntl
except ImportError:  # not on POSIX: no advisory locks
    fcntl = None

__all__ = ["check_output_directory", "write_files", "write_text_atomic", "write", "stale",
           "figure_bytes", "save_figure", "CACHE_DIRECTORIES"]

#: Directories inside an output tree that belong to other tools and are neither
#: reported by ``stale`` nor carried into a new tree (Python's bytecode cache).
CACHE_DIRECTORIES = frozenset({"__pycache__"})

# the random part of the names tempfile and secrets.token_hex(4) make
_RANDOM = r"[a-z0-9_]{8}"


def _file_temporary(name: str) -> re.Pattern:
    """The names of ``write_files``' temporaries for a target called ``name``."""
    return re.compile(rf"\.{re.escape(name)}\.{_RANDOM}\.tmp")


def _tree_temporary(name: str) -> re.Pattern:
    """The names of ``write``'s staged (``new``) and set-aside (``old``) trees."""
    return re.compile(rf"\.{re.escape(name)}\.(?:new|old)-{_RANDOM}")


# --------------------------------------------------------------------------- checks


def _not_writable_reason(path: Path) -> str | None:
    """Why ``path`` may not be replaced by a file, or None (a regular file or missing)."""
    if not os.path.lexists(path):
        return None
    mode = os.lstat(path).st_mode
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "is a directory"
    if stat.S_ISLNK(mode):
        return "is a symbolic link; give the path it points to"
    return "not a regular file"


def check_output_directory(directory: str | Path, names=()) -> None:
    """Refuse, before any work, an output directory that cannot be written.

    ``directory`` may not exist yet; then its nearest existing parent must
    be a writable directory (it is created when the files are written).
    Each of the file ``names`` to be written in it must be a regular file or
    missing (not a directory, a device, a FIFO or a symbolic link); the
    temporaries an interrupted run left for them are removed.

    Raises
    ------
    OutputError
        Naming the directory or file and why it cannot be written.
    """
    directory = Path(directory)
    existing = directory
    while not os.path.lexists(existing) and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise OutputError(directory, "", f"cannot write: {existing} is not a directory")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise OutputError(directory, "", f"cannot write: {existing} is not writable")
    if names and directory.is_dir():
        with _locked(directory):  # what an interrupted run left goes, refused or not
            for name in names:
                _remove_temporaries(directory, _file_temporary(name), tree=False)
    for name in names:
        reason = _not_writable_reason(directory / name)
        if reason:
            raise OutputError(directory / name, "", f"cannot write: {reason}")


# --------------------------------------------------------------------------- locks


@contextlib.contextmanager
def _locked(directory: Path):
    """Hold an advisory lock on ``directory`` (best effort: none where unsupported)."""
    try:
        fd = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        yield
        return
    try:
        if fcntl is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def _remove_temporaries(directory: Path, pattern: re.Pattern, tree: bool) -> None:
    """Remove what an interrupted run left in ``directory``: entries whose whole
    name matches ``pattern``, files (``tree`` False) or directories (True)."""
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return
    for entry in entries:
        if not pattern.fullmatch(entry.name):
            continue
        if tree and entry.is_dir(follow_symlinks=False):
            shutil.rmtree(entry.path, ignore_errors=True)
        elif not tree and entry.is_file(follow_symlinks=False):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(entry.path)


# --------------------------------------------------------------------------- single files


def write_files(files: dict) -> None:
    """Write several files as one step: nothing is replaced until all are ready.

    Each file (``Path`` -> ``str`` or ``bytes``) is first written to a
    temporary file beside its target; only when every one is written are
    they renamed into place. A failure before that removes the temporary
    files and any directory made for them, and leaves every target as it was.
    Temporaries of these targets that an interrupted run left are removed
    first, even when a target is then refused.

    Raises
    ------
    OutputError
        A target that is not a regular file or missing.
    """
    files = {Path(p): data for p, data in files.items()}
    made = []
    try:
        for directory in sorted({p.parent for p in files}):
            made += _make_parents(directory)
        with contextlib.ExitStack() as locks:
            for directory in sorted({p.parent for p in files}):
                locks.enter_context(_locked(directory))
            for path in files:
                _remove_temporaries(path.parent, _file_temporary(path.name), tree=False)
            _replace_files(files)
    except BaseException:
        for directory in reversed(made):
            _remove_if_empty(directory)
        raise


def _replace_files(files: dict) -> None:
    for path in files:
        reason = _not_writable_reason(path)
        if reason == "is a directory":  # as the rename below would say
            raise IsADirectoryError(errno.EISDIR, "is a directory", str(path))
        if reason:
            raise OutputError(path, "", f"cannot write: {reason}")
    staged = []
    try:
        for path, data in files.items():
            staged.append((_stage(path, data), path))
    except BaseException:
        for tmp, _ in staged:
            os.unlink(tmp)
        raise
    for k, (tmp, path) in enumerate(staged):
        try:
            _publish(tmp, path)
        except BaseException:
            for rest, _ in staged[k:]:
                if os.path.exists(rest):
                    os.unlink(rest)
            raise


def write_text_atomic(path: Path, text: str) -> None:
    """Write one file through a temporary file in the same directory, then rename."""
    write_files({Path(path): text})


def _make_parents(directory: Path) -> list[Path]:
    """Create ``directory`` and missing parents; returns those created, outermost first."""
    missing = []
    while not directory.exists():
        missing.append(directory)
        directory = directory.parent
    made = []
    for d in reversed(missing):
        try:
            d.mkdir()
        except FileExistsError:  # a concurrent run made it: not ours to remove
            continue
        made.append(d)
    return made


def _remove_if_empty(directory: Path) -> None:
    try:
        directory.rmdir()
    except OSError:
        pass


def _stage(path: Path, data) -> str:
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as err:  # name the file the user asked for, not the temporary one
        raise OSError(err.errno, err.strerror, str(path)) from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(_bytes(data))
    except BaseException:
        os.unlink(tmp)
        raise
    return tmp


def _bytes(data) -> bytes:
    return data.encode("utf-8") if isinstance(data, str) else data


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def _publish(tmp: str, path: Path) -> None:
    """Give a finished temporary file ordinary permissions and rename it into place."""
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600
    os.replace(tmp, path)


# --------------------------------------------------------------------------- figures


def figure_bytes(fig, suffix: str) -> bytes:
    """A matplotlib figure as PNG or SVG bytes, without creation dates."""
    formats = {".png": "png", ".svg": "svg"}
    suffix = suffix.lower()
    if suffix not in formats:
        raise ValueError(f"plots are PNG or SVG, not {suffix or 'no suffix'}")
    buffer = io.BytesIO()
    fig.savefig(buffer, format=formats[suffix], dpi=120, metadata=_figure_metadata(suffix))
    return buffer.getvalue()


def save_figure(fig, path: str | Path) -> None:
    """Save a matplotlib figure atomically (the format follows the suffix)."""
    path = Path(path)
    write_files({path: figure_bytes(fig, path.suffix)})


def _figure_metadata(suffix):
    # no creation dates, so a figure is byte-identical on every run
    if suffix == ".png":
        return {"Software": None}
    if suffix == ".svg":
        return {"Date": None}
    return {}


# --------------------------------------------------------------------------- output trees


def _trees(rendered: dict[str, str]) -> dict[str, dict[str, str]]:
    """``{"<name>/<file>": text}`` -> ``{name: {"<file>": text}}``."""
    trees: dict[str, dict[str, str]] = {}
    for relative, text in rendered.items():
        parts = Path(relative).parts
        if len(parts) < 2 or ".." in parts or Path(relative).is_absolute():
            raise ValueError(f"rendered path {relative!r} is not <directory>/<file>")
        trees.setdefault(parts[0], {})[str(Path(*parts[1:]))] = text
    return trees


def write(rendered: dict[str, str], root: Path) -> list[Path]:
    """Write every rendered output tree under ``root``, each in one atomic step.

    ``rendered`` maps ``<name>/<file>`` to text; each ``root/<name>/`` is
    replaced whole by a tree of exactly those files, built beside it and
    swapped in by one rename (see the module's description). A tree that
    already holds exactly those files, and nothing else, is left alone.
    Every tree is built before any is swapped in, so a failure while
    building leaves ``root`` as it was.

    Returns
    -------
    list of Path
        The files whose content changed (or that are new).

    Raises
    ------
    OutputError
        ``root`` or a ``root/<name>`` that is not a directory.
    """
    root = Path(root)
    trees = _trees(rendered)
    check_output_directory(root)
    made = _make_parents(root)
    try:
        with _locked(root):
            return _write_trees(trees, root)
    except BaseException:
        for directory in reversed(made):
            _remove_if_empty(directory)
        raise


def _write_trees(trees: dict, root: Path) -> list[Path]:
    for name in trees:
        _recover(root, name)
        _remove_temporaries(root, _tree_temporary(name), tree=True)
    for name in trees:
        target = root / name
        if os.path.lexists(target) and not stat.S_ISDIR(os.lstat(target).st_mode):
            raise OutputError(target, "", "cannot write: not a directory (the output of "
                                          "each topology is a directory)")
    changed = {name: tree for name, tree in trees.items() if _tree_problems(root, name, tree)}
    written = [root / name / f for name, tree in changed.items() for f, text in tree.items()
               if _on_disk(root / name / f) != text.encode("utf-8")]
    staged = {}
    try:
        for name, tree in changed.items():
            staged[name] = _stage_tree(root, name, tree)
    except BaseException:
        for staging in staged.values():
            shutil.rmtree(staging, ignore_errors=True)
        raise
    for name, staging in staged.items():
        leftover = _swap(staging, root / name)
        if leftover is not None:
            shutil.rmtree(leftover, ignore_errors=True)
    _fsync_directory(root)
    return written


def _stage_tree(root: Path, name: str, tree: dict) -> Path:
    """A complete new tree ``root/.<name>.new-XXXXXXXX/``, on disk (fsynced)."""
    staging = Path(tempfile.mkdtemp(dir=root, prefix=f".{name}.new-"))
    try:
        for relative, text in sorted(tree.items()):
            path = staging / relative
            path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0),
                         0o666)
            with os.fdopen(fd, "wb") as f:
                f.write(_bytes(text))
                f.flush()
                os.fsync(f.fileno())
        os.chmod(staging, 0o777 & ~_umask())  # mkdtemp makes 0700
        _fsync_directory(staging)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return staging


def _swap(staging: Path, target: Path) -> Path | None:
    """Put the tree ``staging`` at ``target``; returns where the old tree now is
    (to be removed), or None when there was none."""
    if not os.path.lexists(target):
        os.rename(staging, target)
        return None
    if _exchange(staging, target):
        return staging  # it now holds the old tree
    # no atomic exchange: the old tree goes aside first; _recover undoes a half swap
    aside = target.parent / f".{target.name}.old-{secrets.token_hex(4)}"
    os.rename(target, aside)
    os.rename(staging, target)
    return aside


def _recover(root: Path, name: str) -> None:
    """Undo a swap killed between its two renames: the old tree set aside, no tree
    in its place. Put the old tree back (the newest, should there be several)."""
    target = root / name
    if os.path.lexists(target):
        return
    pattern = re.compile(rf"\.{re.escape(name)}\.old-{_RANDOM}")
    try:
        aside = [e for e in os.scandir(root) if pattern.fullmatch(e.name)
                 and e.is_dir(follow_symlinks=False)]
    except OSError:
        return
    if aside:
        newest = max(aside, key=lambda e: e.stat(follow_symlinks=False).st_mtime_ns)
        os.rename(newest.path, target)


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


@functools.cache
def _renameat2():
    """glibc's ``renameat2`` (2.28 and later), or None."""
    try:
        function = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None
    function.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                         ctypes.c_uint]
    function.restype = ctypes.c_int
    return function


def _exchange(a: Path, b: Path) -> bool:
    """Exchange two directories atomically; False where the system or the file
    system cannot (the caller then falls back to two renames)."""
    function = _renameat2()
    if function is None:
        return False
    if function(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(code, os.strerror(code), str(b))


def _fsync_directory(directory: Path) -> None:
    """Make renames in ``directory`` durable (best effort)."""
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


# --------------------------------------------------------------------------- staleness


def stale(rendered: dict[str, str], root: Path) -> list[str]:
    """Unified diffs of every output tree under ``root`` against ``rendered``.

    A file that is missing, differs, is not UTF-8 or not a regular file
    counts as differing; so does anything in a tree the tool did not write
    (a foreign file or directory, a temporary left in it) and a temporary
    tree an interrupted run left beside it. Python's ``__pycache__`` is
    ignored. Empty: every tree is up to date.
    """
    root = Path(root)
    diffs = []
    for name, tree in _trees(rendered).items():
        diffs += _tree_problems(root, name, tree)
    return diffs


def _tree_problems(root: Path, name: str, tree: dict) -> list[str]:
    target = root / name
    if os.path.lexists(target) and not stat.S_ISDIR(os.lstat(target).st_mode):
        return [_note(name, "is not a directory")]
    diffs = [_file_diff(f"{name}/{relative}", target / relative, text)
             for relative, text in sorted(tree.items())]
    diffs = [d for d in diffs if d]
    diffs += [_note(f"{name}/{extra}", "not written by rfsea-gen: generate removes it")
              for extra in _foreign(target, tree)]
    diffs += [_note(entry, "left by an interrupted run: generate removes it")
              for entry in _temporaries_beside(root, name)]
    return diffs


def _note(relative: str, what: str) -> str:
    return f"--- committed/{relative}\n+++ generated/{relative}\n@@ {what} @@\n"


def _file_diff(relative: str, path: Path, text: str) -> str:
    data = _on_disk(path)
    if data == text.encode("utf-8"):
        return ""
    if os.path.lexists(path) and not stat.S_ISREG(os.lstat(path).st_mode):
        return _note(relative, "is not a regular file")
    old = (data or b"").decode("utf-8", errors="replace")
    return "".join(difflib.unified_diff(
        old.splitlines(keepends=True), text.splitlines(keepends=True),
        fromfile=f"committed/{relative}", tofile=f"generated/{relative}", n=2))


def _foreign(target: Path, tree: dict) -> list[str]:
    """Entries of the directory ``target`` (relative, sorted) that are neither a
    rendered file nor a directory on the way to one; a foreign directory is
    listed once, not its contents."""
    wanted = set(tree)
    parents = {str(p) for f in tree for p in Path(f).parents if str(p) != "."}
    found = []

    def visit(directory: Path, prefix: str):
        try:
            entries = sorted(os.scandir(directory), key=lambda e: e.name)
        except (FileNotFoundError, NotADirectoryError):
            return
        for entry in entries:
            relative = f"{prefix}{entry.name}"
            if entry.name in CACHE_DIRECTORIES and entry.is_dir(follow_symlinks=False):
                continue
            if relative in parents and entry.is_dir(follow_symlinks=False):
                visit(Path(entry.path), f"{relative}/")
            elif relative not in wanted:
                found.append(relative)
    visit(target, "")
    return found


def _temporaries_beside(root: Path, name: str) -> list[str]:
    pattern = _tree_temporary(name)
    try:
        return sorted(e.name for e in os.scandir(root) if pattern.fullmatch(e.name))
    except OSError:
        return []


#: More than any rendered file holds: a larger file on disk differs, unread.
_ON_DISK_LIMIT = 16 << 20


def _on_disk(path: Path) -> bytes | None:
    """The bytes of a regular file (not through a link), or None for anything else;
    a file beyond ``_ON_DISK_LIMIT`` is not read, and stands as a one-line stand-in."""
    from .files import NotRegular, TooLarge, read_at_most

    if not os.path.lexists(path) or not stat.S_ISREG(os.lstat(path).st_mode):
        return None
    try:
        return read_at_most(path, _ON_DISK_LIMIT, follow_links=False)
    except NotRegular:   # replaced since lstat()
        return None
    except TooLarge:
        return f"(a file of more than {_ON_DISK_LIMIT} bytes)\n".encode()
