"""Every command the docs tell a reader to run still exists and answers ``--help``.

README.md, docs/**/*.md (but of docs/results/ only the README.md files, not the per-run material)
are read for command lines in fenced code blocks and inline code of the forms
``python -m <module> ...`` and ``python <script>.py ...``. Each module or script of this repository
is run once with ``--help`` in a fresh interpreter from the repository root (the worktree's code
first on the path): it must exit 0 and print a usage. A script that does not read its arguments
runs instead (and writes what it writes) and fails here for printing no usage. Commands of other
tools (``python -m pytest``, ``pip``, ``venv``) are left alone: their module is importable from
outside this repository. A documented module that does not exist or a script that is not there
fails, naming the doc files and the lines that mention it.

Most commands import torch and MuJoCo (2-5 s each on two shared cores); they run two at a time,
about a minute in all, so the runs are ``slow``. Reading the docs is not, and the checks of the
reader itself stay in the fast tier.
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TIMEOUT_S = 60
WORKERS = 2

# `python`, `python3`, `.venv/bin/python` at the start of a command or after a shell separator or
# an environment assignment (`OMP_NUM_THREADS=1 python ...`), then `-m module` or `script.py`.
_COMMAND = re.compile(
    r"(?:^|(?<=[\s;&|(]))(?:[\w./-]*/)?python3?\s+"
    r"(?:-m\s+(?P<module>[A-Za-z_][\w.]*)|(?P<script>[\w./-]+\.py)\b)"
)
_FENCE = re.compile(r"^\s*(```|~~~)")
_INLINE = re.compile(r"(`+)(.+?)\1")


@dataclass(frozen=True)
class Mention:
    doc: str  # path relative to the repository root
    line: int
    text: str  # the line (fenced) or the code span (inline) that holds the command

    def __str__(self) -> str:
        return f"{self.doc}:{self.line}: {self.text.strip()}"


def documented_files(root: Path = ROOT) -> list[Path]:
    """README.md, docs/**/*.md, of docs/results/** only the README.md files."""
    docs = root / "docs"
    results = docs / "results"
    found = [root / "README.md"] if (root / "README.md").is_file() else []
    for path in sorted(docs.rglob("*.md")):
        if path.is_relative_to(results) and path.name != "README.md":
            continue
        found.append(path)
    return found


def code_of(markdown: str) -> list[tuple[int, str]]:
    """(line number, code) for each line of a fenced block and each inline code span."""
    found: list[tuple[int, str]] = []
    fenced = False
    for number, line in enumerate(markdown.splitlines(), start=1):
        if _FENCE.match(line):
            fenced = not fenced
            continue
        if fenced:
            found.append((number, line))
        else:
            found.extend((number, span.group(2)) for span in _INLINE.finditer(line))
    return found


def commands_in(markdown: str, doc: str) -> dict[tuple[str, str], list[Mention]]:
    """{("-m", module) or ("script", path): where the doc mentions it}."""
    found: dict[tuple[str, str], list[Mention]] = {}
    for number, code in code_of(markdown):
        for match in _COMMAND.finditer(code):
            if match.group("module"):
                key = ("-m", match.group("module").rstrip("."))
            else:
                key = ("script", match.group("script").removeprefix("./"))
            found.setdefault(key, []).append(Mention(doc, number, code))
    return found


def is_this_repos(module: str, root: Path = ROOT) -> bool:
    """Whether `module`'s top-level package is this repository's (else another tool's, if it
    imports from elsewhere; a name found nowhere counts as this repository's, so it fails)."""
    top = module.split(".")[0]
    if (root / top).is_dir() or (root / f"{top}.py").is_file():
        return True
    return importlib.util.find_spec(top) is None


def documented_commands() -> dict[tuple[str, str], tuple[Mention, ...]]:
    """Every module and script of this repository that the docs run, with its mentions."""
    found: dict[tuple[str, str], list[Mention]] = {}
    for path in documented_files():
        doc = path.relative_to(ROOT).as_posix()
        for key, mentions in commands_in(path.read_text(encoding="utf-8"), doc).items():
            found.setdefault(key, []).extend(mentions)
    return {key: tuple(mentions) for key, mentions in sorted(found.items())
            if key[0] == "script" or is_this_repos(key[1])}


def found_in_repo(key: tuple[str, str], root: Path = ROOT) -> bool:
    """Whether the script's file, or the module's ``.py`` or package ``__main__.py``, is there
    (read off the paths: nothing is imported)."""
    kind, name = key
    if kind == "script":
        return (root / name).is_file()
    path = root.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__main__.py").is_file()


def help_argv(key: tuple[str, str]) -> list[str]:
    kind, name = key
    return [sys.executable, "-m", name, "--help"] if kind == "-m" else \
        [sys.executable, name, "--help"]


def run_help(key: tuple[str, str]) -> tuple[int | None, str]:
    """(exit status or None on a timeout, output) of the command's ``--help``."""
    kind, name = key
    if kind == "script" and not (ROOT / name).is_file():
        return 2, f"no such script: {name}"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
           "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH"))
                                         if p)}
    try:
        done = subprocess.run(help_argv(key), cwd=ROOT, env=env, capture_output=True, text=True,
                              timeout=TIMEOUT_S, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired as exc:
        out = (exc.stdout or b"") + (exc.stderr or b"")
        return None, out.decode(errors="replace") if isinstance(out, bytes) else out
    return done.returncode, done.stdout + done.stderr


COMMANDS = documented_commands()


@pytest.fixture(scope="module")
def help_results() -> dict[tuple[str, str], tuple[int | None, str]]:
    """Every documented command's ``--help``, run two at a time."""
    with ThreadPoolExecutor(max_workers=WORKERS) as pool:
        return dict(zip(COMMANDS, pool.map(run_help, COMMANDS), strict=True))


def _id(key: tuple[str, str]) -> str:
    return f"python -m {key[1]}" if key[0] == "-m" else f"python {key[1]}"


@pytest.mark.slow
@pytest.mark.parametrize("key", list(COMMANDS), ids=_id)
def test_a_documented_command_answers_help(key, help_results):
    status, output = help_results[key]
    where = "\n  ".join(str(m) for m in COMMANDS[key])
    head = f"`{' '.join([_id(key), '--help'])}`, documented at\n  {where}\n"
    assert status is not None, f"{head}did not end in {TIMEOUT_S} s:\n{output[-2000:]}"
    assert status == 0, f"{head}exited {status}:\n{output[-2000:]}"
    assert output.strip(), f"{head}printed nothing (does it read its arguments? then it ran)"
    assert "usage" in output.lower(), \
        f"{head}printed no usage (does it read its arguments? then it ran):\n{output[-2000:]}"


def test_every_documented_module_and_script_is_in_the_repository():
    """The quick half of the check above, for the fast tier: a module renamed or a script removed
    while the docs still name it."""
    missing = [f"{_id(key)}, documented at\n  " + "\n  ".join(str(m) for m in mentions)
               for key, mentions in COMMANDS.items() if not found_in_repo(key)]
    assert not missing, "documented but not in the repository:\n" + "\n".join(missing)


def test_the_docs_document_commands_of_this_repository():
    """The reader finds the README's main entry points (so an empty list is not a pass)."""
    assert ("script", "run_local.py") in COMMANDS
    assert any(kind == "-m" for kind, _ in COMMANDS)


def test_the_reader_finds_commands_in_fences_and_inline_code_only():
    markdown = "\n".join([
        "Run `python -m pkg.tool --seed 1` or `OMP_NUM_THREADS=1 .venv/bin/python tools/x.py`.",
        "python -m prose.only is not code",
        "```",
        "for s in 1 2; do python3 -m pkg.loop --seed $s; done",
        "python scripts/y.py --out a \\",
        "    --more",
        "python -m pytest -q",
        "```",
        "`cpython -m not.this` and `python -m <module>` are not commands.",
    ])
    got = commands_in(markdown, "doc.md")
    assert set(got) == {("-m", "pkg.tool"), ("script", "tools/x.py"), ("-m", "pkg.loop"),
                        ("script", "scripts/y.py"), ("-m", "pytest")}
    assert [m.line for m in got[("script", "scripts/y.py")]] == [5]
    assert got[("-m", "pkg.tool")][0].doc == "doc.md"


def test_a_module_is_found_as_a_file_or_a_packages_main():
    assert found_in_repo(("-m", "services.router"))                # services/router.py
    assert found_in_repo(("-m", "services.embedding_learner"))     # its __main__.py
    assert found_in_repo(("script", "run_local.py"))
    assert not found_in_repo(("-m", "services.no_such_service"))
    assert not found_in_repo(("script", "benchmarks/no_such_benchmark.py"))


def test_other_tools_are_not_this_repositorys_but_unknown_names_are():
    assert not is_this_repos("pytest")
    assert is_this_repos("services.router")
    assert is_this_repos("no_such_package_anywhere.tool")
