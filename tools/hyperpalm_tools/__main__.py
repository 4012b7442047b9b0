import sys

from hyperpalm_tools.cli import main

sys.exit(main())
