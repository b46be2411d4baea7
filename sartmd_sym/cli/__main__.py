"""``python -m sartmd_sym.cli ...`` is ``sartmd ...``."""

import sys

from sartmd_sym.cli import main

sys.exit(main())
