"""The sweep's results: an append-only Parquet dataset, DIR/results.parquet/part-NNNNNN.parquet.

Each flush writes the rows that arrived since the last one as a new part (a hidden temporary
file in the same folder, then a rename), and never opens an old part again: the bytes written
grow with the rows, not with their square, and a sweep stopped at any moment (even SIGKILL)
leaves only complete parts (a half-written temporary file is hidden, ignored and removed by the
next run). The folder reads as one table: `pandas.read_parquet("DIR/results.parquet")` or
`pyarrow.parquet.read_table` of the same path; `read_results(DIR)` gives it as numpy arrays
sorted by (draw, mode).
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path

import numpy as np

RESULT_COLUMNS = ["draw", "mode", "status", "message", "rms_e", "max_e", "max_du", "chatter", "wall"]
FLUSH_SECONDS = 1.0
PART = re.compile(r"part-(\d{6,})\.parquet$")


class StoreError(RuntimeError):
    """A results folder this sweep cannot append to (an old single file, other columns)."""


def parts(folder: Path) -> list[Path]:
    """The complete parts of a results folder, in the order written."""
    if not folder.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in folder.iterdir() if (m := PART.fullmatch(p.name))]
    return [p for _, p in sorted(found)]


def rows_in(folder) -> int:
    """Rows in the complete parts (0 for none), from the parts' footers only."""
    import pyarrow.parquet as pq
    total = 0
    for p in parts(Path(folder)):
        try:
            total += pq.read_metadata(p).num_rows
        except (OSError, ValueError):
            pass
    return total


class ResultStore:
    """DIR/results.parquet/: the rows so far keyed by (draw, mode); new ones appended as parts."""

    def __init__(self, directory: Path, param_columns: list[str], integer_columns: set):
        import pyarrow as pa
        import pyarrow.parquet as pq
        self.path = Path(directory) / "results.parquet"
        self.param_columns = list(param_columns)
        fields = [("draw", pa.int64()), ("mode", pa.int64()), ("status", pa.string()), ("message", pa.string())]
        fields += [(c, pa.float64()) for c in RESULT_COLUMNS[4:]]
        fields += [(c, pa.int64() if c in integer_columns else pa.float64()) for c in self.param_columns]
        self.schema = pa.schema(fields)
        self.keys: set = set()
        self.pending: list[dict] = []
        self.last_flush = time.monotonic()
        self.bytes_written = 0
        self.parts_written = 0
        if self.path.is_file():
            raise StoreError(f"{self.path} is a single file (a sweep of an older version): use another --out")
        self.path.mkdir(parents=True, exist_ok=True)
        for stale in self.path.glob(".part-*.tmp"):
            stale.unlink(missing_ok=True)
        existing = parts(self.path)
        self.next_part = int(PART.fullmatch(existing[-1].name).group(1)) + 1 if existing else 0
        for p in existing:
            table = pq.read_table(p, columns=["draw", "mode"])
            names = pq.read_schema(p).names
            if names != self.schema.names:
                raise StoreError(f"{p} has columns {names}, this sweep writes {self.schema.names}: use another --out")
            self.keys.update(zip(table.column("draw").to_pylist(), table.column("mode").to_pylist()))

    @property
    def rows(self) -> set:
        """The (draw, mode) pairs stored or pending."""
        return self.keys

    def add(self, row: dict) -> bool:
        """Queues a row unless its (draw, mode) is already there; True if added."""
        key = (row["draw"], row["mode"])
        if key in self.keys:
            return False
        self.keys.add(key)
        self.pending.append({c: row.get(c) for c in self.schema.names})
        return True

    def flush(self, force: bool = False) -> None:
        """Writes the pending rows as one new part (at most once a second unless forced)."""
        if not self.pending or (not force and time.monotonic() - self.last_flush < FLUSH_SECONDS):
            return
        import pyarrow as pa
        import pyarrow.parquet as pq
        table = pa.Table.from_pylist(self.pending, schema=self.schema)
        name = f"part-{self.next_part:06d}.parquet"
        tmp = self.path / f".{name}.{os.getpid()}.tmp"
        pq.write_table(table, tmp)
        size = tmp.stat().st_size
        os.replace(tmp, self.path / name)
        self.next_part += 1
        self.parts_written += 1
        self.bytes_written += size
        self.pending = []
        self.last_flush = time.monotonic()


def read_results(directory) -> dict:
    """The results of a sweep as {column: numpy array} (strings as object arrays), sorted by
    (draw, mode), each pair once."""
    import pyarrow.parquet as pq
    found = parts(Path(directory) / "results.parquet")
    if not found:
        raise FileNotFoundError(f"no results in {Path(directory) / 'results.parquet'}")
    import pyarrow as pa
    table = pa.concat_tables([pq.read_table(p) for p in found])
    kinds = {"string": object, "int64": np.int64}
    out = {name: np.asarray(table.column(name).to_pylist(), dtype=kinds.get(str(table.schema.field(name).type), float))
           for name in table.schema.names}
    keys = list(zip(out["draw"].tolist(), out["mode"].tolist()))
    first = {}
    for i, k in enumerate(keys):
        first.setdefault(k, i)
    order = np.array(sorted(first.values(), key=lambda i: keys[i]), dtype=int)
    return {name: values[order] for name, values in out.items()}
