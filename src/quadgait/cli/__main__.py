"""`python -m quadgait.cli` is the `quadgait` command."""

import sys

from quadgait.cli import main

sys.exit(main())
