"""Where the master puts the recorded rows: in memory (analyses), or streamed to ``results.csv``.

The master hands each recorded row to a recorder: ``start(columns, units, rows)`` once, then
``add(row)`` per row, ``finish()`` at the end. Both recorders check the values for finiteness
(a non-finite value fails the run, naming the column and the time).

- :class:`MemoryRecorder` keeps every row in one array, allocated at the start; its size is
  checked first (:data:`MEMORY_LIMIT`), so a run that would not fit is refused before it starts.
- :class:`CsvRecorder` writes the rows to ``results.csv`` in chunks as they come, so that memory
  stays bounded whatever the stop time, and keeps a copy for the plot: every row up to
  :data:`PLOT_ROWS`, and beyond that each column's minimum and maximum per bucket of rows, in the
  order they occurred (the envelope a plot of every row would show).

``results.csv`` is byte for byte what ``numpy.savetxt(..., fmt="%.15g")`` of the whole record writes
(:func:`csv_rows`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .errors import SimulationError

CSV_FORMAT = "%.15g"
CHUNK_ROWS = 4096
PLOT_ROWS = 40_000
"""Rows a plot gets at most (a streamed record longer than this is reduced to its envelope)."""
MEMORY_LIMIT = 2**30
"""Bytes a record held in memory may take (1 GiB): beyond that an analysis is refused."""


def non_finite(columns: list[str], data: np.ndarray) -> SimulationError | None:
    """The error for the first non-finite value in ``data``, or ``None``.

    Parameters
    ----------
    columns : list of str
        The column names, ``time`` first, then ``<instance>.<variable>``.
    data : numpy.ndarray
        Rows of values, time [s] in column 0.

    Returns
    -------
    SimulationError or None
        Naming the column's instance, the time and the column; ``None`` if every value is finite.
    """
    bad = ~np.isfinite(data)
    if not bad.any():
        return None
    row, col = np.argwhere(bad)[0]
    return SimulationError(columns[col].split(".")[0], float(data[row, 0]),
                           f"{columns[col]} is not finite ({data[row, col]})")


def csv_header(columns: list[str]) -> str:
    """The first line of ``results.csv``.

    Parameters
    ----------
    columns : list of str
        The column names, ``time`` first.

    Returns
    -------
    str
        The names, comma-separated, with the newline.
    """
    return ",".join(columns) + "\n"


def write_csv(path: Path, columns: list[str], data: np.ndarray) -> None:
    """``results.csv`` from a record in memory.

    Parameters
    ----------
    path : Path
        The file to write (replaced if it exists).
    columns : list of str
        The column names, ``time`` first.
    data : numpy.ndarray
        The rows, SI, written as :data:`CSV_FORMAT`.
    """
    with open(path, "w") as f:
        f.write(csv_header(columns))
        for start in range(0, len(data), CHUNK_ROWS):
            f.write(csv_rows(data[start:start + CHUNK_ROWS]))


def csv_rows(block: np.ndarray) -> str:
    """Rows of ``results.csv``: each value as :data:`CSV_FORMAT`, comma-separated, the bytes
    ``numpy.savetxt(..., delimiter=",", fmt=CSV_FORMAT)`` writes (which itself leaves reference
    cycles behind at every call, garbage that a long streamed run would pile up until the
    collector runs).

    Parameters
    ----------
    block : numpy.ndarray
        Rows by columns, finite, SI.

    Returns
    -------
    str
        One line per row, each ending in a newline.
    """
    line = ",".join([CSV_FORMAT] * block.shape[1]) + "\n"
    return "".join(line % tuple(row) for row in block.tolist())


class MemoryRecorder:
    """Every row in memory (see the module docstring).

    Attributes
    ----------
    streamed_to : None
        Always ``None``: the record is in memory only.
    """

    streamed_to: Path | None = None

    def start(self, columns: list[str], units: list[str], rows: int) -> None:
        """Allocate the record, once, before the first row.

        Parameters
        ----------
        columns : list of str
            The column names, ``time`` first.
        units : list of str
            Their units (not needed here).
        rows : int
            How many rows the run records.

        Raises
        ------
        MemoryError
            If the record would take more than :data:`MEMORY_LIMIT` bytes (before anything is allocated).
        """
        need = rows * len(columns) * 8
        if need > MEMORY_LIMIT:
            raise MemoryError(f"the record of {rows} rows of {len(columns)} values needs {need / 2**30:.1f} GiB "
                              f"in memory (at most {MEMORY_LIMIT / 2**30:.0f} GiB)")
        self.columns = columns
        self.data = np.empty((rows, len(columns)))
        self.rows = 0

    def add(self, row: list[float]) -> None:
        """Keep one row.

        Parameters
        ----------
        row : list of float
            Time [s] first, then the recorded values, SI; copied, so the caller may reuse the list.
        """
        self.data[self.rows] = row
        self.rows += 1

    def add_rows(self, block: np.ndarray) -> None:
        """Keep the rows of ``block`` (``(rows, columns)``), as :meth:`add` each (copied)."""
        self.data[self.rows:self.rows + len(block)] = block
        self.rows += len(block)

    def finish(self) -> np.ndarray:
        """The record.

        Returns
        -------
        numpy.ndarray
            The rows added, ``(rows, columns)``.

        Raises
        ------
        SimulationError
            For the first non-finite value (:func:`non_finite`).
        """
        data = self.data[:self.rows]
        error = non_finite(self.columns, data)
        if error is not None:
            raise error
        return data


class CsvRecorder:
    """Rows streamed to ``path`` in chunks; a bounded copy kept for the plot.

    Parameters
    ----------
    path : Path
        The ``results.csv`` to write (replaced if it exists).

    Attributes
    ----------
    streamed_to : Path
        ``path``, where the rows went.
    """

    def __init__(self, path: Path):
        self.streamed_to = Path(path)

    def start(self, columns: list[str], units: list[str], rows: int) -> None:
        """Open the file and write its header (arguments as :meth:`MemoryRecorder.start`); of a
        record of more than :data:`PLOT_ROWS` rows the plot's copy keeps the envelope.

        Raises
        ------
        OSError
            If the file cannot be opened.
        """
        self.columns = columns
        self.rows = 0
        self._file = open(self.streamed_to, "w")
        self._file.write(csv_header(columns))
        self._bucket = max(1, math.ceil(rows / (PLOT_ROWS // 2))) if rows > PLOT_ROWS else 1
        chunk = CHUNK_ROWS if self._bucket == 1 else self._bucket * max(1, CHUNK_ROWS // self._bucket)
        self._chunk = np.empty((chunk, len(columns)))
        self._filled = 0
        self._plot: list[np.ndarray] = []

    def add(self, row: list[float]) -> None:
        """Add one row to the chunk; a full chunk is checked and written.

        Raises
        ------
        SimulationError
            For the first non-finite value of a chunk written (the file is closed).
        """
        self._chunk[self._filled] = row
        self._filled += 1
        if self._filled == len(self._chunk):
            self._flush()

    def add_rows(self, block: np.ndarray) -> None:
        """Add the rows of ``block`` (``(rows, columns)``), as :meth:`add` each: the same chunks
        are written (copied)."""
        done = 0
        while done < len(block):
            take = min(len(block) - done, len(self._chunk) - self._filled)
            self._chunk[self._filled:self._filled + take] = block[done:done + take]
            self._filled += take
            done += take
            if self._filled == len(self._chunk):
                self._flush()

    def _flush(self) -> None:
        block = self._chunk[:self._filled]
        error = non_finite(self.columns, block)
        if error is not None:
            self._file.close()
            raise error
        self._file.write(csv_rows(block))
        self._plot.append(envelope(block, self._bucket))
        self.rows += self._filled
        self._filled = 0

    def finish(self) -> np.ndarray:
        """Write the last rows and close the file.

        Returns
        -------
        numpy.ndarray
            The copy for the plot: every row, or each bucket's envelope (:func:`envelope`).

        Raises
        ------
        SimulationError
            For the first non-finite value of the last rows.
        """
        if self._filled:
            self._flush()
        self._file.close()
        return np.concatenate(self._plot) if self._plot else np.empty((0, len(self.columns)))

    def abort(self) -> None:
        """Close the file after a failed run (``orchestrate run`` discards the result folder it is in)."""
        if not self._file.closed:
            self._file.close()


def envelope(block: np.ndarray, bucket: int) -> np.ndarray:
    """``block`` reduced to two rows per ``bucket`` rows: in each column the bucket's minimum and
    maximum, in the order they occurred, at the bucket's first and last time (``bucket`` 1: as is).

    Parameters
    ----------
    block : numpy.ndarray
        Rows, time [s] in column 0.
    bucket : int
        Rows per bucket; a last, shorter bucket is reduced alike.

    Returns
    -------
    numpy.ndarray
        Two rows per bucket (a copy of ``block`` for ``bucket`` 1).
    """
    if bucket == 1:
        return block.copy()
    out = []
    whole = len(block) // bucket * bucket
    for part in (block[:whole].reshape(-1, bucket, block.shape[1]), block[whole:][None, ...]):
        if part.shape[1] == 0:
            continue
        lo, hi = part.argmin(axis=1), part.argmax(axis=1)
        first, second = np.minimum(lo, hi), np.maximum(lo, hi)
        take = np.take_along_axis
        pair = np.empty((part.shape[0], 2, part.shape[2]))
        pair[:, 0] = take(part, first[:, None, :], axis=1)[:, 0]
        pair[:, 1] = take(part, second[:, None, :], axis=1)[:, 0]
        pair[:, 0, 0] = part[:, 0, 0]
        pair[:, 1, 0] = part[:, -1, 0]
        out.append(pair.reshape(-1, part.shape[2]))
    return np.concatenate(out)
