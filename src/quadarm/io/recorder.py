"""Chunked HDF5 log of a run: one resizable dataset per signal, flushed every ``chunk`` ticks.

Per tick, :meth:`Recorder.record` only copies values into a preallocated numpy buffer (one row
per tick, the signals side by side; :meth:`Recorder.row` hands a compiled writer the row
whole); the HDF5 write happens once per chunk. A full chunk that starts on a chunk boundary
(every one but a partial last) is written whole with ``write_direct_chunk``, its bytes as they
are (the datasets have no filters), skipping h5py's selection machinery, and the datasets
are extended with ``set_extent``, the call ``Dataset.resize`` makes: ≈ 7 → 0.7 ms a flush for
a walk's 27 signals, the same file content (tests/test_recorder.py). A run that fails midway
still leaves a readable file: every flush ends with ``h5py.File.flush()`` and
:meth:`Recorder.close` (also called by the context manager on an exception) writes the partial
last chunk and the row count.
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType
from typing import Any

import h5py
import numpy as np

#: Ticks between writes: at most this many (0.25 s at 1 kHz) are lost when the process is
#: killed outright (SIGKILL); a caught signal or an error writes the partial chunk.
FLUSH_TICKS = 250


class Recorder:
    """Append-only log.

    Args:
        path: HDF5 file to create.
        signals: name → per-tick shape (``()`` for scalars).
        chunk: ticks buffered in memory between writes (default :data:`FLUSH_TICKS`).
        attrs: metadata stored on the file (strings, numbers).
    """

    def __init__(
        self,
        path: Path,
        signals: dict[str, tuple[int, ...]],
        chunk: int = FLUSH_TICKS,
        attrs: dict[str, Any] | None = None,
    ) -> None:
        self.path = Path(path)
        self.chunk = int(chunk)
        # no chunk cache: each chunk is written whole, once, and never read back here. With
        # h5py's default (1 MB per dataset) the writer's memory grew ~24 MB per simulated
        # minute of a walk without bound (benchmarks/soak.py); without it, it stays flat.
        self._file = h5py.File(self.path, "w", rdcc_nbytes=0)
        for key, value in (attrs or {}).items():
            self._file.attrs[key] = value
        # every signal's columns side by side in one (chunk, width) buffer, in the order given:
        # a tick is one row, which a compiled writer can fill whole (:meth:`row`); each
        # signal's buffer is a view of its columns, shaped (chunk, *shape)
        sizes = [int(np.prod(shape, dtype=int)) for shape in signals.values()]
        starts = np.cumsum([0, *sizes])
        self.width = int(starts[-1])
        self._rows = np.zeros((self.chunk, self.width))
        self._buffers = {
            k: self._rows[:, a:b].reshape(self.chunk, *shape)
            for (k, shape), a, b in zip(signals.items(), starts[:-1], starts[1:], strict=True)
        }
        for k, buf in self._buffers.items():  # views, never copies (a copy would lose writes)
            if buf.size and not np.shares_memory(buf, self._rows):
                raise ValueError(f"signal {k!r}: its shape cannot view the row buffer")
        self._datasets = {
            k: self._file.create_dataset(
                k,
                shape=(0, *shape),
                maxshape=(None, *shape),
                # a zero-length signal (the arm of a robot without one) has no chunk to store
                chunks=(self.chunk, *shape) if all(shape) else None,
                dtype="f8",
            )
            for k, shape in signals.items()
        }
        self._fill = 0
        self.rows = 0
        self.direct_chunks = 0  # chunks written whole (write_direct_chunk), for the tests
        self._closed = False

    def record(self, **values: Any) -> None:
        """Store one tick; every signal must be given."""
        i = self._fill
        for key, buf in self._buffers.items():
            buf[i] = values[key]
        self._fill += 1
        if self._fill == self.chunk:
            self.flush()

    def row(self) -> np.ndarray:
        """The next tick's row (``width`` values: the signals' in their order, flattened),
        for a writer that fills it whole; :meth:`commit` stores it."""
        return self._rows[self._fill]

    def commit(self) -> None:
        """Store the row :meth:`row` gave, as :meth:`record` stores a tick."""
        self._fill += 1
        if self._fill == self.chunk:
            self.flush()

    @property
    def rows_buffer(self) -> np.ndarray:
        """The (chunk, width) buffer :meth:`row` gives rows of, for a compiled writer that
        fills rows from :attr:`filled` on and then sets :attr:`filled`."""
        return self._rows

    @property
    def filled(self) -> int:
        """Rows of the buffer filled and not yet written to the file (< ``chunk``)."""
        return self._fill

    @filled.setter
    def filled(self, n: int) -> None:
        """Rows filled by a writer of the buffer; a full buffer is written (:meth:`flush`)."""
        if not 0 <= n <= self.chunk:
            raise ValueError(f"filled={n}; valid: 0 to the chunk's {self.chunk} rows")
        self._fill = int(n)
        if self._fill == self.chunk:
            self.flush()

    def flush(self) -> None:
        n = self._fill
        if n == 0:
            return
        whole = n == self.chunk and self.rows % self.chunk == 0  # one aligned, full chunk
        for key, ds in self._datasets.items():
            buf = self._buffers[key]
            # Dataset.resize's own call, without its Python checks (≈ 50 → 6 µs a dataset)
            ds.id.set_extent((self.rows + n, *buf.shape[1:]))
            if whole and buf.size and ds.chunks == buf.shape:
                # tobytes: the view's values in C order, which a chunk's bytes are
                ds.id.write_direct_chunk((self.rows,) + (0,) * (buf.ndim - 1), buf.tobytes())
                self.direct_chunks += 1
            else:
                ds[self.rows : self.rows + n] = buf[:n]
        self.rows += n
        self._fill = 0
        self._file.attrs["rows"] = self.rows
        self._file.flush()

    def set_attr(self, key: str, value: Any) -> None:
        self._file.attrs[key] = value

    def close(self) -> None:
        if self._closed:
            return
        self.flush()
        self._file.close()
        self._closed = True

    def __enter__(self) -> Recorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc is not None and not self._closed:
            self._file.attrs["failed"] = f"{type(exc).__name__}: {exc}"
        self.close()


def read_log(path: Path) -> dict[str, np.ndarray]:
    """All signals of a log as arrays (rows = ticks)."""
    with h5py.File(path, "r") as f:
        return {k: np.asarray(f[k]) for k in f}
