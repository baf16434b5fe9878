"""Reading target tables (CSV or Parquet) and writing result tables.

Columns: x, y, z [m] and optionally one orientation, recognised by its column names in any order:
qw, qx, qy, qz (a unit quaternion; a norm within 1e-3 of 1 is normalised, as everywhere in beekin),
roll, pitch, yaw [rad] (``R = RotZ(yaw) RotY(pitch) RotX(roll)``) or rx, ry, rz [rad] (a rotation
vector, axis times angle). A column that looks like an orientation but is none of these (``yaw``
alone, ``quat``, ``rw``, two orientation forms at once, ...) is an error, never silently ignored.
Every other column (``id``, labels) is passed through to the results. Rows are numbered from 0, the first data row under the header
being row 0. A bad row (a non-numeric or missing cell, a quaternion further than 1e-3 from unit
norm) is reported with its row number and skipped; a row with more fields than the header, a missing
column, two columns of one name (names are compared stripped and in lower case: ``x`` and ``X`` are
one name), a line longer than MAX_LINE_BYTES, an empty file or an unknown format is an error.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

try:
    import pandas as pd
except ImportError:  # the [tables] extra; read_targets and write_table say so
    pd = None

from ._files import atomic_path, check_input_file, check_writable, replace_keeping_mode
from ._validate import MAX_POSITION, QUATERNION_TOL, quaternion_norm_defects
from ._optional import require
from .exceptions import InvalidInputError


def _rotation():
    """scipy's Rotation, imported on first use: scipy.spatial adds ~0.4 s to every start-up
    (beekin solve-batch on position targets never needs it)."""
    from scipy.spatial.transform import Rotation

    return Rotation


POSITION_COLUMNS = ("x", "y", "z")
QUATERNION_COLUMNS = ("qw", "qx", "qy", "qz")
RPY_COLUMNS = ("roll", "pitch", "yaw")
ROTVEC_COLUMNS = ("rx", "ry", "rz")
ORIENTATION_COLUMNS = {"quaternion": QUATERNION_COLUMNS, "rpy": RPY_COLUMNS, "rotvec": ROTVEC_COLUMNS}
# names that look like an orientation: an error unless they make up one complete form above
_ORIENTATION_LIKE = re.compile(r"^(q[wxyz]|r[wxyz]|roll|pitch|yaw|rpy.*|quat.*|orient.*|rot.*|euler.*|"
                               r"r[1-3][1-3]|a[xyz]|angle|theta|w)(_.*)?$")


@dataclass(frozen=True)
class TargetTable:
    """positions (m, 3) [m]; quaternions (m, 4) (w, x, y, z), normalised, or None; rows: (m,) the
    0-based data row number of each target in the file; skipped: messages for the rows left out."""

    positions: np.ndarray
    quaternions: np.ndarray | None
    rows: np.ndarray
    skipped: list[str]
    orientation_form: str | None = None  # "quaternion", "rpy", "rotvec" (the file's columns) or None
    passthrough: dict = None  # {column: (m,) values} of the other input columns, for the results

    def __post_init__(self):
        if self.passthrough is None:
            object.__setattr__(self, "passthrough", {})


def _file_format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return "csv"
    if suffix in (".parquet", ".pq"):
        return "parquet"
    raise InvalidInputError(f"{path}: unknown table format {suffix!r}; use .csv or .parquet")


MAX_LINE_BYTES = 1 << 20
"""The longest row of a CSV target table [bytes] (a target row is ~100 bytes), a quoted cell's line
breaks included: a longer row is an error naming it, found without holding the row in memory."""

MAX_CELL_ECHO = 40
"""At most this many characters of a bad cell are quoted in its warning."""

_QUOTE, _NEWLINE, _COMMA, _SPACE, _RETURN = 34, 10, 44, 32, 13


class _BoundedLines(io.RawIOBase):
    """The bytes of a CSV file, read in blocks, refusing a row longer than MAX_LINE_BYTES as soon as
    that many bytes of it have been read (so a file without newlines, or a quoted cell that never
    ends, is never held whole). A row ends at a newline outside quotes, as the CSV readers see it: a
    quote opens a quoted cell only where a cell starts (after a comma, a line break or spaces, which
    the readers skip), a doubled quote inside one stands for a quote, and any other quote is part of
    its cell. Rows are counted so that the error names the row: `header_rows` rows (blank ones
    included) come before data row 0. With `lenient` (the header's reading) no error is raised: the
    bytes end before the long row, whose 0-based physical line is kept in `long_line`."""

    def __init__(self, path: Path, header_rows: int = 1, lenient: bool = False) -> None:
        super().__init__()
        self.path = path
        self.header_rows = header_rows
        self.lenient = lenient
        self.long_line: int | None = None
        self._handle = open(path, "rb", buffering=0)
        self._run = 0  # bytes of the unfinished row so far
        self._rows = 0  # rows ended so far
        self._lines = 0  # newlines read so far
        self._row_line = 0  # the physical line the unfinished row starts on
        self._quoted = False  # inside a quoted cell at the end of the last block
        self._last = _NEWLINE  # the last byte before this block that is not a space (a cell starts after , or a break)
        self._pending = False  # the last block ended on a quote inside a quoted cell: closing, or the first of ""

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        if self.long_line is not None:
            return 0
        data = self._handle.read(len(buffer))
        if data:
            data = self._check(data)
        buffer[: len(data)] = data
        return len(data)

    def _quoted_spans(self, data: bytes) -> list[tuple[int, int]]:
        """[(start, end)) spans of the block inside quoted cells, carrying the state across blocks
        (bytes.find from quote to quote: a quoted cell costs a few calls, whatever its length)."""
        spans = []
        quoted, pending = self._quoted, False
        n = len(data)
        pos = opened = 0
        if self._pending:  # the block before ended on a quote inside a quoted cell
            if data[0] == _QUOTE:  # the second quote of a doubled one: still quoted
                pos = 1
            else:
                quoted = False  # it closed the cell
        while True:
            at = data.find(b'"', pos)
            if quoted:
                if at < 0 or at + 1 == n:  # the cell goes on into the next block
                    pending = at >= 0
                    spans.append((opened, n))
                    break
                if data[at + 1] == _QUOTE:  # a doubled quote: one quote in the cell
                    pos = at + 2
                    continue
                spans.append((opened, at))
                quoted = False
            elif at < 0:
                break
            else:
                j = at - 1
                while j >= 0 and data[j] == _SPACE:
                    j -= 1
                if (data[j] if j >= 0 else self._last) in (_COMMA, _NEWLINE, _RETURN):  # a cell starts here
                    quoted = True
                    opened = at
            pos = at + 1
        self._quoted, self._pending = quoted, pending
        return spans

    def _check(self, data: bytes) -> bytes:
        arr = np.frombuffer(data, dtype=np.uint8)
        newlines = np.flatnonzero(arr == _NEWLINE)
        if self._quoted or self._pending or b'"' in data:  # newlines inside quoted cells end no row
            spans = np.array(self._quoted_spans(data), dtype=np.int64).reshape(-1, 2)
            span = np.searchsorted(spans[:, 0], newlines, side="right") - 1  # the last span opened before each
            inside = (span >= 0) & (newlines < spans[np.maximum(span, 0), 1]) if len(spans) else span >= 0
            ends = newlines[~inside]
        else:
            ends = newlines
        tail = data.rstrip(b" ")[-1:]
        if tail:
            self._last = tail[0]
        starts = np.concatenate([[0], ends + 1])  # where each row of the block starts in it
        lengths = np.diff(np.concatenate([ends, [len(data)]]), prepend=-1) - 1  # the last: unfinished
        lengths[0] += self._run
        too_long = np.flatnonzero(lengths > MAX_LINE_BYTES)
        if too_long.size == 0:
            self._run = int(lengths[-1])
            if ends.size:
                self._row_line = self._lines + int(np.searchsorted(newlines, ends[-1])) + 1
            self._lines += newlines.size
            self._rows += ends.size
            return data
        k = int(too_long[0])
        line = self._row_line if k == 0 else self._lines + int(np.searchsorted(newlines, starts[k]))
        if self.lenient:
            self.long_line = line
            return data[: int(starts[k]) if k else 0]
        row = self._rows + k - self.header_rows
        what = "the header line" if row < 0 else f"row {row} (line {line + 1} of the file)"
        raise InvalidInputError(f"{self.path}: {what} is longer than {_limit_text()}; "
                                "a target table holds short rows (is it a CSV file?)")

    def close(self) -> None:
        self._handle.close()
        super().close()


def _limit_text() -> str:
    return f"{MAX_LINE_BYTES // 2**20} MiB" if MAX_LINE_BYTES % 2**20 == 0 else f"{MAX_LINE_BYTES} bytes"


def _bounded(path: Path, header_rows: int = 1):
    return io.BufferedReader(_BoundedLines(path, header_rows), 1 << 16)


def _csv_header(path: Path) -> tuple[list[str], int, int]:
    """(the header's names as written, the rows and the lines it takes, counting the blank lines
    before it) of the CSV at `path`, read with the csv module (pandas would rename a repeated name
    'x' to 'x.1'); an empty file -> ([], 0, 0)."""
    raw = _BoundedLines(path, 0, lenient=True)
    with io.BufferedReader(raw, 1 << 16) as handle, io.TextIOWrapper(handle, encoding="utf-8-sig", newline="") as text:
        reader = csv.reader(text, skipinitialspace=True)
        for count, fields in enumerate(reader, 1):
            if raw.long_line is not None and raw.long_line < reader.line_num:
                break  # the header itself is too long (read in part)
            if fields:  # pandas skips blank lines
                return fields, count, reader.line_num
    if raw.long_line is not None:
        raise InvalidInputError(f"{path}: the header line is longer than {_limit_text()}; "
                                "a target table holds short rows (is it a CSV file?)")
    return [], 0, 0


def _too_long_row(path: Path, width: int, header_rows: int = 1) -> tuple[int, int] | None:
    """(0-based data row, field count) of the first row with more than `width` fields, or None
    (a plain scan, run only when pandas has refused the file)."""
    with _bounded(path, header_rows) as raw, io.TextIOWrapper(raw, encoding="utf-8-sig", newline="") as text:
        reader = csv.reader(text, skipinitialspace=True)
        for _ in range(header_rows):
            next(reader, None)
        row = 0
        for fields in reader:
            if not fields:  # pandas skips blank lines
                continue
            if len(fields) > width:
                return row, len(fields)
            row += 1
    return None


def _read_csv(path: Path) -> pd.DataFrame:
    """The whole CSV under its header's names (see _csv_chunks); a row with more fields than the
    header is an error naming its 0-based row, never a silent shift of the columns."""
    frames = list(_csv_chunks(path, None))
    if not frames:  # a header and no rows
        names = _csv_header(path)[0]
        if not names:
            raise pd.errors.EmptyDataError("no header")
        _check_names(path, names)
        return pd.DataFrame({name: pd.Series(dtype=str) for name in names})
    return frames[0]


@contextlib.contextmanager
def _reading(path: Path, kind: str):
    """Reading errors of a table become one InvalidInputError naming the file."""
    try:
        yield
    except pd.errors.EmptyDataError:
        raise InvalidInputError(f"{path}: the file is empty; it needs a header x,y,z and at least one row") from None
    except (ValueError, OSError, csv.Error) as exc:
        if isinstance(exc, InvalidInputError):
            raise
        lines = str(exc).splitlines() or [type(exc).__name__]
        raise InvalidInputError(f"{path}: cannot read as {kind}: {lines[0][:300]}") from None


def _whole_frame(path: Path):
    """The whole table at `path` (.csv or .parquet) as a pandas DataFrame, read under the one set of
    checks (the format, the extras it needs, the file itself; read errors one line)."""
    kind = _file_format(path)
    require("pandas", "reading target tables")
    if kind == "parquet":
        require("pyarrow", "reading Parquet files")
    check_input_file(path, InvalidInputError)
    with _reading(path, kind):
        return _read_csv(path) if kind == "csv" else _read_parquet(path)


def read_targets(path) -> TargetTable:
    """Read a target table from `path` (.csv or .parquet)."""
    path = Path(path)
    frame = _whole_frame(path)
    table = _table_from_frame(path, frame, 0)
    if len(table.rows) == 0:
        raise InvalidInputError(f"{path}: no valid rows; first problem: {table.skipped[0]}")
    return table


def _table_from_frame(path: Path, frame: pd.DataFrame, offset: int) -> TargetTable:
    """The targets of `frame` (cells as read), its first row being data row `offset` of the file;
    the table may be empty (every row skipped)."""
    frame.columns = _check_names(path, frame.columns)
    missing = [c for c in POSITION_COLUMNS if c not in frame.columns]
    if missing:
        raise InvalidInputError(f"{path}: missing column(s) {', '.join(missing)}; found: {_names(frame.columns) or 'none'}")
    form = _orientation_form(path, list(frame.columns))
    quat_present = form == "quaternion"
    if len(frame) == 0 and offset == 0:
        raise InvalidInputError(f"{path}: no data rows")
    columns = list(POSITION_COLUMNS) + (list(ORIENTATION_COLUMNS[form]) if form else [])
    cells = frame[columns]
    values = np.column_stack([_numbers(cells[c]) for c in columns])
    finite = np.isfinite(values)
    finite[:, :3] &= np.abs(np.where(finite[:, :3], values[:, :3], 0.0)) <= MAX_POSITION
    bad_cell = ~finite.all(axis=1)
    first_bad = np.argmax(~finite, axis=1)  # the first bad column of each bad row
    defects = np.zeros(len(frame))
    if quat_present:
        defects = np.where(bad_cell, 0.0, quaternion_norm_defects(np.where(finite, values, 0.0)[:, 3:]))
    bad_quat = defects > QUATERNION_TOL
    skipped: list[str] = []
    for r in np.flatnonzero(bad_cell | bad_quat):  # only the bad rows are visited one by one
        if bad_cell[r]:
            name = columns[first_bad[r]]
            cell = cells[name].iloc[r]
            if not isinstance(cell, str) and not pd.isna(cell):  # read as a number: named as written
                cell = format(cell, "g")
            if isinstance(cell, str) and len(cell) > MAX_CELL_ECHO:  # a long cell is not echoed whole
                cell = f"{cell[:MAX_CELL_ECHO]}... ({len(cell)} characters)"
                why = f"{cell} is not a finite number"
                skipped.append(f"row {offset + r}: column {name}: {why}")
                continue
            if pd.isna(cell):
                why = "the cell is missing"
            elif np.isfinite(values[r, first_bad[r]]):
                why = f"{cell!r} is beyond {MAX_POSITION:g} m"
            else:
                why = f"{cell!r} is not a finite number"
            skipped.append(f"row {offset + r}: column {name}: {why}")
        else:
            norm = np.linalg.norm(values[r, 3:])
            skipped.append(f"row {offset + r}: quaternion norm {norm:.6g} is not 1 (within {QUATERNION_TOL:g})")
    keep = ~(bad_cell | bad_quat)
    quaternions = None
    if quat_present:
        quaternions = values[keep, 3:] / np.linalg.norm(values[keep, 3:], axis=1, keepdims=True)
    elif form is not None:  # roll-pitch-yaw or rotation vector -> (w, x, y, z), through scipy
        angles = values[keep, 3:]
        with np.errstate(over="ignore", invalid="ignore"):
            rot = _rotation().from_euler("xyz", angles) if form == "rpy" else _rotation().from_rotvec(angles)
            quaternions = rot.as_quat()[:, [3, 0, 1, 2]]
        # angles too large for double precision give no rotation (the same rule as for one target): such a
        # row is skipped like any other bad row
        no_rotation = ~np.isfinite(quaternions).all(axis=1)
        if no_rotation.any():
            lost = np.flatnonzero(keep)[no_rotation]
            names = ", ".join(ORIENTATION_COLUMNS[form])
            messages = list(zip(np.flatnonzero(bad_cell | bad_quat).tolist(), skipped))  # one message a bad row
            messages += [(int(r), f"row {offset + r}: columns {names}: {values[r, 3:].tolist()} [rad] give no "
                                  "finite rotation: angles must be small enough for double precision") for r in lost]
            skipped = [message for _, message in sorted(messages, key=lambda item: item[0])]
            keep[lost] = False
            quaternions = quaternions[~no_rotation]
    rows = offset + np.flatnonzero(keep)
    kept = values[keep]
    used = set(columns)
    passthrough = {c: frame[c].to_numpy()[keep] for c in frame.columns if c not in used}
    return TargetTable(kept[:, :3], quaternions, rows, skipped, form, passthrough)


def _check_names(path, names) -> list[str]:
    """The column names stripped and in lower case (the form every column is known by), refused when
    two of them are one name: a repeated column is never silently dropped or read instead of the other."""
    clean = [str(c).strip().lower() for c in names]
    seen: dict[str, str] = {}
    for raw, name in zip(names, clean):
        if name in seen:
            both = "" if str(raw) == seen[name] else (f" (as {seen[name]!r} and {str(raw)!r}: names are compared "
                                                      "without case and surrounding spaces)")
            raise InvalidInputError(f"{path}: column {name!r} is given twice{both}; rename or remove one")
        seen[name] = str(raw)
    return clean


def _names(names) -> str:
    """Column names for a one-line message: each as written, or quoted with its escapes where it holds
    a comma, a quote, a newline or another character that is not printable."""
    return ", ".join(str(n) if str(n).isprintable() and not set(str(n)) & set(",'\"") else repr(str(n)) for n in names)


def _numbers(cells) -> np.ndarray:
    """(m,) float64 of a column of cells: numbers as they are, strings parsed (NaN where a cell is
    no number); a column the parser took for booleans is no number at all."""
    if cells.dtype.kind in "fiu":
        return cells.to_numpy(dtype=np.float64)
    if cells.dtype.kind == "b":
        cells = cells.astype(str)
    return pd.to_numeric(cells, errors="coerce").to_numpy(dtype=np.float64)


def _orientation_form(path, names: list[str]) -> str | None:
    """The orientation form that the column names make up, or None; an error for an incomplete form,
    two forms at once, or any other orientation-looking column."""
    present = {form: [c for c in cols if c in names] for form, cols in ORIENTATION_COLUMNS.items()}
    complete = [form for form, cols in ORIENTATION_COLUMNS.items() if len(present[form]) == len(cols)]
    for form, cols in ORIENTATION_COLUMNS.items():
        if present[form] and form not in complete:
            absent = [c for c in cols if c not in names]
            raise InvalidInputError(f"{path}: orientation columns {', '.join(present[form])} need "
                                    f"{', '.join(cols)}; missing {', '.join(absent)}")
    if len(complete) > 1:
        raise InvalidInputError(f"{path}: two orientations given ({' and '.join(', '.join(ORIENTATION_COLUMNS[f]) for f in complete)}); keep one")
    known = {c for cols in ORIENTATION_COLUMNS.values() for c in cols}
    odd = [c for c in names if c not in known and _ORIENTATION_LIKE.match(c)]
    if odd:
        raise InvalidInputError(
            f"{path}: column(s) {_names(odd)} look like an orientation but are not understood; use qw, qx, qy, qz "
            "(quaternion), roll, pitch, yaw [rad] or rx, ry, rz [rad] (rotation vector), or rename them")
    return complete[0] if complete else None


DEFAULT_CHUNK_ROWS = 100_000


def count_rows(path) -> int | None:
    """The number of data rows of a target table, cheaply (Parquet: its metadata; CSV: the line count
    less the header, blank lines included), for progress bars; None when it cannot be told."""
    path = Path(path)
    try:
        if _file_format(path) == "parquet":
            import pyarrow.parquet as pq

            return pq.ParquetFile(path).metadata.num_rows
        lines, last = 0, b"\n"
        with open(path, "rb") as handle:
            while block := handle.read(1 << 22):
                lines += block.count(b"\n")
                last = block[-1:]
        return max(0, lines + (last != b"\n") - 1)
    except (OSError, ValueError, InvalidInputError):
        return None


def iter_targets(path, chunk_rows: int = DEFAULT_CHUNK_ROWS):
    """Read a target table in chunks of at most `chunk_rows` data rows, so that memory stays bounded
    whatever the file's size. Yields TargetTable objects whose `rows` and skip messages number the
    rows of the whole file (0-based); together they hold what read_targets returns. The same
    errors as read_targets (a chunk whose rows are all bad is not one: it is skipped)."""
    path = Path(path)
    kind = _file_format(path)
    check_input_file(path, InvalidInputError)
    if isinstance(chunk_rows, bool) or not isinstance(chunk_rows, (int, np.integer)) or chunk_rows < 1:
        raise InvalidInputError(f"chunk_rows must be an integer >= 1; got {chunk_rows!r}")
    require("pandas", "reading target tables")
    offset, kept = 0, 0
    first_problem = None
    with _reading(path, kind):
        chunks = _csv_chunks(path, int(chunk_rows)) if kind == "csv" else _parquet_chunks(path, int(chunk_rows))
        for frame in chunks:
            table = _table_from_frame(path, frame, offset)
            offset += len(frame)
            kept += len(table.rows)
            if first_problem is None and table.skipped:
                first_problem = table.skipped[0]
            yield table
    if offset == 0:
        raise InvalidInputError(f"{path}: no data rows")
    if kept == 0:
        raise InvalidInputError(f"{path}: no valid rows; first problem: {first_problem}")


_NUMERIC_COLUMNS = frozenset(POSITION_COLUMNS) | {c for cols in ORIENTATION_COLUMNS.values() for c in cols}


def _cell_types(names: list[str]) -> dict:
    """read_csv's dtype= for a file with these header names: every column read as strings except
    the target columns, which the C parser reads as numbers where it can (a column with a bad cell
    comes back as strings, parsed by _table_from_frame as before): 100,000 rows of x, y, z read
    ~5x faster than as strings, to the same float64 values."""
    return {i: str for i, name in enumerate(names) if name.strip().lower() not in _NUMERIC_COLUMNS}


def _csv_chunks(path: Path, chunk_rows: int | None):
    """The CSV in frames of at most chunk_rows rows (None: one frame) under the header's names:
    target columns as numbers where they parse (else strings), the others as strings; a missing
    cell of a short row is NaN. A row longer than the header is an InvalidInputError naming it:
    the frames are read with one column more than the header, which such a row fills (pandas
    itself would drop the extra fields of a row in a later chunk without a word)."""
    names, header_rows, header_lines = _csv_header(path)
    if not names:
        raise pd.errors.EmptyDataError("no header")
    _check_names(path, names)
    width = len(names)
    types = {**_cell_types(names), width: str}
    try:
        with _bounded(path, header_rows) as handle:
            frames = pd.read_csv(handle, dtype=types, skipinitialspace=True, header=None, skiprows=header_rows,
                                 names=list(range(width + 1)), chunksize=chunk_rows, encoding="utf-8-sig")
            yield from _checked_chunks(frames if chunk_rows is not None else [frames], names, width)
    except pd.errors.EmptyDataError:  # a header and no rows
        return
    except pd.errors.ParserError:  # a row longer than the header
        found = _too_long_row(path, width, header_rows)
        if found is None:
            raise
        row, fields = found
        raise InvalidInputError(f"{path}: row {row} has {fields} fields but the header has {width} "
                                f"({', '.join(names)}); fix or remove it") from None


def _checked_chunks(frames, names, width):
    """The frames of _csv_chunks under the header's names; a row that filled the extra column is a
    ParserError (a row longer than the header)."""
    for frame in frames:
        if len(frame) == 0:
            continue
        if frame[width].notna().any():
            raise pd.errors.ParserError("a row longer than the header")
        frame = frame.drop(columns=width)
        frame.columns = names
        yield frame


def _parquet_file(path: Path):
    """The pyarrow ParquetFile at `path`, its column names checked (_check_names) before any is read."""
    import pyarrow.parquet as pq

    try:
        handle = pq.ParquetFile(path)
    except Exception as exc:  # pyarrow raises its own ArrowInvalid (a ValueError) or OSError kinds
        raise InvalidInputError(f"{path}: cannot read as parquet: {str(exc).splitlines()[0]}") from None
    _check_names(path, handle.schema_arrow.names)
    return handle


def _read_parquet(path: Path) -> pd.DataFrame:
    return _parquet_file(path).read().to_pandas()


def _parquet_chunks(path: Path, chunk_rows: int):
    """The Parquet file in frames of at most chunk_rows rows (pyarrow record batches)."""
    handle = _parquet_file(path)
    for batch in handle.iter_batches(batch_size=chunk_rows):
        yield batch.to_pandas()


def write_table(path, frame: pd.DataFrame) -> None:
    """Write `frame` to `path` as CSV or Parquet (by its suffix), through the same writers as
    ChunkedTableWriter."""
    path = Path(path)
    kind = _file_format(path)
    require("pyarrow", "writing Parquet files" if kind == "parquet" else "writing CSV files")
    try:
        with atomic_path(path) as tmp:  # a failed write leaves an existing file as it was
            if kind == "csv":
                with open(tmp, "wb") as handle:
                    write_csv(handle, frame, header=True)
            else:
                import pyarrow.parquet as pq

                pq.write_table(_arrow_table(frame), tmp)
    except OSError as exc:
        raise InvalidInputError(f"{path}: cannot write: {exc.strerror or exc}") from None


def _arrow_table(frame: pd.DataFrame):
    """`frame` as a pyarrow Table (no index); a column pyarrow cannot convert is an error naming it."""
    import pyarrow as pa

    try:
        return pa.Table.from_pandas(frame, preserve_index=False)
    except (pa.ArrowException, ValueError, TypeError) as exc:
        for name in frame.columns:  # name the column at fault
            try:
                pa.array(frame[name], from_pandas=True)
            except (pa.ArrowException, ValueError, TypeError):
                raise InvalidInputError(f"column {name!r} holds values of mixed or unsupported types "
                                        f"({str(exc).splitlines()[0][:200]}); it cannot be written") from None
        raise InvalidInputError(f"the results cannot be written: {str(exc).splitlines()[0][:200]}") from None


def _json_cell(value):
    """A nested cell (list, struct, map) as JSON text for a CSV file; None stays missing."""
    if value is None:
        return None
    return json.dumps(value, default=str, ensure_ascii=False)


def write_csv(handle, frame: pd.DataFrame, *, header: bool) -> None:
    """Append `frame` to the binary `handle` as CSV rows (with the header line first when `header`):
    the one CSV writer of beekin's tables. pyarrow's writer quotes every text cell and column name
    (so a comma, quote or newline in an id or a name is kept, never shifting the columns) and writes
    numbers with their shortest round-trip digits; True / False cells are written as pandas writes
    them; a nested column (lists, structs from a Parquet input) is written as JSON text."""
    import pyarrow as pa
    import pyarrow.csv as pa_csv

    frame = frame.copy(deep=False)
    for name in frame.columns[frame.dtypes == np.dtype(bool)]:
        frame[name] = np.where(frame[name].to_numpy(), "True", "False")
    table = _arrow_table(frame)
    for i, field in enumerate(table.schema):
        if pa.types.is_nested(field.type) or pa.types.is_binary(field.type) or pa.types.is_large_binary(field.type):
            cells = [_json_cell(v.decode("utf-8", "backslashreplace") if isinstance(v, bytes) else v)
                     for v in table.column(i).to_pylist()]
            table = table.set_column(i, field.name, pa.array(cells, type=pa.string()))
    try:
        pa_csv.write_csv(table, handle, pa_csv.WriteOptions(include_header=header, quoting_style="needed"))
    except pa.ArrowException as exc:
        raise InvalidInputError(f"the results cannot be written as CSV: {str(exc).splitlines()[0][:200]}") from None


def check_table_path(path) -> None:
    """Raise InvalidInputError unless `path` names a .csv/.parquet table that can be written; the file
    itself is not opened (an existing one stays as it is until a run succeeds)."""
    _file_format(Path(path))
    check_writable(path)


class ChunkedTableWriter:
    """Write a result table chunk by chunk (CSV or Parquet by the suffix) into a temporary file beside
    `path`, moved onto `path` only by `close()` after the last chunk: a run that fails leaves an
    existing file at `path` untouched. Use as a context manager (an exception discards the file)."""

    def __init__(self, path) -> None:
        self.path = Path(path)
        self.kind = _file_format(self.path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            handle = tempfile.NamedTemporaryFile(dir=self.path.parent, prefix=f".{self.path.name}.",
                                                 suffix=".part", delete=False)
            handle.close()
        except OSError as exc:
            raise InvalidInputError(f"{self.path}: cannot write: {exc.strerror or exc}") from None
        self.temporary = Path(handle.name)
        self._parquet = None
        self._written = False

    def write(self, frame: pd.DataFrame) -> None:
        try:
            if self.kind == "csv":
                with open(self.temporary, "ab" if self._written else "wb") as handle:
                    write_csv(handle, frame, header=not self._written)
            else:
                import pyarrow.parquet as pq

                table = _arrow_table(frame)
                if self._parquet is None:
                    self._parquet = pq.ParquetWriter(self.temporary, table.schema)
                self._parquet.write_table(table)
        except OSError as exc:
            raise InvalidInputError(f"{self.path}: cannot write: {exc.strerror or exc}") from None
        self._written = True

    def close(self) -> None:
        if self._parquet is not None:
            self._parquet.close()
        try:
            replace_keeping_mode(self.temporary, self.path)  # an existing file's mode, else the umask's
        except OSError as exc:
            self.discard()
            raise InvalidInputError(f"{self.path}: cannot write: {exc.strerror or exc}") from None

    def discard(self) -> None:
        if self._parquet is not None:
            self._parquet.close()
        self.temporary.unlink(missing_ok=True)

    def __enter__(self) -> "ChunkedTableWriter":
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.close()
        else:
            self.discard()


# ------------------------------------------------------------------------------- goal target tables
# A table of per-row targets for an IK of goals (beekin solve-batch / solve-path --goals): columns
# named "<goal name>.<field>", the goal's name as in its goals file (compared without case and
# surrounding spaces, as every column name). The fields of each kind of goal, in groups; a group
# not given keeps the goal's own value from the file in every row, a group given in part is an error.
GOAL_FIELD_GROUPS = {
    "position": ("x", "y", "z"),
    "quaternion": QUATERNION_COLUMNS,
    "rpy": RPY_COLUMNS,
    "rotvec": ROTVEC_COLUMNS,
    "direction": ("dx", "dy", "dz"),
    "value": ("value",),
}
_ORIENTATION_GROUPS = ("quaternion", "rpy", "rotvec")
GOAL_GROUPS = {  # goal type -> the groups its rows may give ("orientation": one of _ORIENTATION_GROUPS)
    "Pose": ("position", "orientation"), "Bounds": ("position", "orientation"), "Position": ("position",),
    "Orientation": ("orientation",), "Axis": ("position", "direction"), "Direction": ("direction",),
    "LookAt": ("position",), "Joint": ("value",),
}
_BARE_FIELDS = frozenset(f for fields in GOAL_FIELD_GROUPS.values() for f in fields)


@dataclass(frozen=True)
class GoalTargetTable:
    """targets: one entry per goal, None (the table gives it nothing: its own target in every row)
    or a list of m targets in the form beekin.IK(goals=...).solve_batch's targets= takes; rows (m,)
    the 0-based data row of each; skipped: messages for the rows left out; passthrough: {column:
    (m,) values} of the columns that name no goal; columns: {goal name: its columns in the file}."""

    targets: list
    rows: np.ndarray
    skipped: list[str]
    passthrough: dict
    columns: dict


def read_goal_targets(path, goals) -> GoalTargetTable:
    """The per-row targets of `goals` (beekin.goals goals, e.g. from a goals file) from a table at
    `path` (.csv or .parquet) with columns "<goal name>.<field>" (see GOAL_GROUPS; fields x, y, z
    [m], one orientation qw, qx, qy, qz or roll, pitch, yaw [rad] or rx, ry, rz [rad], dx, dy, dz,
    value [rad or m]). A bad row (a cell that is no number, a target its goal refuses) is reported
    and skipped; a column that names an unknown goal or field, a group given in part, or no goal
    column at all is an error. The table is read whole."""
    path = Path(path)
    frame = _whole_frame(path)
    frame.columns = _check_names(path, frame.columns)
    if len(frame) == 0:
        raise InvalidInputError(f"{path}: no data rows")
    by_name = {}
    for g, goal in enumerate(goals):
        if type(goal).__name__ not in GOAL_GROUPS or not isinstance(getattr(goal, "name", None), str):
            raise InvalidInputError(f"goals must be beekin.goals goals; got {goal!r}")
        by_name.setdefault(goal.name.strip().lower(), []).append(g)
    given: dict[int, dict[str, str]] = {}  # goal -> {field: column}
    passthrough_names = []
    for column in frame.columns:
        prefix, dot, field_name = column.rpartition(".")
        if not dot:
            if column in _BARE_FIELDS:
                raise InvalidInputError(f"{path}: column {_names([column])} names no goal; a goal's column is "
                                        f"'<goal name>.{column}' (goals: {_names(g.name for g in goals)})")
            passthrough_names.append(column)
            continue
        prefix = prefix.strip()
        if prefix not in by_name:
            raise InvalidInputError(f"{path}: column {_names([column])}: no goal is named {prefix!r}; goals: "
                                    f"{_names(g.name for g in goals)}")
        if len(by_name[prefix]) > 1:
            raise InvalidInputError(f"{path}: column {_names([column])}: goals {_names(goals[g].name for g in by_name[prefix])} "
                                    "differ only in case; rename one in the goals file")
        g = by_name[prefix][0]
        goal = goals[g]
        allowed = [f for group in _groups_of(goal) for f in GOAL_FIELD_GROUPS[group]]
        field_name = field_name.strip()
        if field_name not in allowed:
            raise InvalidInputError(f"{path}: column {_names([column])}: a {type(goal).__name__} goal's fields are "
                                    f"{', '.join(allowed)}")
        given.setdefault(g, {})[field_name] = column
    if not given:
        raise InvalidInputError(f"{path}: no column names a goal; name them '<goal name>.<field>' "
                                f"(goals: {_names(g.name for g in goals)}), e.g. {_names([goals[0].name + '.x'])}")
    groups: dict[int, list[str]] = {}
    for g, fields in given.items():
        goal = goals[g]
        chosen = []
        for group in _groups_of(goal):
            names = GOAL_FIELD_GROUPS[group]
            present = [f for f in names if f in fields]
            if present and len(present) < len(names):
                missing = [f"{goal.name}.{f}" for f in names if f not in fields]
                raise InvalidInputError(f"{path}: columns {_names(fields[f] for f in present)} need "
                                        f"{_names(missing)} too")
            if present:
                chosen.append(group)
        forms = [c for c in chosen if c in _ORIENTATION_GROUPS]
        if len(forms) > 1:
            raise InvalidInputError(f"{path}: goal {goal.name!r} is given two orientations ({' and '.join(forms)}); "
                                    "keep one")
        groups[g] = chosen
    m = len(frame)
    values = {g: {f: _numbers(frame[c]) for f, c in fields.items()} for g, fields in given.items()}
    per_goal: dict[int, list] = {g: [None] * m for g in given}
    skipped: list[tuple[int, str]] = []
    keep = np.ones(m, dtype=bool)
    for g, fields in given.items():  # cells that are no finite number: the row skipped
        for f, column in fields.items():
            bad = np.flatnonzero(~np.isfinite(values[g][f]) & keep)
            for r in bad:
                cell = frame[column].iloc[r]
                if cell is None or (not isinstance(cell, str) and pd.isna(cell)):
                    why = "the cell is missing"
                else:
                    shown = cell if isinstance(cell, str) else format(cell, "g")
                    if len(shown) > MAX_CELL_ECHO:
                        shown = f"{shown[:MAX_CELL_ECHO]}... ({len(shown)} characters)"
                    why = f"{shown!r} is not a finite number"
                skipped.append((int(r), f"row {r}: column {_names([column])}: {why}"))
                keep[r] = False
    for r in np.flatnonzero(keep):
        for g in given:
            goal = goals[g]
            try:
                target = _goal_target(goal, groups[g], {f: float(v[r]) for f, v in values[g].items()})
                goal.data(target)  # the goal's own checks (a zero direction, a quaternion far from unit)
            except InvalidInputError as exc:
                skipped.append((int(r), f"row {r}: goal {goal.name!r}: {exc}"))
                keep[r] = False
                break
            per_goal[g][r] = target
    skipped.sort(key=lambda item: item[0])
    messages = [message for _, message in skipped]
    if not keep.any():
        raise InvalidInputError(f"{path}: no valid rows; first problem: {messages[0]}")
    kept = np.flatnonzero(keep)
    targets = [None if g not in per_goal else [per_goal[g][r] for r in kept] for g in range(len(goals))]
    passthrough = {c: frame[c].to_numpy()[keep] for c in passthrough_names}
    return GoalTargetTable(targets, kept, messages, passthrough,
                           {goals[g].name: list(fields.values()) for g, fields in given.items()})


def _groups_of(goal) -> list[str]:
    out = []
    for group in GOAL_GROUPS[type(goal).__name__]:
        out.extend(_ORIENTATION_GROUPS if group == "orientation" else (group,))
    return out


def _goal_target(goal, groups: list[str], cells: dict):
    """The target of `goal` in one row: the groups given from the row's cells, the rest the goal's own."""
    from . import targets as _targets
    from ._validate import as_orientation

    kind = type(goal).__name__

    def vec(names):
        return np.array([cells[n] for n in names])

    rotation = None
    for form in _ORIENTATION_GROUPS:
        if form in groups:
            rotation = as_orientation(vec(GOAL_FIELD_GROUPS[form]), form, what=f"{goal.name} orientation")
    position = vec(GOAL_FIELD_GROUPS["position"]) if "position" in groups else None
    if kind in ("Pose", "Bounds"):
        own_position, own_rotation = _targets.one_target(goal.target)
        return (own_position if position is None else position, own_rotation if rotation is None else rotation)
    if kind == "Orientation":
        return rotation
    if kind in ("Position", "LookAt"):
        return position
    if kind == "Axis":
        own_position, own_direction = goal.target
        direction = vec(GOAL_FIELD_GROUPS["direction"]) if "direction" in groups else own_direction
        return (own_position if position is None else position, direction)
    if kind == "Direction":
        return vec(GOAL_FIELD_GROUPS["direction"])
    return cells["value"]
