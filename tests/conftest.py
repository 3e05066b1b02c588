"""Suite-wide settings: one BLAS/OpenMP thread, as the services and sweeps run (common.run.threads),
so in-process results equal those of the service processes the tests start."""

from common.run.threads import limit_threads

limit_threads()

import torch  # noqa: E402

torch.set_num_threads(1)
