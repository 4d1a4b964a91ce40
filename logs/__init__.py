"""Digital-twin data logging: runs recorded as segmented ROS 2 bags (rosbags), read back, plotted and replayed.

Modules: ``types`` (typestore with the ``msg/*.msg`` types), ``topics``, ``messages`` (record -> message),
``bagmeta`` (run metadata in ``custom_data``, :class:`~logs.bagmeta.BagError`), ``recorder`` (the observer),
``attach`` (wiring to runs and twin frames), ``reader``, ``inspect``, ``plot``, ``replay`` (kinematic, PyBullet),
``rerun`` (policy sequence on a fresh world), ``bench``. The bag layout is described in ``logs/README.md``.
"""
