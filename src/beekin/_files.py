"""Atomic output files: every file beekin writes appears whole or not at all.

A writer writes into a temporary file beside the destination (same folder, so the final rename is
atomic on POSIX and Windows) and :func:`os.replace` puts it in place only when the writer returned
without an error. A run that fails -- bad parameters, an exception in the middle of the work,
Ctrl-C -- leaves an existing output exactly as it was. :func:`check_writable` proves a destination
can be written before long work starts, without opening (and so without truncating) the file.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Iterator

from .exceptions import InvalidInputError

__all__ = ["atomic_path", "check_writable", "replace_keeping_mode", "read_text", "safe_load_yaml", "load_json"]


def check_writable(path, *, what: str = "output") -> Path:
    """Raise InvalidInputError unless `path` can be replaced by an atomic write: its folder exists
    (or can be made) and takes a new file, and `path` itself, if present, is a writable file. The
    destination is never opened, so an existing file is left as it is."""
    path = Path(path)
    if path.is_dir():
        raise InvalidInputError(f"{what} {str(path)!r} is a folder; give a file name")
    folder = path.parent
    existing = next((p for p in (folder, *folder.parents) if p.exists()), None)
    if existing is not None and not existing.is_dir():
        raise InvalidInputError(f"{what} {str(path)!r} cannot be written: {str(existing)!r} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=f".{path.name}.", suffix=".beekin-probe"):
            pass
    except OSError as exc:
        raise InvalidInputError(f"{what} {str(path)!r} cannot be written: {exc.strerror or exc}") from None
    if path.exists() and not os.access(path, os.W_OK):
        raise InvalidInputError(f"{what} {str(path)!r} cannot be written: permission denied")
    return path


@contextlib.contextmanager
def atomic_path(path) -> Iterator[Path]:
    """Context manager yielding a temporary path beside `path` (same suffix, so writers that choose a
    format by the suffix still do); on a clean exit the temporary file replaces `path`, on any
    exception it is removed and `path` is untouched. OSError becomes InvalidInputError."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}")
        os.close(fd)
    except OSError as exc:
        raise InvalidInputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    tmp = Path(name)
    try:
        yield tmp
        replace_keeping_mode(tmp, path)
    except OSError as exc:
        _remove(tmp)
        raise InvalidInputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    except BaseException:
        _remove(tmp)
        raise


def replace_keeping_mode(tmp, path) -> None:
    """os.replace(tmp, path), `tmp` first given the permission bits `path` has (an existing file keeps
    its mode), or those the umask gives a new file (0o666 & ~umask): a temporary file is created 0600,
    which a result table must not inherit."""
    path = Path(path)
    try:
        mode = path.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0o022)
        os.umask(umask)
        mode = 0o666 & ~umask
    with contextlib.suppress(OSError):
        os.chmod(tmp, mode)
    os.replace(tmp, path)


def _remove(tmp: Path) -> None:
    with contextlib.suppress(OSError):
        tmp.unlink()


def not_a_file(path) -> str | None:
    """Why `path` cannot be read as an input file ('no such file', 'a folder, not a file', 'a named
    pipe (FIFO), not a file', 'a device, not a file', 'a symbolic link loop', ...), or None for a
    regular file (a link to one included)."""
    import errno
    import stat

    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            return "a symbolic link loop (the links never reach a file)"
        if exc.errno == errno.ENOENT:
            return "a broken symbolic link" if os.path.islink(path) else "no such file"
        if exc.errno in (errno.EACCES, errno.EPERM):
            return "permission denied"
        if exc.errno == errno.ENOTDIR:
            return "no such file (a part of the path is not a folder)"
        return f"cannot be read ({exc.strerror or exc})"
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a folder, not a file"
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO), not a file"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device, not a file"
    if stat.S_ISSOCK(mode):
        return "a socket, not a file"
    return "not a regular file"


def check_input_file(path, error: type[Exception], what: str = "file") -> None:
    """Raise `error` naming `path` and why, unless it is a regular file (see not_a_file); a missing
    one is 'no such <what>'."""
    why = not_a_file(path)
    if why is not None:
        raise error(f"{path}: {f'no such {what}' if why == 'no such file' else why}")


