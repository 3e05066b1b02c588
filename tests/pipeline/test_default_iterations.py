"""How many target iterations a command runs when it does not say: the experiment's own number
(ExperimentSpec.iterations), the same for run_local.py, the services and the sweeps."""

from common.evaluation.cli import parse_args as sweep_args
from common.evaluation.cli import sweep_from_args
from common.run.experiment import EXPERIMENTS, run_config_from_args
from run_local import parse_args


def test_each_command_takes_the_experiments_number_unless_told():
    assert (EXPERIMENTS["button"].iterations, EXPERIMENTS["pull"].iterations) == (15, 20)
    for experiment in ("button", "pull"):
        want = EXPERIMENTS[experiment].iterations
        assert run_config_from_args(parse_args(["--experiment", experiment])).iterations == want
        sweep = sweep_from_args(sweep_args(["--experiment", experiment]))
        assert sweep.base.iterations == want
    assert run_config_from_args(parse_args(["--experiment", "pull", "--iterations", "3"])
                                ).iterations == 3
    assert run_config_from_args(parse_args([])).iterations == 15   # button, the default run

