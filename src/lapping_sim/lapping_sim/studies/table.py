"""The tidy table of a study on disk: one CSV row per point, appended task by task.

A task's rows are appended and flushed to disk as soon as the task finishes, so
an interrupted study keeps every finished task. Reading back drops a torn last
line and the rows of any task that is not complete; at the end the table is
rewritten in canonical order (y, direction, x), so that the same study gives the
same file byte for byte, wherever and in whatever order its tasks ran. Floats
are written with repr (shortest round trip), so reading back loses nothing.
"""

from __future__ import annotations

from collections.abc import Iterable
import csv
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from lapping_sim.studies.errors import StudyError
from lapping_sim.studies.point import POINT_COLUMNS

COLUMNS = ('x_index', 'y_index', 'x', 'y', 'direction') + POINT_COLUMNS
DIRECTION_ORDER = {'up': 0, 'down': 1}
TABLE_NAME = 'points.csv'
MANIFEST_NAME = 'study.json'

Row = dict[str, Any]


def cell(value: Any) -> str:
    """A value as the table writes it (repr for floats: reading back loses nothing)."""
    if value is None:
        return ''
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def format_row(row: Row) -> list[str]:
    return [cell(row[name]) for name in COLUMNS]


def append_rows(path: Path, rows: Iterable[Row]) -> None:
    """Append rows and make them durable before returning (a header first on a new file)."""
    new = not path.exists() or path.stat().st_size == 0
    with path.open('a', newline='') as stream:
        writer = csv.writer(stream, lineterminator='\n')
        if new:
            writer.writerow(COLUMNS)
        writer.writerows(format_row(r) for r in rows)
        stream.flush()
        os.fsync(stream.fileno())


def read_rows(path: Path) -> list[dict[str, str]]:
    """Rows as strings; a line with the wrong number of fields (a torn write) is dropped."""
    if not path.exists():
        return []
    with path.open(newline='') as stream:
        text = stream.read()
    if text and not text.endswith('\n'):        # torn last line: never complete
        text = text[:text.rfind('\n') + 1]
    reader = csv.reader(text.splitlines())
    header = next(reader, None)
    if header is None:
        return []
    if tuple(header) != COLUMNS:
        raise StudyError(f'{path}: columns {header} are not those of this version '
                         f'({", ".join(COLUMNS)}); use another --out')
    return [dict(zip(COLUMNS, fields)) for fields in reader if len(fields) == len(COLUMNS)]


def sort_key(row: dict[str, Any]) -> tuple[int, int, int]:
    return int(row['y_index']), DIRECTION_ORDER[row['direction']], int(row['x_index'])


def write_canonical(path: Path, rows: list[dict[str, str]]) -> None:
    """Replace the table atomically with rows in canonical order."""
    temporary = path.with_suffix('.csv.tmp')
    with temporary.open('w', newline='') as stream:
        writer = csv.writer(stream, lineterminator='\n')
        writer.writerow(COLUMNS)
        writer.writerows([r[name] for name in COLUMNS] for r in sorted(rows, key=sort_key))
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(temporary, path)


def check_manifest(directory: Path, manifest: dict[str, Any]) -> None:
    """Record what the study is; refuse a directory that holds a different one."""
    path = directory / MANIFEST_NAME
    if path.exists():
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError) as error:
            raise StudyError(f'{path}: unreadable ({error}); use another --out') from None
        if old != manifest:
            differ = sorted(k for k in set(old) | set(manifest) if old.get(k) != manifest.get(k))
            raise StudyError(f'{directory} holds a different study (it differs in '
                             f'{", ".join(differ)}); use another --out or remove it')
        return
    directory.mkdir(parents=True, exist_ok=True)
    temporary = path.with_suffix('.json.tmp')
    temporary.write_text(json.dumps(manifest, indent=1, sort_keys=True) + '\n')
    os.replace(temporary, path)


def parse_float(text: str) -> float:
    return math.nan if text in ('', 'nan') else float(text)
