"""``python -m ocgp.cli``: the same as the ``ocgp`` command."""

import sys

from ocgp.cli.app import main

sys.exit(main())
