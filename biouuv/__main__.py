"""``python -m biouuv`` — the same as the ``biouuv`` console script."""

import sys

from biouuv.cli import main

sys.exit(main())
