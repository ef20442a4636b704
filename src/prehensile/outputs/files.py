"""Output files of the command line: paths checked before any work, and atomic writes.

An output path is accepted when it is

- a new file in an existing folder, or
- an existing regular file, or a symbolic link to one: the link is written through (its
  target gets the new content, the link stays a link), or
- ``-`` (standard output), where the command offers it (``analyse --json -``).

It is refused with an :class:`~prehensile.errors.OutputError` (exit 2), naming the option
and the path, when it is a directory, a device node (character or block: ``/dev/null`` and
``/dev/full`` included, since a write there cannot be atomic and the rename would replace the
node), a FIFO, a socket, a symbolic link loop, in a folder that does not exist or cannot be
written, a file that cannot be written, or one of the command's inputs: the same file after
resolving links, or the same device and inode (a hard link).

:func:`write_text` writes to a temporary file beside the target, flushes it to disk, gives it
the target's permission bits (and owner, where allowed; a new file gets ``0o666`` less the
umask), checks the target again and renames the temporary file onto it. A failed write leaves
the target as it was and no temporary file behind. Hard links to the target keep the old
content (the rename makes a new inode); extended attributes are not copied.
"""

from __future__ import annotations

import dataclasses
import errno
import os
import stat
import tempfile
from collections.abc import Iterable
from pathlib import Path

from ..errors import OutputError

#: The output path that means standard output.
STDOUT = "-"


@dataclasses.dataclass(frozen=True)
class OutputFile:
    """A checked output path.

    Attributes:
        option: The command-line option or argument it came from (``--json``, ``OUT``).
        path: The path as given.
        target: The file the write lands in: ``path`` with every symbolic link resolved.
    """

    option: str
    path: Path
    target: Path

    def refuse_inputs(self, inputs: Iterable[tuple[str, str | os.PathLike[str]]]) -> None:
        """Refuse the output if it is one of the command's inputs.

        Args:
            inputs: (what, path) pairs, ``what`` naming the input in the message (``"the
                grasp file"``); paths that do not exist are skipped.

        Raises:
            OutputError: naming the option, the path and the input it would overwrite.
        """
        try:
            mine = os.stat(self.target)
        except OSError:
            return  # a new file is none of the inputs, which exist
        for what, path in inputs:
            try:
                theirs = os.stat(path)
            except OSError:
                continue
            if (mine.st_dev, mine.st_ino) == (theirs.st_dev, theirs.st_ino):
                raise OutputError(
                    f"{self.option}: {self.path} is {what} {path}; an output must not "
                    "overwrite an input"
                )


def output_file(
    path: str | os.PathLike[str],
    option: str,
    inputs: Iterable[tuple[str, str | os.PathLike[str]]] = (),
) -> OutputFile:
    """Check an output path before any work is done (``-`` is not a path: test it first).

    Args:
        path: The output path as given on the command line.
        option: The option or argument that named it, for the message.
        inputs: (what, path) pairs of the command's inputs known so far (see
            :meth:`OutputFile.refuse_inputs`).

    Returns:
        The checked :class:`OutputFile`.

    Raises:
        OutputError: one line naming the option and the path, for every refused path
            (see the module's docstring).
    """
    given = Path(path)
    try:
        st: os.stat_result | None = os.stat(given)
    except FileNotFoundError:
        st = None  # a new file, or a link to one
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise OutputError(f"{option}: {given} is a symbolic link loop") from None
        raise OutputError(f"{option}: cannot write {given} ({_reason(exc)})") from None
    target = Path(os.path.realpath(given))
    out = OutputFile(option, given, target)
    if st is not None:
        kind = _kind(st.st_mode)
        if kind == "a directory":
            raise OutputError(f"{option}: {given} is a directory, not a file")
        if kind is not None:
            raise OutputError(f"{option}: {given} is {kind}, not a regular file; write to a file")
    folder = target.parent
    if not folder.is_dir():
        raise OutputError(f"{option}: folder {_parent(given)} does not exist")
    try:  # the honest test (root ignores permission bits; some file systems refuse files)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.", suffix=".probe")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"{option}: cannot write {given} ({_reason(exc)})") from None
    if st is not None and not os.access(target, os.W_OK):
        raise OutputError(f"{option}: cannot write {given} (permission denied)")
    out.refuse_inputs(inputs)
    return out


def refuse_same(outputs: Iterable[OutputFile | None]) -> None:
    """Refuse two outputs of one command that are the same file (one would overwrite the other).

    Raises:
        OutputError: naming both options and the path.
    """
    seen: dict[Path, OutputFile] = {}
    for out in outputs:
        if out is None:
            continue
        other = seen.get(out.target)
        if other is not None:
            raise OutputError(
                f"{out.option}: {out.path} is also the {other.option} output; give two files"
            )
        seen[out.target] = out


def write_text(out: OutputFile, text: str) -> None:
    """Write all of ``text`` (UTF-8) to ``out``'s target, or nothing.

    A temporary file beside the target, flushed and synced, with the target's permission
    bits; the target is checked again (a regular file or absent) and then replaced.

    Raises:
        OutputError: naming the option and the path if the write fails (a full disk,
            the target turned into something other than a regular file).
    """
    target = out.target
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:
        raise OutputError(f"{out.option}: cannot write {out.path} ({_reason(exc)})") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        _take_mode(tmp, target)
        os.replace(tmp, target)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise OutputError(f"{out.option}: cannot write {out.path} ({_reason(exc)})") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _take_mode(tmp: str, target: Path) -> None:
    """Give ``tmp`` the permission bits (and owner) of ``target``; refuse a non-regular one."""
    try:
        st = os.lstat(target)
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        return
    kind = _kind(st.st_mode)
    if kind is not None or stat.S_ISLNK(st.st_mode):
        raise OSError(errno.EEXIST, f"{target} is now {kind or 'a symbolic link'}")
    os.chmod(tmp, stat.S_IMODE(st.st_mode))
    mine = os.stat(tmp)
    if (mine.st_uid, mine.st_gid) != (st.st_uid, st.st_gid):
        try:
            os.chown(tmp, st.st_uid, st.st_gid)
        except OSError:
            pass  # not allowed: the file becomes the writer's, as any new file would


def _kind(mode: int) -> str | None:
    """What a non-regular file is, for messages (None for a regular file)."""
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "a special file"


def _parent(p: Path) -> Path:
    return p.parent if str(p.parent) else Path(".")


def _reason(exc: OSError) -> str:
    return str(exc.strerror or exc)
