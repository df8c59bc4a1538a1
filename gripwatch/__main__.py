import sys

from gripwatch.cli import main

sys.exit(main())
