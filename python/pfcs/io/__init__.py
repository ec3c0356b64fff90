"""Reading and writing demonstrations.

* :func:`load` -- one demonstration from ``.txt``/``.dat`` (whitespace-separated,
  the format of the shared data, the one :func:`numpy.loadtxt` reads), ``.csv``,
  ``.tsv``, ``.npy``, ``.npz``, ``.h5``/``.hdf5`` (Fetch recorder files), always
  as a float64 array of shape ``(T, d)``.
* :func:`load_fetch_h5`, :func:`load_fetch_h5_time` -- channels and time stamps of
  the Fetch recorder's HDF5 files.
* :func:`load_channels` -- several channels of a Fetch ``.h5`` file resampled onto one
  clock, as a :class:`pfcs.channels.Demonstration`.
* :func:`save` -- write ``.txt``, ``.csv``, ``.npy`` or ``.npz``.
* :func:`load_table_setting` -- the paper's table-setting data set (4 full tasks,
  20 sub-tasks, sub-task classes, the published ground truth).

Errors are :class:`FileNotFoundError` (missing file) or :class:`ValueError`
(unreadable content), and always name the file. HDF5 support needs h5py
(``pip install pfcs[hdf5]``), imported only when an HDF5 file is read.
Robot recordings (``.bag``, ``.mcap``, ROS 2 bag directories) are read by
:mod:`pfcs.io.bags` and need rosbags (``pip install "pfcs[ros]"``).

One module per format family, all names above importable from ``pfcs.io``:
``pfcs.io.arrays`` (:func:`load`, :func:`save`, text and NumPy files),
``pfcs.io.fetch`` (Fetch HDF5 files and their channels on one clock),
``pfcs.io.table_setting`` (the data set), :mod:`pfcs.io.bags` (ROS bags and MCAP,
imported on use) with ``pfcs.io.align`` (streams on one clock).
"""

# Names in the order the API reference lists them (it follows these lines).
from ._common import _HDF5_SUFFIXES  # noqa: F401 - used by pfcs.cli
from .fetch import (  # noqa: F401 - _channel_list: pfcs.cli, pfcs.experiments
    FETCH_CHANNELS,
    GRIPPER_CLOSED_THRESHOLD,
    GRIPPER_LOG_FLOOR,
    DERIVED_CHANNELS,
    CHANNEL_RESAMPLING,
    fetch_h5_channels,
    derived_channels,
    load_fetch_h5,
    load_fetch_h5_time,
    _channel_list,
    load_channels,
)
from .arrays import load, _is_bag_path, save  # noqa: F401 - _is_bag_path: pfcs.cli, pfcs.batch
from .table_setting import (
    TABLE_SETTING_CLASSES,
    TABLE_SETTING_SUBTASKS,
    TABLE_SETTING_REPRESENTATIVES,
    GroundTruth,
    TABLE_SETTING_GROUND_TRUTH,
    TableSetting,
    find_table_setting_dir,
    load_table_setting,
)

from . import arrays, fetch, table_setting

__all__ = [*arrays.__all__, *fetch.__all__, *table_setting.__all__]
