"""The skill cache under concurrency: an entry appears whole or not at all, two processes that
learn the same skill at once leave one whole entry and load the same skill, and a partial entry
left behind is replaced."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from common.run.skills import SkillSpec, _save, learn_skill

SPEC = SkillSpec("arm3", "reach", (0, 1), iterations=1, demos=2, T=20)
LEARN = ("import sys; from pathlib import Path; from tests.test_skill_cache import SPEC; "
         "from common.run.skills import learn_skill; "
         "s = learn_skill(SPEC, Path(sys.argv[1])); print(float(s.X[0].sum()))")


def _entries(cache: Path) -> list[str]:
    return sorted(p.name for p in cache.iterdir())


@pytest.mark.slow
def test_two_processes_learning_one_skill_leave_one_whole_entry(tmp_path):
    root = Path(__file__).resolve().parent.parent
    procs = [subprocess.Popen([sys.executable, "-c", LEARN, str(tmp_path)], cwd=root,
                              stdout=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=300)[0].split()[-1] for p in procs]
    assert [p.returncode for p in procs] == [0, 0]
    assert _entries(tmp_path) == [SPEC.entry_name()]          # no temporary folder left
    assert outs[0] == outs[1]
    again = learn_skill(SPEC, tmp_path)                          # loads the entry
    assert float(again.X[0].sum()) == float(outs[0])


def test_saving_over_a_whole_entry_keeps_it_and_a_partial_one_is_replaced(tmp_path):
    skill = learn_skill(SPEC, tmp_path)
    entry = tmp_path / SPEC.entry_name()
    before = (entry / "demos.npz").stat().st_mtime_ns
    _save(entry, skill)                     # as a second process finishing later would
    assert (entry / "demos.npz").stat().st_mtime_ns == before
    assert _entries(tmp_path) == [entry.name]
    (entry / "policies.npz").unlink()       # what an interrupted older writer left
    (entry / "junk").write_text("x")
    _save(entry, skill)
    assert sorted(p.name for p in entry.iterdir()) == ["demos.npz", "policies.npz",
                                                       "skill.json"]
    loaded = learn_skill(SPEC, tmp_path)
    np.testing.assert_array_equal(loaded.X[1], skill.X[1])
