"""One short iLQG run on a real MuJoCo task: arm3 reach, three iterations, the cost falls."""

import numpy as np

from common.envs import make_env
from common.trajopt import run_ilqg
from common.trajopt.defaults import config_for


def test_arm3_reach_cost_decreases():
    env = make_env("arm3", "reach", T=60)
    res = run_ilqg(env, "shaped", env.test_conditions[:2], config_for(env), seed=0, iterations=3)
    costs = [log.cost for log in res.logs]
    assert costs[2] < costs[1] < costs[0]
    assert costs[2] < 0.8 * costs[0]
    assert all(np.isfinite(log.kl).all() for log in res.logs)


def test_experiment_cli_writes_results(tmp_path):
    from common.run.learn_skill import iterations_to, main

    assert iterations_to([0.0, 0.5, 0.95, 1.0], 0.9) == 3 and iterations_to([0.2], 0.9) is None
    main(["--robot", "arm3", "--task", "reach", "--iterations", "2", "--seeds", "0", "--T", "20",
          "--out", str(tmp_path)])
    import json

    payload = json.loads((tmp_path / "results.json").read_text())
    assert payload["conditions"] == [4, 5, 6, 7] and len(payload["per_seed"]["0"]["logs"]) == 2
    assert (tmp_path / "curve.png").stat().st_size > 0
    assert (tmp_path / "policies_seed0.npz").exists()
    assert not payload["config"]["reject_worse"] and payload["config"]["keep_solved_from"] is None


def test_experiment_cli_sets_the_optimiser_options():
    from common.run.learn_skill import parse_args

    ns = parse_args(["--robot", "arm3", "--task", "reach", "--out", "x", "--reject-worse",
                     "--keep-solved-from", "8"])
    assert (ns.reject_worse, ns.keep_solved_from) == (True, 8)
    plain = parse_args(["--robot", "arm3", "--task", "reach", "--out", "x"])
    assert plain.reject_worse is None and plain.keep_solved_from is None   # config_for's own
