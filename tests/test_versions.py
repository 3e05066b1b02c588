"""The MuJoCo pin and the committed results agree: every committed run record of the two main
sweeps was made under the pinned version (bumping the pin without rerunning them fails here)."""

import re
from pathlib import Path

from common.evaluation.table import read_table
from common.run.versions import RESULT_PACKAGES, SKILL_PACKAGES, package_versions

ROOT = Path(__file__).resolve().parents[1]


def _pinned_mujoco() -> str:
    text = (ROOT / "pyproject.toml").read_text()
    match = re.search(r'"mujoco==([^"]+)"', text)
    assert match, "pyproject.toml must pin mujoco exactly"
    return match.group(1)


def test_the_committed_sweeps_were_made_under_the_pinned_mujoco():
    pin = _pinned_mujoco()
    rows = [row for sweep in ("button", "pull")
            for row in read_table(ROOT / "docs/results" / sweep / "runs.jsonl")]
    assert rows and all(row["config"] is not None for row in rows)   # every run records it
    records = [row["config"] for row in rows]
    made_under = {r["versions"]["mujoco"] for r in records}
    assert made_under == {pin}


def test_package_versions_name_every_package_asked_for():
    got = package_versions(RESULT_PACKAGES)
    assert set(got) == set(RESULT_PACKAGES) and set(SKILL_PACKAGES) <= set(got)
    assert all(v and v != "not installed" for v in got.values())
    assert package_versions(("no-such-package-here",)) == {"no-such-package-here": "not installed"}
