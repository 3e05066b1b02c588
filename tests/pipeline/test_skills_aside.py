"""A cold in-process run learns the target's proxy skills in a worker process while it learns
the source's: the worker's skills are the ones this process would learn, and a warm cache
starts no worker."""

from __future__ import annotations

import numpy as np
import pytest

from common.run.experiment import RunConfig
from common.run.inproc import skills_aside
from common.run.pipeline import proxy_skills, proxy_specs
from common.run.skills import cached_skill

TINY = dict(experiment="pull", T=20, samples=2, skill_iterations=1, iterations=1,
            embedding_epochs=2)


@pytest.mark.slow
def test_the_workers_skills_are_those_learned_here(tmp_path) -> None:
    aside = RunConfig(**TINY, cache=tmp_path / "aside", out=tmp_path / "out")
    said: list[str] = []
    with skills_aside(aside, "tendon3", said.append):
        pass   # the body would learn the source's skills meanwhile
    assert any("worker process" in m for m in said) and not any("failed" in m for m in said)
    worker = {task: cached_skill(spec, aside.cache)
              for task, spec in proxy_specs(aside, "tendon3").items()}
    here = proxy_skills(RunConfig(**TINY, cache=tmp_path / "here", out=tmp_path / "out"),
                        "tendon3")
    assert set(worker) == set(here)
    for task, skill in here.items():
        assert worker[task] is not None
        for m in skill.X:
            assert np.array_equal(worker[task].X[m], skill.X[m])
            assert np.array_equal(worker[task].U[m], skill.U[m])
        assert worker[task].success_curve == skill.success_curve

    said.clear()
    with skills_aside(aside, "tendon3", said.append):   # every skill cached: no worker
        pass
    assert said == []
