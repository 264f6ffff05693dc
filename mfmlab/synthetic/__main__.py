"""``python -m mfmlab.synthetic OUT_DIR [--seed N] [--scale model|full]``."""
import sys

from mfmlab.synthetic import main

sys.exit(main())
