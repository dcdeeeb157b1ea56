import sys

from trc.cli import main

sys.exit(main())
