"""`python -m tpjb_rig.cli ...` = `tpjb-rig ...`."""
import sys

from . import main

sys.exit(main())
