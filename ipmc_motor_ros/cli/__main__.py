"""Run the ipmc-motor CLI with ``python -m ipmc_motor_ros.cli``."""

import sys

from . import main

sys.exit(main())
