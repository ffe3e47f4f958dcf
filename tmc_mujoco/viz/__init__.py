"""Rerun recordings of a run; the only package that imports rerun.

``recording`` (write_rrd: the stream and the atomic write) logs, in order, the per-axis signals of ``entities``, the
3D scene of ``world`` (body tree from ``tree``) and the default layout of ``blueprint``.
"""
