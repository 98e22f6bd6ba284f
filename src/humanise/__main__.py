import sys

from humanise.cli.main import main

sys.exit(main())
