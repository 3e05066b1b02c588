"""What a cached skill or a finished run depends on: a hash of the code and models behind it.

A skill cache entry and a run's ``config.json`` carry :func:`code_fingerprint`, so a result made
by other code is never taken for one of this code. It lives apart from :mod:`common.run.skills`
so that the plugin loader, which hashes plugins the same way, imports nothing heavier.
"""

from __future__ import annotations

import ast
import functools
import hashlib
from pathlib import Path

_ROOT = Path(__file__).resolve().parents[2]
SKILL_CODE = ("assets/*.xml", "common/envs/*.py", "common/trajopt/*.py", "common/costs.py",
              "common/trajectory.py", "common/run/skills.py")
RUN_CODE = (*SKILL_CODE, "common/embedding/*.py", "common/run/pipeline.py", "common/run/images.py",
            "common/run/inproc.py", "common/run/experiment.py", "common/run/experiments.py")
COMMAND_LINES = ("common/envs/demo.py",)
"""Modules under those patterns that only a command line runs (no skill or run imports them:
tests/test_fingerprint.py checks it), left out of the hash so editing them keeps caches valid."""


class _DropDocstrings(ast.NodeTransformer):
    """Removes bare string statements (docstrings, attribute docs): they cannot change a result."""

    def generic_visit(self, node: ast.AST) -> ast.AST:
        super().generic_visit(node)
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.stmt):
            kept = [b for b in body if not (isinstance(b, ast.Expr)
                                            and isinstance(b.value, ast.Constant)
                                            and isinstance(b.value.value, str))]
            node.body = kept or [ast.Pass()]
        return node


def code_digest(path: Path) -> bytes:
    """What of a file can change a result: for a Python module its syntax tree without
    docstrings (comments and layout are not in the tree), for any other file its bytes."""
    if path.suffix != ".py":
        return path.read_bytes()
    tree = _DropDocstrings().visit(ast.parse(path.read_text(encoding="utf-8")))
    return ast.dump(tree).encode()


@functools.cache
def code_fingerprint(patterns: tuple[str, ...] = SKILL_CODE) -> str:
    """Hash of the models and code files matching ``patterns`` (default: what a skill depends
    on; ``RUN_CODE``: what a whole transfer run depends on), but :data:`COMMAND_LINES`.
    Docstrings, comments and layout are left out (:func:`code_digest`), so editing them keeps
    cached skills and runs valid."""
    h = hashlib.sha256()
    for pattern in patterns:
        for path in sorted(_ROOT.glob(pattern)):
            if path.relative_to(_ROOT).as_posix() in COMMAND_LINES:
                continue
            h.update(path.name.encode())
            h.update(code_digest(path))
    return h.hexdigest()[:16]
