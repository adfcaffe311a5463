import sys

from vsensor.cli import main

sys.exit(main())
