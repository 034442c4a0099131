"""A run's folder: run.json (the options that define it), episodes.jsonl (one row per finished
episode, appended, flushed and fsynced at once).

Re-opening a folder resumes it: rows already there are kept and their episodes skipped. A folder
written with other options is refused (RunMismatchError), never mixed. A last line cut short by a
kill (no newline) is dropped on opening; every other line must be JSON.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from tasks.bench.jobs import row_key

MANIFEST, EPISODES = "run.json", "episodes.jsonl"


class RunMismatchError(ValueError):
    """The output folder holds another run (other options), or something that is not a run."""


def _differences(saved: dict, wanted: dict) -> str:
    keys = sorted(set(saved) | set(wanted))
    return "; ".join(f"{k}: {saved.get(k)!r} there, {wanted.get(k)!r} now" for k in keys if saved.get(k) != wanted.get(k))


class RunStore:
    """The folder `folder` of the run defined by `options` (JSON-able dict)."""

    def __init__(self, folder: Path, options: dict) -> None:
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise RunMismatchError(f"--out {self.folder} is a file, not a folder")
        self.folder.mkdir(parents=True, exist_ok=True)
        self.options = json.loads(json.dumps(options))          # as it reads back from JSON
        manifest, episodes = self.folder / MANIFEST, self.folder / EPISODES
        if manifest.exists():
            saved = json.loads(manifest.read_text())["options"]
            if saved != self.options:
                raise RunMismatchError(f"{self.folder} holds a run with other options ({_differences(saved, self.options)}); "
                                       "use another --out, or the same options to resume it")
        elif episodes.exists():
            raise RunMismatchError(f"{self.folder} holds {EPISODES} but no {MANIFEST}: not a run of aif bench")
        else:
            temporary = manifest.with_suffix(".tmp")
            temporary.write_text(json.dumps({"options": self.options}, indent=1))
            os.replace(temporary, manifest)
        self.path = episodes
        self.rows: dict[tuple, dict] = self._load()
        self._file = open(self.path, "a", encoding="utf-8")

    def _load(self) -> dict[tuple, dict]:
        if not self.path.exists():
            return {}
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1
        if end < len(data):                                   # a row cut short by a kill: drop it
            with open(self.path, "r+b") as handle:
                handle.truncate(end)
                handle.flush()
                os.fsync(handle.fileno())
        rows: dict[tuple, dict] = {}
        for number, line in enumerate(data[:end].splitlines(), start=1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
            except json.JSONDecodeError as error:
                raise RunMismatchError(f"{self.path} line {number} is not JSON ({error})") from error
            rows.setdefault(row_key(row), row)
        return rows

    def append(self, row: dict) -> None:
        """Write one finished episode's row now (one write, flushed, fsynced)."""
        self._file.write(json.dumps(row) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self.rows.setdefault(row_key(row), row)

    def close(self) -> None:
        self._file.close()

    def write_json(self, name: str, value) -> Path:
        path = self.folder / name
        temporary = path.with_suffix(".tmp")
        temporary.write_text(json.dumps(value, indent=1))
        os.replace(temporary, path)
        return path
