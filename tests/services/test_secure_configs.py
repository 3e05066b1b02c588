"""The secured mode's shipped templates: the copies docs/services.md shows are the files, and
the access control takes only valid robot names (fast; the processes are in test_secure.py)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from common.bus.security import CONFIG_DIR, access_control

DOC = Path(__file__).resolve().parents[2] / "docs" / "services.md"


def test_docs_show_the_shipped_templates() -> None:
    text = DOC.read_text()
    shown = dict(re.findall(r"<!-- (\S+\.json5) -->\n```json5\n(.*?)```\n", text, re.S))
    shipped = {p.name: p.read_text() for p in sorted(CONFIG_DIR.glob("*.json5"))}
    assert sorted(shown) == sorted(shipped) == ["access_control.json5", "client.json5",
                                                "router.json5"]
    assert all(shown[name] == shipped[name] for name in shipped)


def test_every_template_turns_scouting_off() -> None:
    for name in ("router.json5", "client.json5"):
        assert "scouting: { multicast: { enabled: false }, gossip: { enabled: false } }" in (
            CONFIG_DIR / name).read_text()


def test_access_control_names_the_run_robots() -> None:
    acl = access_control("arm3", "arm4")
    assert '"ifs/*/weights/arm3/arm4"' in acl and '"ifs/*/results/arm4"' in acl
    assert "${" not in access_control()
    with pytest.raises(ValueError, match="robot"):
        access_control("arm3/**", "arm4")
