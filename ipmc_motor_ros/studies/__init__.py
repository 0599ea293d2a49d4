"""Design studies (ROS-free): sweeps of a motor's parameters, run on Dask.

:mod:`.spec` reads a study spec (YAML) and expands it into points, :mod:`.point` runs one
point and measures it, :mod:`.results` keeps the table as points finish, :mod:`.engine`
runs the points on a local or a remote Dask cluster and :mod:`.plot` draws the results.
"""
