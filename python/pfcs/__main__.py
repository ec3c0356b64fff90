"""`python -m pfcs` is the `pfcs` command."""

import sys

from .cli import main

sys.exit(main())
