"""Writing result files so that a killed job never leaves a file that looks finished, and so
that the same data always gives the same bytes."""

from __future__ import annotations

import csv
import gzip
import lzma
import io
import json
import os
import pickle
import zipfile
from pathlib import Path

import numpy as np


def atomic_write_bytes(path: str | Path, data: bytes):
    """Write to a temporary sibling, then rename over `path` (atomic on POSIX)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")  # (two processes may write the same file)
    tmp.write_bytes(data)
    os.replace(tmp, path)


def write_bytes_if_changed(path: str | Path, data: bytes) -> bool:
    """atomic_write_bytes unless the file holds these bytes already (its mtime kept); whether it wrote."""
    path = Path(path)
    if path.exists() and path.read_bytes() == data:
        return False
    atomic_write_bytes(path, data)
    return True


# Where a checkpoint's classes lived before the package was laid out in floors: a run checkpointed
# then resumes (its bytes are the same either way).
MOVED_CLASSES = {("gsbfn.train", "History"): ("gsbfn.run.train", "History")}


class _Unpickler(pickle.Unpickler):
    def find_class(self, module, name):
        return super().find_class(*MOVED_CLASSES.get((module, name), (module, name)))


def atomic_write_pickle(path: str | Path, obj):
    atomic_write_bytes(path, pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))


def read_pickle(path: str | Path):
    """A pickled checkpoint, or None when there is none or it cannot be read (cannot happen with
    atomic writes, but never trust it); classes that moved are found where they are now."""
    path = Path(path)
    if not path.exists():
        return None
    try:
        return _Unpickler(io.BytesIO(path.read_bytes())).load()
    except (pickle.UnpicklingError, EOFError, AttributeError, ValueError, ImportError):
        return None


def json_bytes(obj) -> bytes:
    """JSON with sorted keys: the same object gives the same bytes."""
    return (json.dumps(obj, indent=1, sort_keys=True) + "\n").encode()


def compact_json_bytes(obj) -> bytes:
    """JSON with sorted keys on one line: the committed data's form (a third smaller than
    json_bytes', whose line per number is most of a long run's record)."""
    return (json.dumps(obj, sort_keys=True, separators=(",", ":")) + "\n").encode()


def atomic_write_json(path: str | Path, obj):
    atomic_write_bytes(path, json_bytes(obj))


def npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """An .npz archive (readable by np.load) whose bytes depend only on the arrays: np.savez
    stamps each member with the current time."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(arrays):
            info = zipfile.ZipInfo(name + ".npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            member = io.BytesIO()
            np.lib.format.write_array(member, np.asarray(arrays[name]), allow_pickle=False)
            zf.writestr(info, member.getvalue())
    return buf.getvalue()


def rows_csv_bytes(rows: list[dict], columns) -> bytes:
    """A run's rows as CSV (trials.csv, episodes.csv): a header of `columns`, floats written with
    repr, so that a reread row is the same number."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (repr(float(v)) if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue().encode()


DECOMPRESS = {".xz": lzma.decompress, ".gz": gzip.decompress}
"""How a compressed CSV is read, by its suffix (.xz: the committed data's form)."""


def read_trials_csv(path: str | Path) -> dict[str, np.ndarray]:
    """trials.csv (or episodes.csv) as columns; read compressed where the file is, or where only its
    compressed twin exists (the committed data's form: .csv.xz)."""
    path = Path(path)
    if not path.exists():
        path = next((t for t in (path.with_name(path.name + x) for x in DECOMPRESS) if t.exists()), path)
    if path.suffix in DECOMPRESS:
        rows = list(csv.reader(io.StringIO(DECOMPRESS[path.suffix](path.read_bytes()).decode())))
    else:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    cols = {}
    for j, name in enumerate(header):
        values = [r[j] for r in body]
        is_int = all(v.lstrip("-").isdigit() for v in values)
        cols[name] = np.array([int(v) for v in values] if is_int else [float(v) for v in values])
    return cols
