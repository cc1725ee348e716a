"""`python -m wolfnav ...` is the `wolfnav` command."""
import sys

from wolfnav.cli import main

sys.exit(main())
