import sys

from common.run.threads import limit_threads

limit_threads()   # before numpy/torch load (see common.run.threads)

from services.source_agent.main import main  # noqa: E402

sys.exit(main())
