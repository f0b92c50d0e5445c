"""``python -m ocgp``: the same as the ``ocgp`` command."""

import sys

from ocgp.cli import main

sys.exit(main())
