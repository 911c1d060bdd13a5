"""python -m tturt.cli: the `tturt` command."""
import sys

from . import main

sys.exit(main())
