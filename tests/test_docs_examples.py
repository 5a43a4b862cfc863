"""Every fenced example of README.md and docs/*.md runs as written.

```python blocks run as scripts (``python example.py``, so that an ``if __name__ == "__main__":``
guard is exercised for real); ```sh and ```console blocks run in bash, command by command (``$ ``
lines in a console block, every line of an sh block; ``\\`` continuations and here-documents
belong to their command), each block in one shell so that a ``cd`` holds for the lines after it.
Each file's blocks run in order in a scratch folder of their own that holds copies of
``examples/`` and links to ``scripts/``, ``benchmarks/``, ``src/`` and ``.venv/bin/python`` (this
interpreter), so the examples write nowhere near the checkout.

An HTML comment on the line before a block changes how it runs:

- ``<!-- docs-test: skip (reason) -->``: not run (a cluster address, the test suite itself, a
  benchmark of minutes); the reason is required and shown;
- ``<!-- docs-test: exit N -->``: the block's last command must fail with status N;
- ``<!-- docs-test: cwd PATH -->``: run in PATH (relative to the scratch folder).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FILES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_FENCE = re.compile(r"(?:^<!-- docs-test: (?P<marker>[^>]*?) -->\n)?^```(?P<lang>python|sh|console|bash)\n"
                    r"(?P<body>.*?)^```$", re.M | re.S)
_MARKER = re.compile(r"^(skip \((?P<reason>.+)\)|exit (?P<exit>\d+)|cwd (?P<cwd>\S+))$")


def blocks():
    for path in FILES:
        text = path.read_text(encoding="utf-8")
        for k, m in enumerate(_FENCE.finditer(text)):
            line = text.count("\n", 0, m.start("body"))
            marker = m.group("marker")
            if marker is not None and not _MARKER.match(marker):
                raise AssertionError(f"{path.name}:{line}: unknown docs-test marker {marker!r}")
            yield pytest.param(path, m.group("lang"), m.group("body"), marker,
                               id=f"{path.relative_to(ROOT)}:{line}")


def commands(lang: str, body: str) -> list[str]:
    """The commands of a shell block: continuations and here-documents joined, output left out."""
    out, current, heredoc = [], None, None
    for line in body.splitlines():
        if heredoc is not None:
            current += "\n" + line
            if line.strip() == heredoc:
                out.append(current)
                current, heredoc = None, None
            continue
        if current is not None:  # a continuation of the command before
            current += "\n" + line
        elif lang == "console":
            if not line.startswith("$ "):
                continue  # output shown after a command
            current = line[2:]
        else:
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            current = line
        m = re.search(r"<<-?\s*['\"]?(\w+)['\"]?", line)
        if m:
            heredoc = m.group(1)
            continue
        if current.rstrip().endswith("\\"):
            continue
        out.append(current)
        current = None
    assert current is None, f"unfinished command: {current!r}"
    return out


_SCRATCH: dict = {}


@pytest.fixture
def scratch(tmp_path_factory, path):
    """One scratch folder per documentation file: its blocks run in order and share what they write."""
    if path in _SCRATCH:
        return _SCRATCH[path]
    root = tmp_path_factory.mktemp("docs")
    _SCRATCH[path] = root
    shutil.copytree(ROOT / "examples", root / "examples", ignore=shutil.ignore_patterns("fitted.toml"))
    for name in ("scripts", "benchmarks", "src", "docs"):
        (root / name).symlink_to(ROOT / name)
    (root / ".venv" / "bin").mkdir(parents=True)
    python = root / ".venv" / "bin" / "python"  # this interpreter, with its environment (a link would lose it)
    python.write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
    python.chmod(0o755)
    return root


def _env() -> dict:
    env = dict(os.environ)
    bindir = str(Path(sys.executable).parent)
    env["PATH"] = bindir + os.pathsep + env.get("PATH", "")
    env["PYTHONPATH"] = str(ROOT / "src") + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["MPLBACKEND"] = "Agg"
    return env


@pytest.mark.slow
@pytest.mark.parametrize("path, lang, body, marker", list(blocks()))
def test_example_runs_as_written(path, lang, body, marker, scratch, tmp_path):
    m = _MARKER.match(marker) if marker else None
    if m and m.group("reason"):
        pytest.skip(m.group("reason"))
    cwd = scratch / m.group("cwd") if m and m.group("cwd") else scratch
    expected = int(m.group("exit")) if m and m.group("exit") else 0
    if lang == "python":
        script = tmp_path / "example.py"
        script.write_text(body, encoding="utf-8")
        done = subprocess.run([sys.executable, str(script)], cwd=cwd, env=_env(), capture_output=True, text=True,
                              timeout=600, stdin=subprocess.DEVNULL)
        assert done.returncode == expected, f"{path.name}: {done.stderr[-3000:]}"
        return
    cmds = commands(lang, body)
    assert cmds, f"{path.name}: a shell block without a command"
    script = "set -eo pipefail\n" + "\n".join(cmds) + "\n"
    done = subprocess.run(["bash", "-c", script], cwd=cwd, env=_env(), capture_output=True, text=True, timeout=900,
                          stdin=subprocess.DEVNULL)
    assert done.returncode == expected, (f"{path.name}: gave {done.returncode}, expected {expected}:\n"
                                         f"{done.stderr[-3000:]}")


def test_the_command_splitter():
    body = "$ a --x \\\n    --y\nout line\n$ python - <<'EOF'\nprint(1)\nEOF\n$ b\n"
    assert commands("console", body) == ["a --x \\\n    --y", "python - <<'EOF'\nprint(1)\nEOF", "b"]
    assert commands("sh", "make demo    # c\n\n# note\nmake test\n") == ["make demo    # c", "make test"]


def test_the_cycle_table_of_the_docs_is_what_tractive_cycles_prints():
    from tractive.cycles.library import cycle_table

    text = (ROOT / "docs" / "cycles.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| (\w+) \| (\d+) \| ([\d.]+) \| ([\d.]+) \|$", text, flags=re.M)
    expected = [(r.name, f"{r.duration_s:.0f}", f"{r.distance_m / 1e3:.3f}", f"{r.max_speed_m_per_s * 3.6:.1f}")
                for r in cycle_table().itertuples()]
    assert rows == expected


def test_every_member_the_api_reference_names_exists():
    """mkdocstrings leaves out a listed member that is not there without a warning, even with --strict."""
    import importlib

    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    blocks = re.findall(r"^::: (\S+)\n((?:    .*\n)*)", text, flags=re.M)
    assert blocks
    for module_name, options in blocks:
        module = importlib.import_module(module_name)
        m = re.search(r"members: \[(.*)\]", options)
        for name in (n.strip() for n in m.group(1).split(",")) if m else ():
            assert hasattr(module, name), f"docs/api.md lists {module_name}.{name}, which does not exist"