MAX_INPUT_BYTES = 16 * 2**20
"""The largest robot, grid or scene file beekin parses [bytes]; real ones are a few kB."""

MAX_YAML_NODES = 100_000
"""The most YAML nodes a file may stand for once its aliases are expanded (a bound on alias bombs)."""


def read_text(path, error: type[Exception], what: str = "file") -> str:
    """The UTF-8 text of `path`, at most MAX_INPUT_BYTES; unreadable, too large or not UTF-8 ->
    `error(message)` naming the file (and the byte offset of the first bad byte)."""
    path = Path(path)
    check_input_file(path, error, what)  # a folder, a FIFO (which would block), a device: said so
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_INPUT_BYTES + 1)
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None
    if len(data) > MAX_INPUT_BYTES:
        raise error(f"{path}: the {what} is larger than {MAX_INPUT_BYTES // 2**20} MiB; refusing to parse it")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: the {what} is not UTF-8 text (byte {exc.start} is 0x{data[exc.start]:02x})") from None


def safe_load_yaml(text: str, error: type[Exception], where: str):
    """yaml.safe_load with a bound: the document's node graph is composed first (aliases stay shared,
    so this is cheap) and refused when its expanded size exceeds MAX_YAML_NODES or an alias refers
    to its own ancestor; only then is it built into Python objects. A key given twice in one
    mapping is refused, naming it and its line (YAML forbids it; PyYAML would keep the last value)."""
    loader = _unique_key_loader()(text)
    loader.beekin_error, loader.beekin_where = error, where
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        sizes: dict[int, int] = {}
        _expanded_size(node, sizes, set(), error, where)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _expanded_size(node, sizes: dict[int, int], open_nodes: set[int], error, where: str) -> int:
    import yaml

    key = id(node)
    if key in sizes:
        return sizes[key]
    if key in open_nodes:
        raise error(f"{where}: a YAML alias refers to its own ancestor (a recursive document); refusing it")
    open_nodes.add(key)
    total = 1
    if isinstance(node, yaml.SequenceNode):
        children = node.value
    elif isinstance(node, yaml.MappingNode):
        children = [item for pair in node.value for item in pair]
    else:
        children = ()
    for child in children:
        total += _expanded_size(child, sizes, open_nodes, error, where)
        if total > MAX_YAML_NODES:
            raise error(f"{where}: the YAML document expands to more than {MAX_YAML_NODES} nodes "
                        "(nested aliases); refusing it")
    open_nodes.discard(key)
    sizes[key] = total
    return total


class DuplicateKeyError(ValueError):
    """A JSON object or YAML mapping holds one key twice."""


def _unique_key_loader():
    """yaml.SafeLoader refusing a key given twice in one mapping (merge keys ``<<`` may still be
    overridden by the mapping's own keys, as YAML's merge rule says)."""
    global _UNIQUE_KEY_LOADER
    if _UNIQUE_KEY_LOADER is None:
        import yaml

        class UniqueKeyLoader(yaml.SafeLoader):
            beekin_error: type[Exception] = ValueError
            beekin_where: str = "YAML"

            def construct_mapping(self, node, deep=False):
                if isinstance(node, yaml.MappingNode):
                    seen = set()
                    for key_node, _ in node.value:
                        if key_node.tag == "tag:yaml.org,2002:merge":
                            continue
                        key = self.construct_object(key_node, deep=True)
                        try:
                            duplicate = key in seen
                            seen.add(key)
                        except TypeError:  # an unhashable key: PyYAML's own error follows
                            continue
                        if duplicate:
                            raise self.beekin_error(f"{self.beekin_where}, line {key_node.start_mark.line + 1}: key "
                                                    f"{key!r} is given twice in one mapping; keep one")
                return super().construct_mapping(node, deep=deep)

        _UNIQUE_KEY_LOADER = UniqueKeyLoader
    return _UNIQUE_KEY_LOADER


_UNIQUE_KEY_LOADER = None


def _unique_pairs(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise DuplicateKeyError(f"key {key!r} is given twice in one object; keep one")
        out[key] = value
    return out


def load_json(text: str):
    """json.loads refusing a key given twice in one object (DuplicateKeyError, a ValueError; json
    alone would keep the last value without a word)."""
    import json

    return json.loads(text, object_pairs_hook=_unique_pairs)
