import sys

from ltsd.cli.main import main

sys.exit(main())
