"""A study's results table: one row per point, kept as points finish, resumable.

``.csv``: rows are appended and flushed as they come (and sorted when the study ends or
stops). ``.parquet``: rows go to a journal
beside it (``<out>.partial.jsonl``, one JSON line per point, flushed) and the Parquet file
is written from it when the study ends or stops; a study killed outright leaves the
journal, which ``--resume`` reads. Rows are sorted by point index in the final file.

Beside the table, ``<out>.study.json`` records what the study is (its base documents'
digest, duration, start and seed: ``identity``), so that ``--resume`` refuses a table of
another study even where the varied values agree. A row cut short by a kill (the last
line, without its newline) is dropped when the table is resumed.
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path
from typing import Any, Iterable, Sequence

from .spec import StudyError

FORMATS = ('.parquet', '.csv')


def journal_path(out: Path) -> Path:
    """Return the journal of a Parquet results file."""
    return out.with_name(out.name + '.partial.jsonl')


def identity_path(out: Path) -> Path:
    """Return the file recording which study a results table is of."""
    return out.with_name(out.name + '.study.json')


def drop_partial_tail(path: Path) -> None:
    """Cut a file after its last newline: a row a kill cut short, not glued to the next."""
    if not path.exists():
        return
    with path.open('rb+') as fh:
        data = fh.read()
        if data and not data.endswith(b'\n'):
            fh.truncate(data.rfind(b'\n') + 1)


def _format(out: Path) -> str:
    if out.suffix not in FORMATS:
        raise StudyError(f'--out {out}: give a .parquet or a .csv file')
    return out.suffix


def read_rows(out: str | Path) -> list[dict[str, Any]]:
    """Return every row of a results file (and of its journal), sorted by index."""
    out = Path(out)
    fmt = _format(out)
    rows: list[dict[str, Any]] = []
    if out.exists():
        if fmt == '.csv':
            import pandas as pd
            try:
                frame = pd.read_csv(out, keep_default_na=False, na_values=['nan', 'NaN'])
            except Exception as exc:  # noqa: BLE001  (pandas raises several parser errors)
                raise StudyError(f'{out}: not a results table ({exc})') from None
            rows = frame.to_dict('records')
        else:
            import pyarrow.parquet as pq
            try:
                rows = pq.read_table(out).to_pylist()
            except Exception as exc:  # noqa: BLE001
                raise StudyError(f'{out}: not a results table ({exc})') from None
    if fmt == '.parquet' and journal_path(out).exists():
        with journal_path(out).open() as fh:
            for line in fh:
                try:
                    rows.append(json.loads(line))
                except json.JSONDecodeError:
                    break                # the last line, cut short by a kill
    by_index = {int(r['index']): r for r in rows}
    return [by_index[i] for i in sorted(by_index)]


def read_frame(out: str | Path) -> Any:
    """Return the results as a pandas DataFrame."""
    import pandas as pd

    rows = read_rows(out)
    if not rows:
        raise StudyError(f'{out}: no results')
    return pd.DataFrame(rows)


class ResultsTable:
    """Rows of one study, written as they come; ``close()`` finishes the file."""

    def __init__(self, out: str | Path, columns: Sequence[str], resume: bool,
                 identity: dict[str, Any] | None = None):
        self.out = Path(out)
        self.format = _format(self.out)
        self.columns = list(columns)
        exists = self.out.exists() or journal_path(self.out).exists()
        if exists and not resume:
            raise StudyError(f'{self.out} exists: --resume to continue that study, or give '
                             'another --out')
        ident = identity_path(self.out)
        if exists and identity is not None:
            try:
                recorded = json.loads(ident.read_text())
            except (OSError, ValueError):
                raise StudyError(f'{self.out}: no record of its study ({ident.name}); give '
                                 'another --out') from None
            diff = sorted(k for k in set(recorded) | set(identity)
                          if recorded.get(k) != identity.get(k))
            if diff:
                raise StudyError(f'{self.out} is another study\'s ({", ".join(diff)} '
                                 'differ); give another --out')
        try:
            self.out.parent.mkdir(parents=True, exist_ok=True)
            if identity is not None and not exists:
                ident.write_text(json.dumps(identity, indent=1, sort_keys=True) + '\n')
        except OSError as exc:
            raise StudyError(f'cannot write beside {self.out}: {exc.strerror}') from None
        if exists:
            drop_partial_tail(self.out if self.format == '.csv' else journal_path(self.out))
        self.done = read_rows(self.out) if exists else []
        if self.done and set(self.done[0]) != set(self.columns):
            raise StudyError(f'{self.out}: its columns are another study\'s; give another '
                             '--out')
        self._fh: Any = None
        self._csv: Any = None
        self._open()

    def _open(self) -> None:
        try:
            if self.format == '.csv':
                new = not self.out.exists() or self.out.stat().st_size == 0
                self._fh = self.out.open('a', newline='')
                self._csv = csv.writer(self._fh)
                if new:
                    self._csv.writerow(self.columns)
            else:
                self._fh = journal_path(self.out).open('a')
        except OSError as exc:
            raise StudyError(f'cannot write {self.out}: {exc.strerror}') from None

    def add(self, row: dict[str, Any]) -> None:
        """Keep one point's row (flushed before this returns)."""
        if self._csv is not None:
            self._csv.writerow([_cell(row.get(c)) for c in self.columns])
        else:
            self._fh.write(json.dumps({c: row.get(c) for c in self.columns}) + '\n')
        self._fh.flush()

    def close(self) -> Path:
        """Finish the file (Parquet: from the journal, atomically); return its path."""
        if self._fh is None:
            return self.out
        self._fh.close()
        self._fh = None
        rows = read_rows(self.out)
        if self.format == '.parquet':
            write_parquet(self.out, rows, self.columns)
            journal_path(self.out).unlink(missing_ok=True)
        else:
            write_csv(self.out, rows, self.columns)
        return self.out


def _cell(v: Any) -> Any:
    if isinstance(v, float) and math.isnan(v):
        return 'nan'
    return v


def write_csv(out: Path, rows: Iterable[dict[str, Any]], columns: Sequence[str]) -> None:
    """Write ``rows`` to ``out`` as CSV (through a temporary file and a rename)."""
    tmp = out.with_name(out.name + '.tmp')
    with tmp.open('w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow([_cell(r.get(c)) for c in columns])
    os.replace(tmp, out)


def write_parquet(out: Path, rows: Iterable[dict[str, Any]], columns: Sequence[str]) -> None:
    """Write ``rows`` to ``out`` as Parquet (through a temporary file and a rename)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = list(rows)
    table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
    tmp = out.with_name(out.name + '.tmp')
    pq.write_table(table, tmp)
    os.replace(tmp, out)
