"""The output files of one run (``--controller``, ``--dot``, ``--shield``, ``--certificate``) as
one transaction.

* Before any analysis, :func:`command_files` checks every output path: its folder exists and
  may be written, the path is not a directory, a device, a FIFO or a socket, not read-only, not
  the same file as an input (model, ``--props``, ``--hoa``, controller), as another output or
  as the file standard input, output or error is redirected to, and not ``-``.  A symlink is
  followed: the file it points to is written, the link stays.  It also refuses standard
  input (``-``) named for more than one input.
* :meth:`OutputSet.commit` writes the outputs the run produced to temporaries in their target
  folders (with the umask's permissions), then, holding an exclusive lock (``flock``) on every
  target folder and with the termination signals blocked, renames them into place and removes
  the stale file of every output the run did not produce (the controller on a NO answer,
  everything at a limit stop).  Two concurrent runs on the same outputs therefore end with one
  run's complete set, never a mix; a failing or interrupted run leaves the previous files as
  they were and no temporary behind.
* A run killed by SIGKILL (or a power loss) while writing can leave a hidden temporary
  ``.NAME.almostsure-RANDOM.tmp`` next to a target: the next run that commits outputs to that
  target removes it (:func:`_remove_stale`; the temporaries of live runs are locked and
  kept).  Killed between two renames of one commit (a few system calls), it can leave a mix.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import os
import signal
import stat
import tempfile
from collections.abc import Iterable, Iterator, Mapping

from .errors import InputError

OUTPUT_OPTIONS = ("controller", "dot", "shield", "certificate")
INPUT_OPTIONS = {"file": "the model file", "props": "the --props file",
                 "hoa": "the --hoa file", "controller_file": "the controller file"}
STDIN = "-"
TEMPORARY_TAG, TEMPORARY_SUFFIX = ".almostsure-", ".tmp"
_HELD_SIGNALS = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGALRM, signal.SIGUSR1,
                 signal.SIGUSR2}
_KINDS = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"))


def command_files(args: argparse.Namespace) -> OutputSet:
    """The checked outputs of a parsed command line (an :class:`InputError` for a bad one)."""
    inputs = {what: getattr(args, name) for name, what in INPUT_OPTIONS.items()
              if getattr(args, name, None) is not None}
    readers = [what for what, path in inputs.items() if path == STDIN]
    if len(readers) > 1:
        raise InputError(f"standard input ('-') is named for {' and '.join(readers)}, expected "
                         "it for one input at most", STDIN)
    outputs = {f"--{name}": getattr(args, name) for name in OUTPUT_OPTIONS
               if getattr(args, name, None) is not None}
    return OutputSet(outputs, inputs)


class OutputSet:
    """Output option -> the file it writes (symlinks resolved), checked on construction."""

    def __init__(self, outputs: Mapping[str, str], inputs: Mapping[str, str]) -> None:
        self.paths = dict(outputs)
        self.targets: dict[str, str] = {}
        taken = {_identity(path): what for what, path in inputs.items() if path != STDIN}
        taken.update(_standard_streams())
        for option, path in outputs.items():
            target = _checked_target(option, path)
            identity = _identity(target)
            if identity in taken:
                raise InputError(f"'{path}' is {taken[identity]}, expected a different file",
                                 option)
            taken[identity] = f"also the {option} output"
            self.targets[option] = target

    def commit(self, texts: Mapping[str, str]) -> None:
        """Put ``texts`` (option -> file content) in place together and remove the stale file
        of every other output; an :class:`InputError` if a file cannot be written, in which
        case nothing is replaced.  Under the folder locks it first removes the temporaries
        that killed runs left next to these targets (:func:`_remove_stale`)."""
        staged: dict[str, tuple[str, int]] = {}
        try:
            for option, text in texts.items():
                staged[option] = self._staged(option, text)
            with _locked({os.path.dirname(t) for t in self.targets.values()}), _held_signals():
                _remove_stale(self.targets.values())
                for option, target in self.targets.items():
                    entry = staged.get(option)
                    self._put(option, target, entry[0] if entry is not None else None)
                    if entry is not None:
                        del staged[option]
                        os.close(entry[1])
        finally:
            for temporary, fd in staged.values():
                with contextlib.suppress(OSError):
                    os.unlink(temporary)
                os.close(fd)

    def _staged(self, option: str, text: str) -> tuple[str, int]:
        """A temporary file next to the target of ``option`` holding ``text``, and a
        descriptor holding its lock (see :func:`_remove_stale`)."""
        target = self.targets[option]
        folder = os.path.dirname(target)
        try:
            with _locked({folder}, fcntl.LOCK_SH):
                fd, temporary = tempfile.mkstemp(dir=folder, prefix=_temporary_prefix(target),
                                                 suffix=TEMPORARY_SUFFIX)
                fcntl.flock(fd, fcntl.LOCK_EX)
        except OSError as err:
            raise self._error(option, err) from None
        try:
            os.fchmod(fd, 0o666 & ~_umask())
            with os.fdopen(os.dup(fd), "w", encoding="utf-8") as out:
                out.write(text)
                out.flush()
                os.fsync(out.fileno())
        except BaseException as err:
            os.unlink(temporary)
            os.close(fd)
            if isinstance(err, OSError):
                raise self._error(option, err) from None
            raise
        return temporary, fd

    def _put(self, option: str, target: str, temporary: str | None) -> None:
        try:
            if temporary is not None:
                os.replace(temporary, target)
            elif os.path.isfile(target):
                os.unlink(target)
        except OSError as err:
            raise self._error(option, err) from None

    def _error(self, option: str, err: OSError) -> InputError:
        return InputError(f"cannot write '{self.paths[option]}': {err.strerror}", option)


def _checked_target(option: str, path: str) -> str:
    """The file that output ``path`` writes (symlinks followed), after the checks above."""
    if path == STDIN:
        raise InputError("standard output ('-') is not supported, expected a file name", option)
    target = os.path.realpath(path)
    status = _status(target)
    if status is not None:
        if stat.S_ISDIR(status.st_mode):
            raise InputError(f"'{path}' is a folder, expected a file name", option)
        for test, kind in _KINDS:
            if test(status.st_mode):
                raise InputError(f"'{path}' is {kind}, expected a regular file", option)
        if not _writable(target, status, os.W_OK):
            raise InputError(f"'{path}' is read-only, expected a file that may be replaced",
                             option)
    folder = os.path.dirname(target)
    status = _status(folder)
    if status is None or not stat.S_ISDIR(status.st_mode):
        raise InputError(f"folder '{folder}' of '{path}' does not exist, expected an existing "
                         "folder", option)
    if not _writable(folder, status, os.W_OK | os.X_OK):
        raise InputError(f"folder '{folder}' of '{path}' is not writable, expected a folder "
                         "where files may be created", option)
    return target


def _status(path: str) -> os.stat_result | None:
    try:
        return os.stat(path)
    except OSError:
        return None


def _writable(path: str, status: os.stat_result, mode: int) -> bool:
    """May be written, and is not marked read-only (no write bit: refused even for root)."""
    return os.access(path, mode) and status.st_mode & 0o222 != 0


def _identity(path: str) -> tuple[int, int] | str:
    """What makes two paths the same file: device and inode when it exists (hard links
    too), else the resolved path."""
    status = _status(path)
    return (status.st_dev, status.st_ino) if status is not None else os.path.realpath(path)


def _standard_streams() -> dict[tuple[int, int], str]:
    """The files the standard streams are redirected to (``--dot /dev/stdout`` or ``check -
    --dot m.txt < m.txt`` would replace that file)."""
    found = {}
    for fd, what in ((2, "the standard error"), (1, "the standard output"),
                     (0, "the standard input")):
        try:
            status = os.fstat(fd)
        except OSError:
            continue
        found[(status.st_dev, status.st_ino)] = what
    return found


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _temporary_prefix(target: str) -> str:
    """Temporaries of ``target`` are named ``.NAME.almostsure-RANDOM.tmp``."""
    return f".{os.path.basename(target)}{TEMPORARY_TAG}"


def _remove_stale(targets: Iterable[str]) -> None:
    """Remove the temporaries of ``targets`` whose run was killed (SIGKILL, power loss)
    before it could remove them.

    A run holds an exclusive ``flock`` on each of its temporaries from the moment it creates
    it (taken under a shared lock on the folder) until the temporary is renamed or removed;
    the kernel drops the lock when the process dies, however it dies.  This runs under the
    exclusive folder locks, so no run is between creating a temporary and locking it: a
    temporary whose lock can be taken has no live writer.  Only regular files of this user
    with the temporaries' names are looked at, and one is removed only if it is still the
    file that was locked.
    """
    wanted: dict[str, set[str]] = {}
    for target in targets:
        wanted.setdefault(os.path.dirname(target), set()).add(_temporary_prefix(target))
    for folder, prefixes in wanted.items():
        try:
            names = os.listdir(folder)
        except OSError:
            continue
        for name in names:
            if name.endswith(TEMPORARY_SUFFIX) and name.startswith(tuple(prefixes)):
                _remove_if_abandoned(os.path.join(folder, name))


def _remove_if_abandoned(path: str) -> None:
    """Unlink the temporary ``path`` if no live process holds its lock."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return
    try:
        status = os.fstat(fd)
        if not stat.S_ISREG(status.st_mode) or status.st_uid != os.geteuid():
            return
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:                     # its run is alive
            return
        now = os.lstat(path)
        if (now.st_dev, now.st_ino) == (status.st_dev, status.st_ino):
            os.unlink(path)
    except OSError:
        return
    finally:
        os.close(fd)


@contextlib.contextmanager
def _locked(folders: set[str], operation: int = fcntl.LOCK_EX) -> Iterator[None]:
    """A ``flock`` (exclusive by default) on every folder, taken in one order (no
    deadlock)."""
    with contextlib.ExitStack() as stack:
        for folder in sorted(folders):
            fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
            stack.callback(os.close, fd)
            fcntl.flock(fd, operation)
        yield


@contextlib.contextmanager
def _held_signals() -> Iterator[None]:
    """Ctrl-C, SIGTERM and the limits' signals wait until the renames are done."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
