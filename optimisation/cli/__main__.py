import sys

from optimisation.cli.main import main

sys.exit(main())
