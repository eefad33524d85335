"""``python -m ugv``: the same as the `ugv` command."""

import sys

from ugv.cli import main

sys.exit(main())
