"""``python -m common.evaluation``: see :mod:`common.evaluation.cli`."""

import sys

from common.run.threads import limit_threads

limit_threads()   # before numpy/torch load: the committed sweeps ran with one thread

from common.evaluation.cli import main  # noqa: E402

sys.exit(main())
