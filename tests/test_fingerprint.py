"""The code fingerprint that keys cached skills and runs: docstrings, comments and layout do
not change it; code does."""

import ast
from pathlib import Path

import pytest

from common.run import fingerprint as fingerprint_module
from common.run import skills
from common.run.fingerprint import COMMAND_LINES, RUN_CODE, code_digest, code_fingerprint

BASE = '''"""Module doc."""

WEIGHT = 2.0
"""Attribute doc."""


def f(x):
    """Function doc."""
    return WEIGHT * x


class C:
    """Only a docstring."""
'''

SAME = '''# a comment
WEIGHT = 2.0   # another


def f(x):
    return WEIGHT * x   # reformatted below
class C:
    pass
'''


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_docstrings_comments_and_layout_leave_the_digest_alone(tmp_path):
    a, b = _write(tmp_path, "a.py", BASE), _write(tmp_path, "b.py", SAME)
    assert code_digest(a) == code_digest(b)


@pytest.mark.parametrize("change", [("2.0", "2.5"), ("WEIGHT * x", "x * WEIGHT"),
                                    ('"""Function doc."""', 'print("Function doc.")')])
def test_a_change_of_code_changes_the_digest(tmp_path, change):
    other = BASE.replace(*change)
    assert other != BASE
    a, b = _write(tmp_path, "a.py", BASE), _write(tmp_path, "b.py", other)
    assert code_digest(a) != code_digest(b)


def test_other_files_are_hashed_by_their_bytes(tmp_path):
    a = _write(tmp_path, "m.xml", "<mujoco/>")
    b = _write(tmp_path, "n.xml", "<mujoco/> <!-- -->")
    assert code_digest(a) != code_digest(b)


def test_the_run_fingerprint_covers_more_than_the_skill_one():
    assert code_fingerprint(RUN_CODE) != code_fingerprint()
    assert len(code_fingerprint(RUN_CODE)) == 16


def test_a_skill_learned_under_another_mujoco_is_another_cache_entry(monkeypatch):

    spec = skills.SkillSpec("arm3", "reach", (0, 1))
    key = spec.key()
    assert skills.SkillSpec("arm3", "reach", (0, 1)).key() == key
    real = skills.package_versions
    monkeypatch.setattr(skills, "package_versions",
                        lambda packages: {**real(packages), "mujoco": "9.9.9"})
    assert spec.key() != key


def test_a_command_line_module_is_left_out_and_no_run_code_imports_one(tmp_path, monkeypatch):
    """Editing ``python -m common.envs.demo`` keeps every cache valid, which is right
    only while no module of the hashed code imports it (at any depth of the file)."""
    for name in ("common/trajopt/algorithm.py", *COMMAND_LINES):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(BASE)
    monkeypatch.setattr(fingerprint_module, "_ROOT", tmp_path)
    fingerprint = code_fingerprint.__wrapped__
    before = fingerprint(("common/trajopt/*.py", "common/envs/*.py"))
    for name in COMMAND_LINES:
        (tmp_path / name).write_text(BASE.replace("2.0", "3.0"))
    assert fingerprint(("common/trajopt/*.py", "common/envs/*.py")) == before
    (tmp_path / "common/trajopt/algorithm.py").write_text(BASE.replace("2.0", "3.0"))
    assert fingerprint(("common/trajopt/*.py", "common/envs/*.py")) != before
    monkeypatch.undo()

    excluded = {name.removesuffix(".py").replace("/", ".") for name in COMMAND_LINES}
    root = Path(fingerprint_module.__file__).resolve().parents[2]
    hashed = {path for pattern in RUN_CODE for path in root.glob(pattern)
              if path.suffix == ".py" and path.relative_to(root).as_posix() not in COMMAND_LINES}
    assert len(hashed) > 20
    for path in hashed:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or "", *(f"{node.module}.{a.name}" for a in node.names)]
                     if isinstance(node, ast.ImportFrom) else [])
            assert not excluded & set(names), f"{path} imports a command line module"
