"""The CPU model: Marschner parameters and the float64 reference (no GPU, no wgpu).

- :mod:`.params` — :class:`MarschnerParams`, one frozen, range-checked dataclass.
- :mod:`.reference` — the float64 NumPy oracle; every function has a WGSL twin ``mw_<name>``
  with the same guards (also importable as ``marschner_wgpu.reference``).
- :mod:`.dual` — dual scattering [Z08] (multiple scattering) in float64, twins ``mw_dual_*``.
"""
