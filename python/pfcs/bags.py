"""Robot recordings (ROS 1 / ROS 2 bags, MCAP): moved to :mod:`pfcs.io.bags`; this name
stays importable (``from pfcs import bags``)."""

from .io.bags import *  # noqa: F401,F403
from .io.bags import __all__  # noqa: F401
