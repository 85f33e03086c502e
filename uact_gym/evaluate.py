"""``python -m uact_gym.evaluate`` is ``uact-eval`` (see ``uact_gym.evaluation.cli``)."""

import sys

from uact_gym.evaluation.cli import main

if __name__ == "__main__":
    sys.exit(main())
