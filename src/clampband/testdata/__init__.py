"""Measured sine-test data in and out: FRFs from UFF 58, CSV and NetCDF files.

:class:`MeasuredFRF` is one FRF (one response channel, one input level, one sweep
direction): the transmissibility ``H = A_out / A_in`` (payload over base acceleration,
complex, ``e^{+i w t}``; or its magnitude only), the input level: a constant base
acceleration in g 0-peak (``level_g``) or a constant base displacement in m 0-peak
(``displacement_m``). The readers return lists of them; :func:`read_data` reads the
``--data FILE[@LEVEL[,DIRECTION]]`` form of any of the formats (``@0.5g`` or ``@1mm``,
:func:`parse_data_argument`) and picks one channel (:func:`select`);
:func:`group_by_level` sorts them by level. See ``docs/testdata.md``.
"""

from .csv_io import read_csv, write_csv
from .measured import MeasuredFRF, group_by_level, select
from .netcdf_io import read_netcdf, write_netcdf
from .uff import DataArgument, parse_data_argument, read_data, read_uff, write_uff

__all__ = ["DataArgument", "MeasuredFRF", "group_by_level", "parse_data_argument", "read_csv",
           "read_data", "read_netcdf", "read_uff", "select", "write_csv", "write_netcdf",
           "write_uff"]
