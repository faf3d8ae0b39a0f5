"""A study's output folder: rows as they finish, and the results file.

``DIR/parts/part-NNNNN.parquet``: rows written as they finish (every
``FLUSH_ROWS``, default each one, to a temporary name then renamed, so a
killed run leaves only whole parts and loses at most the variants in
flight); every ``COMPACT_PARTS`` parts are merged into one (a kill between
the merge and the removal of its inputs leaves rows twice, which reading
takes once); ``DIR/results.parquet``:
every row sorted by variant id, without the timing columns, so the same
study gives the same file on any backend, worker count, and after a resume;
``DIR/timings.parquet``: id, planning wall time (s), worker; ``DIR/study.json``:
the study's name, source, keys and variant count, checked on resume (a
folder holds one study).
"""
from __future__ import annotations

import json
import os
import pathlib

import pyarrow as pa
import pyarrow.parquet as pq

from coop_dynamics.system import ConfigError

from .study import Study

FLUSH_ROWS = 1
COMPACT_PARTS = 64
RESULT_COLUMNS = ("success", "error", "message", "T", "criterion_value", "binding", "partial",
                  "peak_torque_ratio", "max_internal_force", "iterations", "evaluations", "min_clearance",
                  "closest_pair")
TIMING_COLUMNS = ("plan_time_s", "worker")


def _manifest(study: Study) -> dict:
    return {"name": study.name, "source": study.source, "keys": list(study.keys),
            "variants": len(study.variants), "base": study.base}


def _schema(study: Study, timings: bool = True) -> pa.Schema:
    types = {"id": pa.string(), "success": pa.bool_(), "error": pa.string(), "message": pa.string(),
             "T": pa.float64(), "criterion_value": pa.float64(), "binding": pa.string(), "partial": pa.bool_(),
             "peak_torque_ratio": pa.float64(), "max_internal_force": pa.float64(), "iterations": pa.int64(),
             "evaluations": pa.int64(), "plan_time_s": pa.float64(), "worker": pa.string(),
             "min_clearance": pa.float64(), "closest_pair": pa.string()}
    names = ["id", *study.keys, *RESULT_COLUMNS] + (list(TIMING_COLUMNS) if timings else [])
    return pa.schema([(n, types.get(n, pa.float64())) for n in names],
                     metadata={"study": json.dumps(_manifest(study))})


class Store:
    """The output folder of one study run (see the module's docstring)."""

    def __init__(self, out, study: Study):
        self.dir, self.study = pathlib.Path(out), study
        self.parts = self.dir / "parts"
        self.parts.mkdir(parents=True, exist_ok=True)
        manifest = self.dir / "study.json"
        if manifest.is_file():
            old = json.loads(manifest.read_text())
            if old != _manifest(study):
                raise ConfigError(f"{self.dir}: holds the results of another study ({old['name']} from "
                                  f"{old['source']}, {old['variants']} variants): use another --out")
        else:
            manifest.write_text(json.dumps(_manifest(study), indent=1) + "\n")
        self.pending: list[dict] = []
        self.serial = max((int(p.stem.split("-")[1]) for p in self.parts.glob("part-*.parquet")), default=0)

    def done(self) -> dict[str, dict]:
        """Rows already written (id -> row), from the parts."""
        rows = {}
        for p in sorted(self.parts.glob("part-*.parquet")):
            for r in pq.read_table(p).to_pylist():
                rows[r["id"]] = r
        return rows

    def add(self, row: dict) -> None:
        self.pending.append(row)
        if len(self.pending) >= FLUSH_ROWS:
            self.flush()

    def _write(self, rows: list[dict]) -> pathlib.Path:
        self.serial += 1
        path = self.parts / f"part-{self.serial:06d}.parquet"
        tmp = path.with_suffix(".tmp")
        pq.write_table(pa.Table.from_pylist(rows, schema=_schema(self.study)), tmp)
        os.replace(tmp, path)
        return path

    def flush(self) -> None:
        if not self.pending:
            return
        self._write(self.pending)
        self.pending = []
        parts = sorted(self.parts.glob("part-*.parquet"))
        if len(parts) >= COMPACT_PARTS:
            rows = {}
            for p in parts:
                for r in pq.read_table(p).to_pylist():
                    rows[r["id"]] = r
            self._write(list(rows.values()))
            for p in parts:
                p.unlink()

    def finish(self) -> pathlib.Path:
        """Write results.parquet and timings.parquet from every part; returns the results' path."""
        self.flush()
        rows = sorted(self.done().values(), key=lambda r: r["id"])
        table = pa.Table.from_pylist(rows, schema=_schema(self.study))
        results = self.dir / "results.parquet"
        pq.write_table(table.select(_schema(self.study, timings=False).names)
                       .replace_schema_metadata(_schema(self.study, timings=False).metadata), results)
        pq.write_table(table.select(["id", *TIMING_COLUMNS]), self.dir / "timings.parquet")
        return results
