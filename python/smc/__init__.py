"""smc-toolkit from Python: torque-level control for position-commanded servo arms.

The C++ libraries do the work (smc._core, built with pybind11); this package re-exports them.
Units are in every name: _rad, _rad_s, _nm, _s, _hz. docs/python.md is the guide.

    import smc
    robot = smc.load_robot("cool3")
    log, summary = smc.simulate(robot, smc.excitation(robot, duration_s=5.0))
"""

from smc._core import *  # noqa: F401,F403
from smc._core import __version__  # noqa: F401
