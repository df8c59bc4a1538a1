import sys

from gripwatch.entry import main

sys.exit(main())
