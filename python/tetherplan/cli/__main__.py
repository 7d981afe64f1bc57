"""`python -m tetherplan.cli`: the same as the `tetherplan` command."""

import sys

from .main import main

sys.exit(main())
