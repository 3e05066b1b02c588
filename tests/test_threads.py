"""The commands' entry packages load neither numpy nor torch before their ``__main__`` has
limited the BLAS/OpenMP threads (a thread count changes floating-point results: the committed
sweeps and the distributed runs rely on one thread per process)."""

import os
import subprocess
import sys

import pytest

from common.run.threads import ONE_THREAD

ENTRY_PACKAGES = ("common.evaluation", "common.trajopt", "services.source_agent",
                  "services.embedding_learner", "services.target_agent")


@pytest.mark.parametrize("package", ENTRY_PACKAGES)
def test_importing_an_entry_package_loads_no_numerics(package):
    code = (f"import sys, {package}; "
            "print(sorted(m for m in ('numpy', 'torch') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", f"{package} loads {out.stdout.strip()} on import"


WATCH_NUMPY = """
import os, runpy, sys

seen = []

class Watch:
    def find_spec(self, name, path=None, target=None):
        if name == "numpy" and not seen:
            seen.append(os.environ.get("OMP_NUM_THREADS"))
        return None

module = sys.argv[1]
sys.meta_path.insert(0, Watch())
sys.argv = [module, "--help"]
try:
    runpy.run_module(module, run_name="__main__", alter_sys=True)
except SystemExit:
    pass
print(seen)
"""


@pytest.mark.slow
@pytest.mark.parametrize("module", ["common.run.learn_skill"])
def test_a_command_module_limits_threads_before_numpy_loads(module):
    env = {k: v for k, v in os.environ.items() if k not in ONE_THREAD}
    out = subprocess.run([sys.executable, "-c", WATCH_NUMPY, module], capture_output=True,
                         text=True, check=True, env=env)
    assert out.stdout.strip().splitlines()[-1] == "['1']", out.stdout
